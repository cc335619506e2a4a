"""`qbo`: the command line of the project.

    qbo bench [--out bench.json] [--part NAME ...]

Exit codes: 0 success, 1 the run did not reach its goal, 2 a usage or input error.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

USAGE_ERROR = 2


def _bench(args: argparse.Namespace) -> int:
    from server.bench import PARTS, run_benchmarks

    unknown = [part for part in args.part or [] if part not in PARTS]
    if unknown:
        print(f"qbo bench: unknown part(s) {', '.join(unknown)}; "
              f"known: {', '.join(PARTS)}", file=sys.stderr)
        return USAGE_ERROR
    return run_benchmarks(args.out, args.part)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="qbo", description=__doc__.split("\n\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)

    bench = commands.add_parser("bench", help="run the benchmarks, print a table, save JSON")
    bench.add_argument("--out", type=Path, default=Path("bench.json"))
    bench.add_argument("--part", action="append",
                       help="run only this part (repeatable); default: all")
    bench.set_defaults(handler=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.handler(args)


if __name__ == "__main__":
    sys.exit(main())
