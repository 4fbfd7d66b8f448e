"""The ``voxrs`` command line."""

from __future__ import annotations

import argparse
import json
import sys


def _cmd_info(args) -> int:
    import voxrs

    info = {"version": voxrs.__version__, "threads": voxrs.num_threads()}
    if args.json:
        print(json.dumps(info))
    else:
        for k, v in info.items():
            print(f"{k}: {v}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="voxrs", description="Finite-element simulation of voice production.")
    sub = p.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="version and thread count")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(func=_cmd_info)
    return p


def main(argv=None) -> int:
    from voxrs import VoxrsError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except VoxrsError as e:
        print(f"voxrs: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
