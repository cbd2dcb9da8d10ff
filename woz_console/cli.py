"""The `woz-console` command line: the console by default, plus the offline subcommands."""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from kinect_io.errors import InputError

# subcommand -> (module under woz_console.commands, one-line help). Each module defines
# add_arguments(parser) and run(args) -> int.
COMMANDS: dict[str, tuple[str, str]] = {
    "console": ("console", "start the operator console (the default)"),
    "analyze": ("analyze", "run the pipeline on a recording and write one JSON line per static pose"),
    "record": ("record", "run source -> pipeline -> recorder with no browser"),
    "review": ("review", "open a session recording in the rerun viewer"),
    "report": ("report", "write an HTML report of a session recording"),
    "coder-sheet": ("coder_sheet", "export a session's static poses as a CSV for an expert coder"),
    "agreement": ("agreement", "compare the system with an expert coder's sheet (paper Table IV)"),
}


def _load(module: str):
    return importlib.import_module(f"woz_console.commands.{module}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="woz-console",
        description="Wizard-of-Oz operator console with body-language accessibility sensing "
                    "(McColl & Nejat, RO-MAN 2012). With no subcommand, starts the console.")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug output")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        try:
            mod = _load(module)
        except ModuleNotFoundError as exc:
            if exc.name != f"woz_console.commands.{module}":
                raise
            p.set_defaults(_missing=name)
            continue
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # `woz-console` and `woz-console --source X` mean the console.
    if not argv or (argv[0] not in COMMANDS and argv[0] not in ("-h", "--help", "-v", "--verbose")):
        argv.insert(0, "console")
    elif argv[0] in ("-v", "--verbose") and (len(argv) == 1 or argv[1] not in COMMANDS):
        argv.insert(1, "console")
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(levelname)s %(name)s: %(message)s")
    if getattr(args, "_missing", None):
        print(f"woz-console: '{args._missing}' is not available in this build yet", file=sys.stderr)
        return 2
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        print(f"woz-console: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
