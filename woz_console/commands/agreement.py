"""`woz-console agreement SESSION.rrd sheet.csv [SESSION2.rrd sheet2.csv ...]`: the paper's Table IV."""

from __future__ import annotations

import argparse
from pathlib import Path

from kinect_io.errors import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("pairs", nargs="+", type=Path, metavar="SESSION.rrd SHEET.csv",
                        help="one or more pairs of a recording and its filled-in coder sheet")


def run(args: argparse.Namespace) -> int:
    from woz_console.recording.agreement import agreement_table
    from woz_console.recording.coder_sheet import match_sheet, read_coder_sheet
    from woz_console.recording.reader import read_recording

    if len(args.pairs) % 2:
        raise InputError("agreement needs pairs: SESSION.rrd SHEET.csv [SESSION.rrd SHEET.csv ...]")
    pairs = []
    for rrd, sheet in zip(args.pairs[::2], args.pairs[1::2]):
        if rrd.suffix != ".rrd" or sheet.suffix.lower() != ".csv":
            raise InputError(f"expected SESSION.rrd SHEET.csv, got {rrd} {sheet}")
        pairs += match_sheet(read_recording(rrd), read_coder_sheet(sheet), sheet)
    sl, sf, cl, cf = (list(c) for c in zip(*pairs))
    print(agreement_table(sl, sf, cl, cf, sessions=len(args.pairs) // 2).format())
    return 0
