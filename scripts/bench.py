#!/usr/bin/env python3
"""Benchmarks, printed as ratios to the 33 ms Kinect frame period; `--json` ends with one JSON object.

Each module in scripts/bench_parts/ defines NAME, a one-line DESCRIPTION and
run(args) -> dict of metrics (milliseconds end in `_ms`, rates in `_fps`). Run all of them,
or pick with `--only NAME[,NAME]`.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from pathlib import Path

FRAME_PERIOD_MS = 1000.0 / 30.0
PARTS_DIR = Path(__file__).resolve().parent / "bench_parts"
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def _load_parts():
    parts = []
    for path in sorted(PARTS_DIR.glob("*.py")):
        if path.name.startswith("_"):
            continue
        spec = importlib.util.spec_from_file_location(f"bench_parts.{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)  # type: ignore[union-attr]
        parts.append(module)
    return parts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    parser.add_argument("--only", default="", help="comma-separated part names")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (for smoke tests)")
    args = parser.parse_args()
    wanted = {n for n in args.only.split(",") if n}
    results: dict[str, object] = {"frame_period_ms": round(FRAME_PERIOD_MS, 2)}
    for part in _load_parts():
        if wanted and part.NAME not in wanted:
            continue
        print(f"== {part.NAME}: {part.DESCRIPTION}", flush=True)
        t0 = time.perf_counter()
        metrics = part.run(args)
        for key, value in metrics.items():
            line = f"  {key:38s} {value}"
            if key.endswith("_ms") and isinstance(value, (int, float)):
                line += f"   ({value / FRAME_PERIOD_MS:.2f} x 33 ms frame period)"
            print(line, flush=True)
        print(f"  ({time.perf_counter() - t0:.1f} s)")
        results.update(metrics)
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
