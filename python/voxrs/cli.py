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


def _cmd_modal(args) -> int:
    import voxrs

    case = voxrs.load_case(args.case)
    fold_hz = sorted(case.fold_frequencies(args.fold_modes))
    tract_hz = sorted(case.formants(args.formants))
    if args.json:
        print(json.dumps({"case": case.name, "fold_hz": fold_hz, "tract_hz": tract_hz}))
    else:
        print(f"case {case.name}")
        print("fold natural frequencies [Hz]: " + ", ".join(f"{f:.2f}" for f in fold_hz))
        print("tract formants [Hz]:           " + ", ".join(f"{f:.1f}" for f in tract_hz))
    return 0


def _cmd_figure(args) -> int:
    import voxrs
    from voxrs.figures import model_figure

    case = voxrs.load_case(args.case)
    model_figure(case, path=args.out)
    print(f"wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="voxrs", description="Finite-element simulation of voice production."
    )
    sub = p.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="version and thread count")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(func=_cmd_info)
    modal = sub.add_parser(
        "modal", help="natural frequencies of the fold and formants of the tract"
    )
    modal.add_argument("case", help="case file (TOML)")
    modal.add_argument("--json", action="store_true", help="print one JSON object")
    modal.add_argument(
        "--fold-modes", type=int, default=None, help="number of fold modes (default: the case's)"
    )
    modal.add_argument(
        "--formants", type=int, default=None, help="number of formants (default: the case's)"
    )
    modal.set_defaults(func=_cmd_modal)
    figure = sub.add_parser(
        "figure",
        help="figure of the whole model and of the glottal region (like the paper's Fig. 1)",
    )
    figure.add_argument("case", help="case file (TOML)")
    figure.add_argument("--out", default="model.png", help="output image (PNG, PDF, SVG)")
    figure.set_defaults(func=_cmd_figure)
    from voxrs.contact import add_preadduct_parser

    add_preadduct_parser(sub)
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
