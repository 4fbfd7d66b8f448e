"""The ``voxrs`` command line.

Every failure a user can cause ends in one line on stderr and exit status 2, naming the
argument, the value and what is allowed (like the case-file errors); Ctrl-C ends in
``voxrs: interrupted`` and status 130. Arguments and output paths are checked before
any work starts. ``VOXRS_DEBUG=1`` shows the Python traceback of an internal error.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class UsageError(Exception):
    """A bad command-line argument (reported as one line, exit 2)."""


def _modal_count(option: str, value):
    """``value`` of ``option`` (``--fold-modes``, ``--formants``) in the case fields' range."""
    from voxrs import _core

    lo, hi = _core.MODAL_COUNT_RANGE
    if value is not None and not lo <= value <= hi:
        raise UsageError(f"{option}: got {value}; allowed: an integer from {lo} to {hi}")
    return value


def _check_output(option: str, path: str) -> str:
    """Refuses an output path that could not be written, before any work."""
    from voxrs.plotting import supported_formats

    ext = os.path.splitext(path)[1].lower().lstrip(".")
    formats = supported_formats()
    if ext not in formats:
        raise UsageError(
            f"{option}: got '{path}' (format '{ext or 'none'}'); "
            f"allowed: a file name ending in {', '.join('.' + f for f in formats)}"
        )
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise UsageError(f"{option}: got '{path}'; its directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise UsageError(f"{option}: got '{path}'; its directory {parent} is not writable")
    if os.path.isdir(path):
        raise UsageError(f"{option}: got '{path}', which is a directory; allowed: a file name")
    return path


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

    fold_modes = _modal_count("--fold-modes", args.fold_modes)
    formants = _modal_count("--formants", args.formants)
    case = voxrs.load_case(args.case)
    fold_hz = sorted(case.fold_frequencies(fold_modes))
    tract_hz = sorted(case.formants(formants))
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

    out = _check_output("--out", args.out)
    case = voxrs.load_case(args.case)
    model_figure(case, path=out)
    print(f"wrote {out}")
    return 0


def _cmd_run(args) -> int:
    """The coupled simulation of a case: record, metrics and figure in ``--out``."""
    import json
    import math
    import time

    import voxrs
    from voxrs import analysis

    case = voxrs.load_case(args.case)
    if args.set:
        from voxrs.case import with_overrides

        case = with_overrides(case, args.set)
    model = args.flow or case.config["flow"]["model"]
    duration = args.duration if args.duration is not None else case.config["time"]["duration_s"]
    if not (math.isfinite(duration) and duration > 0):
        raise UsageError(f"--duration: got {duration}; allowed: a time > 0 [s]")
    out = args.out or case.config["output"]["directory"]  # relative to the working directory
    os.makedirs(out, exist_ok=True)
    if not os.access(out, os.W_OK):
        raise UsageError(f"--out: got '{out}'; the directory is not writable")
    stem = os.path.join(out, f"run_{model}")
    sim = voxrs.Simulation(case, flow=model, coupling=args.coupling, seal=args.seal)
    print(
        f"voxrs run: {case.name}, {model} air, {sim.coupling} coupling, "
        f"{duration:g} s at dt = {sim.dt:g} s ({round(duration / sim.dt)} steps)",
        file=sys.stderr,
        flush=True,
    )
    start = time.perf_counter()
    error = None
    try:
        res = sim.run(duration, progress=True, chunk=50)
    except voxrs.VoxrsError as e:
        res, error = e.result, str(e)
    res.meta["wall_s"] = time.perf_counter() - start
    res.meta["error"] = error
    res.save(stem + ".npz")
    try:
        metrics = res.metrics()
    except analysis.AnalysisInputError as e:
        metrics = {"error": str(e)}
    summary = {
        "case": case.name,
        "flow": model,
        "simulated_s": res.duration_s,
        "wall_s": res.meta["wall_s"],
        "steps": res.meta["steps"],
        "run_error": error,
        "max_glottal_width_mm": float(res.record["glottal_width_m"].max() * 1e3),
        "metrics": metrics,
    }
    with open(stem + "_metrics.json", "w") as f:
        json.dump(summary, f, indent=1, default=float)
    try:
        res.to_wav(stem + ".wav")
    except voxrs.InputError as e:  # too short to be heard
        print(f"no sound file: {e}", file=sys.stderr)
    figure = stem + "_waveforms.png"
    try:
        res.plot_waveforms(figure)
    except analysis.AnalysisInputError as e:  # a run too short to draw
        figure = None
        print(f"no waveform figure: {e}", file=sys.stderr)
    if args.json:
        print(json.dumps(summary, default=float))
    else:
        print(f"wrote {stem}.npz, {stem}_metrics.json" + (f", {figure}" if figure else ""))
        if "error" in metrics:
            print(f"no settled oscillation to measure: {metrics['error']}")
        else:
            for k in ("wg_max_mm", "oq", "clq", "sq", "f0_hz", "psd_peaks_hz"):
                print(f"  {k}: {metrics[k]}")
    if error:
        raise UsageError(f"the run stopped at t = {res.record['t'][-1]:.6g} s: {error}")
    return 0


def _version() -> str:
    from voxrs import _core

    return _core.__version__


class _VersionAction(argparse.Action):
    """``--version``, importing the extension only when asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, **kw):
        super().__init__(option_strings, dest=dest, nargs=0, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"voxrs {_version()}")
        parser.exit(0)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="voxrs", description="Finite-element simulation of voice production."
    )
    p.add_argument("--version", action=_VersionAction, help="print the version and exit")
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
        "--fold-modes",
        type=int,
        default=None,
        help="number of fold modes, 1 to 50 (default: the case's output.fold_modes)",
    )
    modal.add_argument(
        "--formants",
        type=int,
        default=None,
        help="number of formants, 1 to 50 (default: the case's output.formants)",
    )
    modal.set_defaults(func=_cmd_modal)
    figure = sub.add_parser(
        "figure",
        help="figure of the whole model and of the glottal region (like the paper's Fig. 1)",
    )
    figure.add_argument("case", help="case file (TOML)")
    figure.add_argument("--out", default="model.png", help="output image (.png, .pdf, .svg, ...)")
    figure.set_defaults(func=_cmd_figure)
    run = sub.add_parser(
        "run",
        help="the coupled simulation of a case (writes the record, metrics and waveforms)",
    )
    run.add_argument("case", help="case file (TOML)")
    run.add_argument(
        "--flow",
        choices=["compressible", "incompressible"],
        default=None,
        help="air model (default: the case's [flow] model)",
    )
    run.add_argument(
        "--duration", type=float, default=None, help="simulated time [s] (default: the case's)"
    )
    run.add_argument(
        "--out", default=None, help="output directory (default: the case's output.directory)"
    )
    run.add_argument(
        "--coupling",
        choices=["explicit", "implicit"],
        default=None,
        help="the paper's staggered scheme or sub-iterations (default: the case's time.coupling)",
    )
    run.add_argument(
        "--seal",
        choices=["downstream", "whole", "valve"],
        default=None,
        help="how the closed glottis stops the flow (default: the case's boundary.closure_seal)",
    )
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="TABLE.KEY=VALUE",
        help="replace a case field, e.g. --set boundary.lung_pressure_pa=540 (repeatable)",
    )
    run.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    run.set_defaults(func=_cmd_run)
    from voxrs.contact import add_preadduct_parser

    add_preadduct_parser(sub)
    return p


def _error(msg: str) -> None:
    # One line: a message with line breaks (a multi-error case report) is joined.
    print("voxrs: error: " + " ".join(str(msg).split("\n")), file=sys.stderr)


def main(argv=None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        from voxrs import VoxrsError

        try:
            return int(args.func(args) or 0)
        except (UsageError, VoxrsError) as e:
            _error(str(e))
            return EXIT_USAGE
        except OSError as e:
            # Writing an output that passed the checks can still fail (disk full).
            _error(f"{e.strerror or e}: {e.filename or ''}".rstrip(": "))
            return EXIT_USAGE
    except KeyboardInterrupt:
        _ignore_further_interrupts()
        print("voxrs: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit:
        raise
    except BaseException as e:  # a bug (PanicException is a BaseException)
        if os.environ.get("VOXRS_DEBUG"):
            raise
        msg = " ".join(str(e).split("\n"))
        print(
            f"voxrs: internal error: {type(e).__name__}: {msg} "
            "(please report it; VOXRS_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return 1


def _ignore_further_interrupts() -> None:
    """A second Ctrl-C while exiting must not print a traceback."""
    import signal

    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except (ValueError, OSError):  # not the main thread
        pass


if __name__ == "__main__":
    sys.exit(main())
