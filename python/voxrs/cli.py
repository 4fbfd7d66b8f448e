"""The ``voxrs`` command line.

Every failure a user can cause ends in one line on stderr and exit status 2, naming the
argument, the value and what is allowed (like the case-file errors); Ctrl-C ends in
``voxrs: interrupted`` and status 130, and SIGTERM (``kill``, ``timeout``, a batch
scheduler's time limit) stops a command the same way, ending in ``voxrs: terminated`` and
status 143: ``voxrs run`` then writes what it computed. Arguments and output paths are
checked before any work starts. ``VOXRS_DEBUG=1`` shows the Python traceback of an internal error.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143  # 128 + SIGTERM, as a shell reports a command killed by it


class UsageError(Exception):
    """A bad command-line argument (reported as one line, exit 2)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: the command stops as it does on Ctrl-C (a ``KeyboardInterrupt``,
    so every path that keeps the work done on Ctrl-C keeps it here too)."""


def _on_sigterm(signum, frame):
    import signal

    # One-shot: a second SIGTERM while the run writes its results must not cut that off
    # (a scheduler that insists sends SIGKILL).
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise Terminated()


class _SigtermAsInterrupt:
    """Within it (in the main thread only: Python sets handlers nowhere else, and a
    sweep runs ``voxrs run`` in worker threads), SIGTERM raises :class:`Terminated`;
    the earlier handler comes back afterwards."""

    def __enter__(self):
        import signal
        import threading

        self.previous = None
        if threading.current_thread() is threading.main_thread():
            try:
                self.previous = signal.signal(signal.SIGTERM, _on_sigterm)
            except (ValueError, OSError):
                self.previous = None
        return self

    def __exit__(self, *exc):
        import signal

        if self.previous is not None:
            signal.signal(signal.SIGTERM, self.previous)
        return False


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


# What a run directory holds (an earlier run is never overwritten silently).
RUN_SETTINGS = "run.json"
CHECKPOINT = "checkpoint.vxck"


def _run_outputs():
    """The files a run directory holds (an earlier run is never overwritten silently)."""
    from voxrs import report, results

    figures = [f"{n}.{ext}" for n in report.FIGURES for ext in report.FIGURE_FORMATS]
    snapshots = [results.SNAPSHOT_FILE, *(f"fields_{m}.xdmf" for m in ("air", "folds"))]
    return [
        results.RESULT_FILE, "metrics.json", RUN_SETTINGS, CHECKPOINT, "case.toml",
        "sound.wav", "report.md", report.PHASE_FILE, *figures, *snapshots,
    ]  # fmt: skip


class _Progress:
    """One updating line on a terminal (simulated time, steps per second, time left);
    nothing when stderr is not a terminal."""

    def __init__(self, total_steps: int, dt: float):
        import time

        self.on = sys.stderr.isatty()
        self.total = total_steps
        self.dt = dt
        self.start = time.perf_counter()

    def update(self, done: int) -> None:
        if not self.on or done == 0:
            return
        import time

        el = time.perf_counter() - self.start
        rate = done / el if el > 0 else float("inf")
        left = (self.total - done) / rate if rate > 0 else float("inf")
        width = 24
        fill = int(width * done / max(self.total, 1))
        bar = "#" * fill + "." * (width - fill)
        sys.stderr.write(
            f"\r  [{bar}] t = {done * self.dt * 1e3:7.2f} of {self.total * self.dt * 1e3:.1f} ms,"
            f" {rate:5.2f} steps/s, {_clock(left)} left "
        )
        sys.stderr.flush()

    def close(self) -> None:
        if self.on:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _clock(seconds: float) -> str:
    if seconds != seconds or seconds == float("inf"):
        return "--:--"
    s = int(round(seconds))
    return (
        f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"
    )


def _run_directory(out: str, overwrite: bool) -> str:
    """Creates or checks the output directory before any work."""
    if os.path.exists(out) and not os.path.isdir(out):
        raise UsageError(f"--out: got '{out}', which is a file; allowed: a directory")
    os.makedirs(out, exist_ok=True)
    if not os.access(out, os.W_OK):
        raise UsageError(f"--out: got '{out}'; the directory is not writable")
    earlier = [f for f in _run_outputs() if os.path.exists(os.path.join(out, f))]
    if earlier:
        if not overwrite:
            raise UsageError(
                f"--out: '{out}' holds an earlier run ({', '.join(earlier[:3])}"
                + (", ..." if len(earlier) > 3 else "")
                + "); choose another --out, or add --overwrite to replace it"
            )
        for f in earlier:
            os.remove(os.path.join(out, f))
    return out


def _resume_settings(args):
    """The case, the settings and the checkpoint of the run in ``--resume DIR``."""
    import json

    import voxrs

    given = [
        opt
        for opt, v in (
            ("CASE", args.case),
            ("--flow", args.flow),
            ("--out", args.out),
            ("--coupling", args.coupling),
            ("--predictor", args.predictor),
            ("--seal", args.seal),
            ("--snapshot-every", args.snapshot_every),
            ("--set", args.set or None),
            ("--overwrite", args.overwrite or None),
        )
        if v is not None
    ]
    if given:
        raise UsageError(
            f"--resume: {', '.join(given)} cannot be given with --resume (the run keeps its "
            "case and settings; only --duration, to run longer, --save-every and "
            "--checkpoint-every)"
        )
    d = args.resume
    paths = [os.path.join(d, f) for f in (RUN_SETTINGS, "case.toml", CHECKPOINT)]
    missing = [os.path.basename(p) for p in paths if not os.path.exists(p)]
    if missing:
        raise UsageError(
            f"--resume: got '{d}', which holds no {' and no '.join(missing)} "
            "(not a run of `voxrs run`, or one without checkpoints)"
        )
    with open(paths[0]) as f:
        settings = json.load(f)
    case = voxrs.load_case(paths[1])
    return case, settings, paths[2]


def _disk_error(e: OSError, out: str, sim, last_save: int) -> str:
    what = e.strerror or str(e) or type(e).__name__
    where = f" ({e.filename})" if getattr(e, "filename", None) else ""
    kept = (
        f"; {os.path.join(out, 'result.h5')} holds the run to step {last_save}"
        if last_save > 0 and os.path.exists(os.path.join(out, "result.h5"))
        else ""
    )
    return (
        f"writing the run's files in {out} failed at step {sim.steps} "
        f"(t = {sim.time:.6g} s): {what}{where}{kept}"
    )


def _cmd_run(args) -> int:
    """The coupled simulation of a case: the run's files in ``--out`` (docs/results.md)."""
    import json
    import math
    import time

    import voxrs
    from voxrs import analysis, report, results

    if args.save_every < 1:
        raise UsageError(f"--save-every: got {args.save_every}; allowed: a step count >= 1")
    if args.checkpoint_every < 0:
        raise UsageError(
            f"--checkpoint-every: got {args.checkpoint_every}; allowed: 0 (none) or a step count"
        )
    resuming = args.resume is not None
    if resuming:
        case, settings, ckpt = _resume_settings(args)
        out = args.resume
        model, snap_every = settings["flow"], settings["snapshot_every"]
        duration = args.duration if args.duration is not None else settings["duration_s"]
    else:
        if args.case is None:
            raise UsageError("CASE: a case file is needed (or --resume DIR)")
        case = voxrs.load_case(args.case)
        if args.set:
            from voxrs.case import with_overrides

            case = with_overrides(case, args.set)
        model = args.flow or case.config["flow"]["model"]
        duration = args.duration if args.duration is not None else case.config["time"]["duration_s"]
        snap_every = (
            args.snapshot_every
            if args.snapshot_every is not None
            else int(case.config["output"].get("snapshot_every", 0))
        )
        if snap_every < 0:
            raise UsageError(
                f"--snapshot-every: got {snap_every}; allowed: 0 (none) or a step count"
            )
    if not (math.isfinite(duration) and duration > 0):
        raise UsageError(f"--duration: got {duration}; allowed: a time > 0 [s]")
    if resuming:
        sim = voxrs.Simulation.resume(
            case,
            ckpt,
            flow=model,
            coupling=settings["coupling"],
            predictor=settings.get("predictor"),
            seal=settings["seal"],
        )
    else:
        out = _run_directory(args.out or case.config["output"]["directory"], args.overwrite)
        with open(os.path.join(out, "case.toml"), "w") as f:
            f.write(case.toml)
        sim = voxrs.Simulation(
            case, flow=model, coupling=args.coupling, predictor=args.predictor, seal=args.seal
        )
    total = int(round(duration / sim.dt))
    if total < sim.steps:
        raise UsageError(
            f"--duration: got {duration:g} s; the run already holds {sim.steps} steps "
            f"({sim.time:g} s)"
        )
    with open(os.path.join(out, RUN_SETTINGS), "w") as f:
        json.dump(
            {
                "flow": model,
                "coupling": sim.coupling,
                "predictor": sim.predictor,
                "seal": sim.seal,
                "duration_s": duration,
                "snapshot_every": snap_every,
            },
            f,
            indent=1,
        )
    print(
        f"voxrs run: {case.name}, {model} air, {sim.coupling} coupling, "
        f"{duration:g} s at dt = {sim.dt:g} s ({total} steps) -> {out}"
        + (f", resumed at step {sim.steps} (t = {sim.time:g} s)" if resuming else ""),
        file=sys.stderr,
        flush=True,
    )
    h5 = os.path.join(out, results.RESULT_FILE)
    ckpt_path = os.path.join(out, CHECKPOINT)
    snaps = None
    if snap_every > 0:
        snaps = results.SnapshotWriter(out, sim, resume=resuming)
        if not resuming:
            snaps.write()
    capture = report.PhaseCapture(sim, total * sim.dt)
    progress = _Progress(total, sim.dt)
    start = time.perf_counter()
    error = interrupted = stop = None
    done = sim.steps
    last_save = done
    every = args.checkpoint_every
    try:
        while done < total:
            k = 1 if capture.active else min(10, total - done)
            if snaps is not None:
                k = min(k, snap_every - done % snap_every)
            if every:
                k = min(k, every - done % every)
            sim.step(k)
            done += k
            capture.after_step()
            progress.update(done)
            if snaps is not None and done % snap_every == 0:
                snaps.write()
            if every and (done % every == 0 or done == total):
                sim.save_checkpoint(ckpt_path)
            if done - last_save >= args.save_every and done < total:
                res = sim.result(wall_s=time.perf_counter() - start)
                results.write_result(h5, res, case.toml, metrics={})
                last_save = done
    except voxrs.VoxrsError as e:
        error = f"at t = {sim.time:.6g} s (step {sim.steps + 1}): {e}"
    except KeyboardInterrupt as e:
        stop = e
        how = "terminated (SIGTERM)" if isinstance(e, Terminated) else "interrupted"
        interrupted = f"{how} at t = {sim.time:.6g} s (step {sim.steps})"
        error = interrupted
    except OSError as e:  # a full disk, a vanished directory: say it, keep what is there
        raise UsageError(_disk_error(e, out, sim, last_save)) from None
    finally:
        progress.close()
    res = sim.result(wall_s=time.perf_counter() - start)
    res.meta["error"] = error
    metrics = report.run_metrics(res)
    try:
        results.write_result(h5, res, case.toml, metrics=metrics)
        summary = results.result_summary(res, metrics)
        with open(os.path.join(out, "metrics.json"), "w") as f:
            json.dump(summary, f, indent=1, default=float)
    except OSError as e:
        raise UsageError(_disk_error(e, out, sim, last_save)) from None
    if interrupted:
        again = ""
        if every and os.path.exists(ckpt_path):
            at = voxrs.checkpoint_info(ckpt_path)["steps"]
            again = f"; `voxrs run --resume {out}` continues it from step {at}"
        print(f"voxrs: {interrupted}; the run so far is in {h5}{again}", file=sys.stderr)
        raise stop
    try:
        capture.write(os.path.join(out, report.PHASE_FILE), capture.select(res.record))
    except analysis.AnalysisInputError:
        pass  # no settled cycle: the report says there are no phase figures
    except (OSError, RuntimeError) as e:
        raise UsageError(
            f"writing the phase fields in {out} failed: {results.as_os_error(e, out).strerror}; "
            f"the run itself is complete in {h5}"
        ) from None
    try:
        rep = report.write_report(res, out)
    except OSError as e:
        raise UsageError(
            f"writing the report in {out} failed: {e.strerror or e}; the run itself is "
            f"complete in {h5} (`voxrs report {out}` draws it again)"
        ) from None
    for note in rep["notes"]:
        print(note, file=sys.stderr)
    if args.json:
        print(json.dumps(summary, default=float))
    else:
        print(f"wrote {h5}, {os.path.join(out, 'metrics.json')} and the report in {out}")
        if "error" in metrics:
            print(f"no settled oscillation to measure: {metrics['error']}")
        else:
            for k in ("wg_max_mm", "oq", "clq", "sq", "f0_hz", "psd_peaks_hz"):
                print(f"  {k}: {metrics[k]}")
    if error:
        raise UsageError(f"the run stopped {error}; what it computed is in {h5}")
    return 0


def _cmd_sweep(args) -> int:
    """Many runs of a case as Dask tasks (docs/sweeps.md)."""
    import json

    from voxrs import sweeps

    swept, fixed = {}, []
    for item in args.set:
        if "=" not in item:
            raise UsageError(f"--set {item!r}: allowed: table.key=values")
        key, value = (x.strip() for x in item.split("=", 1))
        if value.startswith(("[", '"', "'")) or not (":" in value or "," in value):
            fixed.append(f"{key}={value}")
        elif key in swept:
            raise UsageError(f"--set: {key} is swept twice")
        else:
            swept[key] = value
    if not swept:
        raise UsageError("--set: no swept field (give one as start:stop:step or a,b,c)")
    flows = args.flow or []
    if "both" in flows:
        flows = list(sweeps.FLOWS)
    if args.checkpoint_every < 1:
        raise UsageError(
            f"--checkpoint-every: got {args.checkpoint_every}; allowed: a step count >= 1"
        )
    if not flows:
        import voxrs

        flows = [voxrs.load_case(args.case).config["flow"]["model"]]
    try:
        res = sweeps.sweep(
            args.case,
            swept,
            flows=list(dict.fromkeys(flows)),
            out=args.out,
            duration=args.duration,
            fixed=fixed,
            coupling=args.coupling,
            predictor=args.predictor,
            seal=args.seal,
            scheduler=args.scheduler,
            n_workers=args.workers,
            threads_per_worker=args.threads_per_worker,
            checkpoint_every=args.checkpoint_every,
            retry_failed=args.retry_failed,
            progress=sweeps.print_row,
        )
    except sweeps.SweepError as e:
        raise UsageError(str(e)) from None
    key = next(iter(res.parameters))
    figure = None
    try:
        [float(v) for v in res.parameters[key]]
        figure = os.path.join(res.directory, "sweep.png")
        res.plot(key, figure)
    except ValueError:
        pass  # a field of words: no figure against it
    failed = sum(r["state"] != "done" for r in res.rows)
    if args.json:
        print(json.dumps({"timing": res.timing, "rows": res.rows, "figure": figure}, default=str))
    else:
        print(
            f"wrote {os.path.join(res.directory, sweeps.SUMMARY_CSV)}"
            + (f" and {figure}" if figure else "")
            + f": {len(res.rows)} runs, {failed} failed, {res.wall_s:.1f} s on "
            f"{res.workers} workers"
        )
    return 0


def _cmd_report(args) -> int:
    """Figures, sound and the metrics table of a finished or interrupted run."""
    import json

    import voxrs
    from voxrs import report

    res = voxrs.open_result(args.run)
    out = args.out or (args.run if os.path.isdir(args.run) else os.path.dirname(args.run) or ".")
    rep = report.write_report(res, out)
    for note in rep["notes"]:
        print(note, file=sys.stderr)
    if args.json:
        print(json.dumps({"metrics": rep["metrics"], "written": rep["written"]}, default=float))
        return 0
    name = (res.meta.get("options") or {}).get("flow") or "run"
    if res.meta.get("error"):
        print(f"the run stopped early: {res.meta['error']}")
    print("\n".join(report.metrics_table({name: rep["metrics"]})))
    if "error" in rep["metrics"]:
        print(f"no settled oscillation to measure: {rep['metrics']['error']}")
    print("wrote " + ", ".join(rep["written"]))
    return 0


def _cmd_compare(args) -> int:
    """Two runs side by side: the paper's Table 4 and the Fig. 3c / PSD comparison."""
    import json

    import voxrs
    from voxrs import report

    runs = {}
    for path in args.runs:
        res = voxrs.open_result(path)
        name = (res.meta.get("options") or {}).get("flow") or os.path.basename(path)
        if name in runs:
            name = os.path.basename(os.path.normpath(path))
        runs[name] = res
    stem = os.path.join(args.out, "compare") if args.out else None
    if args.out:
        os.makedirs(args.out, exist_ok=True)
    table, metrics, written = report.compare(runs, stem)
    if args.json:
        print(json.dumps({"metrics": metrics, "written": written}, default=float))
        return 0
    print("\n".join(table))
    if written:
        print("wrote " + ", ".join(written))
    return 0


def shipped_case_dirs():
    """Where ``voxrs cases`` looks: ``./cases`` and the cases of the source tree that
    this voxrs was installed from (an editable install or a checkout)."""
    here = os.path.dirname(os.path.abspath(__file__))
    dirs = [os.path.join(os.getcwd(), "cases"), os.path.join(here, "..", "..", "cases")]
    seen, out = set(), []
    for d in dirs:
        d = os.path.realpath(d)
        if os.path.isdir(d) and d not in seen:
            seen.add(d)
            out.append(d)
    return out


def _cmd_cases(args) -> int:
    """The case files found, with their descriptions."""
    import json

    import voxrs

    found = []
    for d in shipped_case_dirs():
        for name in sorted(os.listdir(d)):
            if not name.endswith(".toml"):
                continue
            path = os.path.join(d, name)
            try:
                c = voxrs.load_case(path)
                found.append(
                    {
                        "path": path,
                        "name": c.name,
                        "description": c.config["case"].get("description", ""),
                        "flow": c.config["flow"]["model"],
                        "lung_pressure_pa": c.config["boundary"]["lung_pressure_pa"],
                    }
                )
            except voxrs.VoxrsError as e:
                found.append({"path": path, "error": str(e).split("\n")[0]})
    if args.json:
        print(json.dumps(found))
        return 0
    if not found:
        print("no case files found (looked in ./cases and the source tree's cases/)")
        return 0
    for c in found:
        rel = os.path.relpath(c["path"])
        if "error" in c:
            print(f"{rel}\n    not a valid case: {c['error']}")
        else:
            print(
                f"{rel}\n    {c['description']} ({c['flow']} air, p_L {c['lung_pressure_pa']:g} Pa)"
            )
    print("run one with: voxrs run CASE   (voxrs run --help for the options)")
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
        prog="voxrs",
        description="Finite-element simulation of voice production: vocal folds that "
        "oscillate in the airflow, and the sound of the vowel.",
        epilog="Start here:  voxrs cases  |  voxrs run cases/vowel_i.toml  |  "
        "voxrs report out/vowel_i  |  voxrs run --help.  Case files: docs/case-format.md; "
        "a run's files: docs/results.md.",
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
        help="the coupled simulation of a case: record, metrics, figures, sound in --out",
        description=(
            "Runs the coupled simulation of a case file from the pre-adducted folds and "
            "writes, in --out: result.h5 (every time series, the metrics, the case; "
            "voxrs.open_result reads it), metrics.json, case.toml, the figures "
            "fold_edges and waveforms (PNG and PDF), sound.wav (the mouth pressure), "
            "report.md, and with --snapshot-every the fields (fields_*.xdmf for ParaView). "
            "result.h5 is refreshed every --save-every steps, so a killed run keeps what "
            "it computed; Ctrl-C stops it and writes everything."
        ),
    )
    run.add_argument(
        "case",
        nargs="?",
        default=None,
        help="case file (TOML); `voxrs cases` lists the shipped ones",
    )
    run.add_argument(
        "--resume",
        default=None,
        metavar="DIR",
        help="continue the interrupted or killed run in DIR from its last checkpoint (bit for "
        "bit the run it would have been); with --duration, run it longer",
    )
    run.add_argument(
        "--checkpoint-every",
        type=int,
        default=100,
        metavar="STEPS",
        help="write DIR/checkpoint.vxck every STEPS steps and at the end, 0 for none (default "
        "100; about 11 MB for the [i:] case)",
    )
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
        "--overwrite",
        action="store_true",
        help="replace an earlier run in --out (otherwise that is an error)",
    )
    run.add_argument(
        "--coupling",
        choices=["explicit", "implicit"],
        default=None,
        help="the paper's staggered scheme or sub-iterations (default: the case's time.coupling)",
    )
    run.add_argument(
        "--predictor",
        choices=["previous", "linear"],
        default=None,
        help="where the air's mesh goes before the folds move: their last position (the "
        "paper) or u + dt v (default: the case's time.predictor)",
    )
    run.add_argument(
        "--seal",
        choices=["downstream", "whole", "valve"],
        default=None,
        help="how the closed glottis stops the flow (default: the case's boundary.closure_seal)",
    )
    run.add_argument(
        "--snapshot-every",
        type=int,
        default=None,
        metavar="STEPS",
        help="field snapshots every STEPS steps, 0 for none (default: output.snapshot_every)",
    )
    run.add_argument(
        "--save-every",
        type=int,
        default=100,
        metavar="STEPS",
        help="refresh result.h5 every STEPS steps during the run (default 100)",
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
    rep = sub.add_parser(
        "report",
        help="figures, sound and the metrics table of a finished or interrupted run",
        description="Reads a run (its directory or result.h5) and writes fold_edges and "
        "waveforms (PNG, PDF), sound.wav and report.md, then prints the metrics table.",
    )
    rep.add_argument("run", help="a run directory of `voxrs run`, or its result.h5")
    rep.add_argument("--out", default=None, help="where to write (default: the run directory)")
    rep.add_argument("--json", action="store_true", help="print one JSON object")
    rep.set_defaults(func=_cmd_report)
    cmp_ = sub.add_parser(
        "compare",
        help="two runs side by side (the paper's Table 4, Fig. 3c and the PSDs)",
        description="Prints the metrics of the runs side by side; with --out also draws "
        "their fold edges, aligned settled periods and mouth-pressure spectra.",
    )
    cmp_.add_argument("runs", nargs=2, metavar="RUN", help="run directories or result files")
    cmp_.add_argument("--out", default=None, help="directory for compare_*.png/pdf")
    cmp_.add_argument("--json", action="store_true", help="print one JSON object")
    cmp_.set_defaults(func=_cmd_compare)
    sw = sub.add_parser(
        "sweep",
        help="many runs of a case over a grid of fields, as tasks on Dask",
        description=(
            "Runs a case over a grid of case fields (each --set with start:stop:step or "
            "a,b,c is swept; with one value it is fixed) and flow models, each point one "
            "`voxrs run` in --out/runs/NAME, as independent tasks on Dask (a LocalCluster of "
            "--workers processes, or the scheduler at --scheduler). Failed runs are recorded "
            "and do not stop the sweep; called again on the same --out it skips the runs that "
            "ended and resumes the others from their checkpoints. Writes --out/summary.csv, "
            "summary.json and, for a numeric first field, sweep.png (docs/sweeps.md). "
            'Needs pip install "dask[distributed]".'
        ),
    )
    sw.add_argument("case", help="case file (TOML)")
    sw.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="TABLE.KEY=VALUES",
        help="a swept field (boundary.lung_pressure_pa=200:1000:100, or a comma list) or, "
        "with one value, a field fixed for every run (repeatable)",
    )
    sw.add_argument(
        "--flow",
        action="append",
        choices=["compressible", "incompressible", "both"],
        default=None,
        help="air model(s) (repeatable, or both; default: the case's [flow] model)",
    )
    sw.add_argument("--duration", type=float, default=None, help="simulated time of each run [s]")
    sw.add_argument("--out", default="sweep", help="directory of the sweep (default: sweep)")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a running Dask scheduler")
    sw.add_argument(
        "--workers", type=int, default=2, help="worker processes of the local cluster (2)"
    )
    sw.add_argument(
        "--threads-per-worker", type=int, default=1, help="voxrs threads of each run (1)"
    )
    sw.add_argument("--coupling", choices=["explicit", "implicit"], default=None)
    sw.add_argument("--predictor", choices=["previous", "linear"], default=None)
    sw.add_argument("--seal", choices=["downstream", "whole", "valve"], default=None)
    sw.add_argument(
        "--checkpoint-every",
        type=int,
        default=100,
        metavar="STEPS",
        help="checkpoint of each run every STEPS steps (a run whose worker died resumes "
        "from it; default 100)",
    )
    sw.add_argument(
        "--retry-failed", action="store_true", help="run again the points that failed before"
    )
    sw.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    sw.set_defaults(func=_cmd_sweep)
    cases = sub.add_parser("cases", help="the case files shipped with voxrs")
    cases.add_argument("--json", action="store_true", help="print one JSON array")
    cases.set_defaults(func=_cmd_cases)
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
            with _SigtermAsInterrupt():
                return int(args.func(args) or 0)
        except (UsageError, VoxrsError) as e:
            _error(str(e))
            return EXIT_USAGE
        except OSError as e:
            # Writing an output that passed the checks can still fail (disk full).
            _error(f"{e.strerror or e}: {e.filename or ''}".rstrip(": "))
            return EXIT_USAGE
    except Terminated:
        _ignore_further_interrupts()
        print("voxrs: terminated", file=sys.stderr)
        return EXIT_TERMINATED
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
