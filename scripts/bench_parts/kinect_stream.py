"""Kinect v1 host-side cost per frame pair: packet reassembly, unpack/demosaic, metres + registration."""

from __future__ import annotations

import statistics
import time


NAME = "kinect_stream"
DESCRIPTION = "Kinect USB stream: reassemble 404 packets, decode and register one depth+colour pair"


def run(args) -> dict:
    from kinect_io.kinect.color import rgb_to_grbg_mosaic
    from kinect_io.kinect.depth import pack_11bit
    from kinect_io.kinect.frames import RawPair, decode_pair, to_rgbd
    from kinect_io.kinect.packets import BAYER_640, DEPTH_11BIT, FrameAssembler, frame_to_packets
    from kinect_io.usb.fake import default_scene

    reps = 5 if getattr(args, "quick", False) else 40
    rgb, raw = default_scene(0)
    n_d, n_v = DEPTH_11BIT.packets_per_frame, BAYER_640.packets_per_frame
    depth_pkts = [frame_to_packets(DEPTH_11BIT, pack_11bit(raw), seq0=i * n_d) for i in range(2)]
    video_pkts = [frame_to_packets(BAYER_640, rgb_to_grbg_mosaic(rgb).tobytes(), seq0=i * n_v) for i in range(2)]
    asm_d, asm_v = FrameAssembler(DEPTH_11BIT), FrameAssembler(BAYER_640)
    t_asm, t_dec, t_reg = [], [], []
    for i in range(reps):
        t0 = time.perf_counter()
        fd = fv = None
        for p in depth_pkts[i % 2]:
            fd = asm_d.feed(p) or fd
        for p in video_pkts[i % 2]:
            fv = asm_v.feed(p) or fv
        t1 = time.perf_counter()
        decoded = decode_pair(RawPair(fd, fv, float(i)))
        t2 = time.perf_counter()
        to_rgbd(decoded, index=i)
        t3 = time.perf_counter()
        t_asm.append((t1 - t0) * 1e3)
        t_dec.append((t2 - t1) * 1e3)
        t_reg.append((t3 - t2) * 1e3)
    total = [a + b + c for a, b, c in zip(t_asm, t_dec, t_reg)]
    med = statistics.median
    return {
        "reassemble_ms_median": round(med(t_asm), 2),
        "unpack_demosaic_ms_median": round(med(t_dec), 2),
        "metres_register_ms_median": round(med(t_reg), 2),
        "kinect_total_ms_median": round(med(total), 2),
        "kinect_ratio_to_frame_period": round(med(total) / (1000 / 30), 3),
        "packets_per_s_capacity": int((n_d + n_v) / (med(t_asm) / 1e3)),
        "packets_per_s_needed": int((n_d + n_v) * 30),
    }
