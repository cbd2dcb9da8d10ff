#!/usr/bin/env python3
"""Record a Kinect v1 stream to a TUM RGB-D directory and/or a libfreenect fakenect dump.

Sessions recorded on the robot can then be analysed anywhere (`woz-console analyze tum:DIR`,
`fakenect:DIR`). The fakenect dump keeps the device's own raw 11-bit depth (unregistered) and
accelerometer readings; the TUM directory has registered depth in metres x 5000. Every frame is
flushed as it is written, so an unplug, a crash or Ctrl-C keeps everything recorded so far.

  python scripts/kinect_record.py --tum out/tum --fakenect out/dump --duration 60
  python scripts/kinect_record.py --source kinect:fake --tum /tmp/t --frames 30   # no hardware
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kinect_io.errors import InputError  # noqa: E402

ACCEL_PERIOD_S = 1.0  # fakenect a-*.dump rate: the tilt changes slowly


def _parse(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--source", default="kinect", help="kinect, kinect:INDEX or kinect:fake (default kinect)")
    p.add_argument("--tum", type=Path, help="write a TUM RGB-D directory here")
    p.add_argument("--fakenect", type=Path, help="write a fakenect dump here")
    p.add_argument("--duration", type=float, default=0.0, help="stop after S seconds (0 = until Ctrl-C)")
    p.add_argument("--frames", type=int, default=0, help="stop after N frames (0 = no limit)")
    p.add_argument("--overwrite", action="store_true", help="replace a recording already in the target directory")
    p.add_argument("--firmware", help="audios.bin for 1473/K4W tilt/accelerometer (else $KINECT_AUDIO_FIRMWARE)")
    args = p.parse_args(argv)
    if not args.tum and not args.fakenect:
        p.error("give --tum DIR and/or --fakenect DIR")
    return args


def record(args) -> int:
    from kinect_io.device import open_kinect
    from kinect_io.fakenect import FakenectWriter
    from kinect_io.source import open_source
    from kinect_io.tum import TumWriter

    scheme, _, arg = args.source.partition(":")
    source = open_kinect(arg, firmware=args.firmware) if scheme == "kinect" else open_source(args.source)
    stop = {"now": False}

    def _stop(*_):
        stop["now"] = True
        source.close()  # unblocks iteration
    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    if hasattr(source, "add_status_listener"):
        source.add_status_listener(lambda s: print(f"kinect: {s.message}", file=sys.stderr, flush=True))
    tum = TumWriter(args.tum, overwrite=args.overwrite) if args.tum else None
    dump = None
    if args.fakenect:
        dump = FakenectWriter(args.fakenect, overwrite=args.overwrite,
                              calibration=getattr(source, "_calibration", None))
    n, t_start, next_accel = 0, time.monotonic(), 0.0
    try:
        for frame in source:
            if tum:
                tum.write(frame)
            if dump:
                decoded = getattr(source, "last_decoded", None)
                if decoded is not None:
                    dump.write_raw(decoded.rgb, decoded.raw_u16, frame.t_s, device_timestamp=decoded.depth_timestamp,
                                   color_intrinsics=frame.intrinsics)
                else:  # not a device: store the registered frame as the camera would have seen it
                    dump.write(frame)
                controls = getattr(source, "controls", None)
                if controls is not None and controls.available and frame.t_s >= next_accel:
                    try:
                        st = controls.read_state()
                        dump.write_accel(frame.t_s, st.accel_counts, st.motor_tilt_deg or 0.0, int(st.status))
                    except InputError as exc:
                        print(f"kinect: accelerometer not recorded ({exc})", file=sys.stderr)
                    next_accel = frame.t_s + ACCEL_PERIOD_S
            n += 1
            if (args.frames and n >= args.frames) or (args.duration and time.monotonic() - t_start >= args.duration):
                break
            if stop["now"]:
                break
    finally:
        source.close()
        for w in (tum, dump):
            if w:
                w.close()
    where = " and ".join(str(p) for p in (args.tum, args.fakenect) if p)
    print(f"recorded {n} frames to {where}")
    return 0


def main(argv=None) -> int:
    args = _parse(argv)
    try:
        return record(args)
    except InputError as exc:  # DeviceNotAvailable included: one line, no traceback
        print(f"kinect_record: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
