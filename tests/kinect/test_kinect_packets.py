"""Frame reassembly from packet streams built from the documented format."""

import numpy as np
import pytest

from kinect_io.kinect.packets import (BAYER_640, DEPTH_11BIT, DEPTH_FLAG, EOF, MOF, SOF, VIDEO_FLAG,
                                      FrameAssembler, frame_to_packets, make_packet, parse_header)


def _frame(spec, seed):
    return np.random.default_rng(seed).integers(0, 256, spec.frame_bytes, dtype=np.uint8).tobytes()


def _feed(asm, packets):
    return [f for f in (asm.feed(p) for p in packets) if f is not None]


def test_geometry_matches_protocol_notes():
    assert DEPTH_11BIT.frame_bytes == 422_400 and DEPTH_11BIT.packets_per_frame == 242
    assert BAYER_640.frame_bytes == 307_200 and BAYER_640.packets_per_frame == 162
    assert DEPTH_11BIT.payload_bytes == 1748 and BAYER_640.payload_bytes == 1908  # 1760/1920 minus header
    assert DEPTH_11BIT.last_payload_bytes == 422_400 - 241 * 1748


def test_header_parse_and_flags():
    p = make_packet(DEPTH_FLAG | SOF, 300, 0xDEADBEEF, b"xyz")
    h = parse_header(p)
    assert (h.flag, h.seq, h.timestamp, h.stream, h.kind) == (0x71, 300 & 0xFF, 0xDEADBEEF, 0x70, SOF)
    assert parse_header(b"RB" + bytes(5)) is None  # too short
    assert parse_header(b"XX" + p[2:]) is None  # bad magic


@pytest.mark.parametrize("spec", [DEPTH_11BIT, BAYER_640])
def test_clean_stream_reassembles_exactly(spec):
    frames = [_frame(spec, s) for s in range(3)]
    packets, seq = [], 0
    for i, f in enumerate(frames):
        packets += frame_to_packets(spec, f, seq0=seq, timestamp=1000 * i)
        seq += spec.packets_per_frame
    out = _feed(FrameAssembler(spec), packets)
    assert [o.data for o in out] == frames
    assert all(o.complete for o in out) and out[2].timestamp == 2000


def test_frame_spanning_sequence_wrap():
    f = _frame(DEPTH_11BIT, 1)
    packets = frame_to_packets(DEPTH_11BIT, f, seq0=250)  # seq runs 250..255, 0..235
    assert parse_header(packets[5]).seq == 255 and parse_header(packets[6]).seq == 0
    out = _feed(FrameAssembler(DEPTH_11BIT), packets)
    assert len(out) == 1 and out[0].data == f


def test_few_lost_packets_are_filled_and_counted():
    f = _frame(DEPTH_11BIT, 2)
    packets = frame_to_packets(DEPTH_11BIT, f, seq0=100)
    lost = {10, 11, 12}
    asm = FrameAssembler(DEPTH_11BIT)
    out = _feed(asm, [p for i, p in enumerate(packets) if i not in lost])
    assert len(out) == 1 and out[0].packets_lost == 3 and not out[0].complete
    ps = DEPTH_11BIT.payload_bytes
    got, want = out[0].data, f
    assert got[:10 * ps] == want[:10 * ps] and got[13 * ps:] == want[13 * ps:]
    assert got[10 * ps:13 * ps] == b"\xff" * (3 * ps)  # 0xFF unpacks to 2047 = no reading
    assert asm.stats.packets_lost == 3


def test_many_lost_packets_resync_on_next_start():
    f1, f2 = _frame(BAYER_640, 3), _frame(BAYER_640, 4)
    p1 = frame_to_packets(BAYER_640, f1, seq0=0)
    p2 = frame_to_packets(BAYER_640, f2, seq0=BAYER_640.packets_per_frame)
    asm = FrameAssembler(BAYER_640)
    out = _feed(asm, p1[:50] + p1[60:] + p2)  # a 10-packet hole in frame 1
    assert [o.data for o in out] == [f2]
    assert asm.stats.resyncs == 1 and asm.stats.frames_dropped >= 1


def test_joining_mid_frame_waits_for_start_flag():
    f1, f2 = _frame(BAYER_640, 5), _frame(BAYER_640, 6)
    p = frame_to_packets(BAYER_640, f1) + frame_to_packets(BAYER_640, f2, seq0=BAYER_640.packets_per_frame)
    out = _feed(FrameAssembler(BAYER_640), p[70:])
    assert [o.data for o in out] == [f2]


def test_reordered_packets_never_deliver_a_wrong_frame():
    f1, f2, f3 = (_frame(BAYER_640, s) for s in (7, 8, 9))
    n = BAYER_640.packets_per_frame
    p1 = frame_to_packets(BAYER_640, f1, seq0=0)
    p1[40], p1[41] = p1[41], p1[40]  # swapped pair inside frame 1
    p2 = frame_to_packets(BAYER_640, f2, seq0=n)
    p3 = frame_to_packets(BAYER_640, f3, seq0=2 * n)
    out = _feed(FrameAssembler(BAYER_640), p1 + p2 + p3)
    for o in out:  # whatever is delivered is exactly a sent frame, except filled gaps
        assert o.data in (f1, f2, f3) or o.packets_lost > 0
    assert out[-1].data == f3 and out[-2].data == f2


def test_truncated_and_malformed_packets():
    f = _frame(DEPTH_11BIT, 10)
    packets = frame_to_packets(DEPTH_11BIT, f)
    ps = DEPTH_11BIT.payload_bytes
    packets[20] = packets[20][:12 + 100]  # short payload: keep 100 bytes, the rest is missing
    asm = FrameAssembler(DEPTH_11BIT)
    junk = [b"", b"RB", make_packet(DEPTH_FLAG | MOF, 0, 0, b"")[:11]]
    out = _feed(asm, junk + packets)
    assert len(out) == 1
    d = out[0].data
    assert d[20 * ps:20 * ps + 100] == f[20 * ps:20 * ps + 100]
    assert d[20 * ps + 100:21 * ps] == b"\xff" * (ps - 100)
    assert d[21 * ps:] == f[21 * ps:]
    assert asm.stats.short_packets == 1 and asm.stats.bad_packets == 2  # empty packets are normal


def test_oversized_payload_drops_the_frame():
    f1, f2 = _frame(BAYER_640, 11), _frame(BAYER_640, 12)
    n = BAYER_640.packets_per_frame
    p1 = frame_to_packets(BAYER_640, f1)
    p1[5] = p1[5] + b"extra"
    out = _feed(FrameAssembler(BAYER_640), p1 + frame_to_packets(BAYER_640, f2, seq0=n))
    assert [o.data for o in out] == [f2]


def test_lost_end_of_frame_still_delivers_and_next_frame_aligns():
    f1, f2 = _frame(BAYER_640, 13), _frame(BAYER_640, 14)
    n = BAYER_640.packets_per_frame
    p1 = frame_to_packets(BAYER_640, f1)
    p2 = frame_to_packets(BAYER_640, f2, seq0=n)
    out = _feed(FrameAssembler(BAYER_640), p1[:-2] + p2)  # last two packets (incl. EOF) lost
    assert len(out) == 2 and out[0].packets_lost == 2 and out[1].data == f2


def test_other_streams_packets_are_ignored():
    f = _frame(BAYER_640, 15)
    depth_junk = frame_to_packets(DEPTH_11BIT, _frame(DEPTH_11BIT, 16))[:3]
    out = _feed(FrameAssembler(BAYER_640), depth_junk + frame_to_packets(BAYER_640, f))
    assert [o.data for o in out] == [f]
    assert make_packet(VIDEO_FLAG | EOF, 0, 0, b"")[3] == 0x85
