"""Parameter sweeps: many runs of one case as independent tasks on Dask.

A sweep is a grid of case fields (``boundary.lung_pressure_pa=200:1000:100``, any
field of the case file) times the flow models. Each point is one ``voxrs run`` in its
own directory, executed as one task of ``dask.distributed``: on a ``LocalCluster`` of
this machine by default, on any scheduler given by its address otherwise. The sweep:

* writes its plan (``sweep.json``) and the base case (``case.toml``) first, so the
  directory says what it is before any run starts;
* runs every point through the same code as ``voxrs run`` (``run.log`` holds what that
  printed), with checkpoints, so a run whose worker died is resumed from its last
  checkpoint by the worker that takes it over, bit for bit the run it would have been;
* records each run's end in ``sweep_status.json`` (``done`` or ``failed``, with the
  error): a failed run (a refused mesh, a diverged solver, a worker that died too
  often) never stops the sweep;
* is resumable: called again on the same directory, it skips every run that has
  ended (failed ones too, unless ``retry_failed``) and resumes the others;
* writes one table of the metrics of every run (``summary.csv``, and
  ``summary.json`` with the sweep's timing) and classifies each run: ``oscillating``
  (settled cycles), ``decaying`` or ``static`` (below the phonation threshold),
  ``not settled`` (moving, but without settled cycles), or ``failed``.

Dask is an optional dependency (``pip install "dask[distributed]"``); nothing else in
voxrs needs it. See docs/sweeps.md.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import re
import socket
import sys
import time
from dataclasses import dataclass, field
from itertools import product
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

PLAN_FILE = "sweep.json"
STATUS_FILE = "sweep_status.json"
ATTEMPTS_FILE = "sweep_attempts.json"
LOG_FILE = "run.log"
SUMMARY_CSV = "summary.csv"
SUMMARY_JSON = "summary.json"
FLOWS = ("compressible", "incompressible")
REGIMES = ("oscillating", "decaying", "static", "not settled", "failed")
# Metrics of a run copied into the summary table (result.metrics() keys).
METRIC_COLUMNS = (
    "f0_hz",
    "wg_max_mm",
    "oq",
    "clq",
    "sq",
    "max_glottal_velocity_m_s",
    "max_mach",
)
# Peak-to-peak glottal width [m] under which a run counts as at rest.
STATIC_WIDTH_PTP_M = 1e-6


class SweepError(ValueError):
    """A sweep that cannot be planned: a bad range, an unknown field, a directory that
    holds another sweep. (Failures of single runs are recorded, not raised.)"""


# ---------------------------------------------------------------------------- plan


def parse_values(text: str) -> List[str]:
    """The values of one swept field as written on the command line: ``start:stop:step``
    (stop included when the steps reach it to within 1e-9 of a step), or a comma list
    ``a,b,c`` (numbers or words). Returns the values as case-file text."""
    t = text.strip()
    if ":" in t:
        parts = t.split(":")
        if len(parts) != 3:
            raise SweepError(f"range {text!r}: allowed: start:stop:step, e.g. 200:1000:100")
        try:
            a, b, s = (float(p) for p in parts)
        except ValueError:
            raise SweepError(f"range {text!r}: start, stop and step must be numbers") from None
        if not all(math.isfinite(v) for v in (a, b, s)) or s <= 0 or b < a:
            raise SweepError(f"range {text!r}: allowed: finite start <= stop and a step > 0")
        n = int(math.floor((b - a) / s + 1e-9)) + 1
        if n > 10000:
            raise SweepError(f"range {text!r}: {n} values; allowed: at most 10000")
        return [_number_text(a + k * s) for k in range(n)]
    vals = [v.strip() for v in t.split(",")]
    if not vals or any(v == "" for v in vals):
        raise SweepError(f"values {text!r}: allowed: start:stop:step or a comma list a,b,c")
    return vals


def _number_text(x: float) -> str:
    r = round(x, 9)
    return str(int(r)) if r == int(r) and abs(r) < 1e15 else repr(r)


@dataclass(frozen=True)
class RunSpec:
    """One point of a sweep: its directory name, its case fields and its flow model."""

    name: str
    settings: Tuple[Tuple[str, str], ...]  # (table.key, value text), swept fields only
    flow: str

    def values(self) -> Dict[str, str]:
        return dict(self.settings)


def _slug(settings: Sequence[Tuple[str, str]], flow: str) -> str:
    parts = [f"{k.rpartition('.')[2]}={v}" for k, v in settings]
    s = "_".join(parts + [flow]) if parts else flow
    return re.sub(r"[^A-Za-z0-9=._+-]", "-", s)


def plan_runs(parameters: Mapping[str, Sequence], flows: Sequence[str]) -> List[RunSpec]:
    """The grid: every combination of the swept fields' values, for each flow model
    (flow outermost, then the fields in the order given)."""
    for f in flows:
        if f not in FLOWS:
            raise SweepError(f"flow {f!r}: allowed: {', '.join(FLOWS)}")
    if len(set(flows)) != len(flows) or not flows:
        raise SweepError(f"flows {list(flows)!r}: allowed: one or both of {', '.join(FLOWS)}")
    keys = list(parameters)
    for k in keys:
        if k.count(".") < 1 or k.startswith(".") or k.endswith("."):
            raise SweepError(f"field {k!r}: allowed: table.key, e.g. boundary.lung_pressure_pa")
        if k == "flow.model":
            raise SweepError("field 'flow.model': sweep the flow models with flows=/--flow")
    values = [[str(_value_text(v)) for v in parameters[k]] for k in keys]
    for k, v in zip(keys, values):
        if not v:
            raise SweepError(f"field {k!r}: no values")
    runs = []
    for flow in flows:
        for combo in product(*values):
            settings = tuple(zip(keys, combo))
            runs.append(RunSpec(_slug(settings, flow), settings, flow))
    names = [r.name for r in runs]
    if len(set(names)) != len(names):
        raise SweepError("two points of the sweep have the same values: repeated values?")
    return runs


def _value_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.integer, np.floating)):
        return _number_text(float(v))
    return str(v)


# ---------------------------------------------------------------------------- one run


def _write_json(path: str, obj: Any) -> None:
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1, default=_jsonable)
    os.replace(tmp, path)


def _jsonable(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def _read_json(path: str):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def run_point(task: Dict[str, Any]) -> Dict[str, Any]:
    """Runs (or resumes, or skips) one point of a sweep and returns its summary row.

    This is the function each Dask task calls; ``task`` is a plain dict (the sweep
    directory, the run's name, settings and flow, the options). It never raises for a
    failed run: the failure is the row's ``state`` and ``error``."""
    from voxrs import cli

    d = os.path.join(task["directory"], "runs", task["name"])
    os.makedirs(d, exist_ok=True)
    status_path = os.path.join(d, STATUS_FILE)
    status = _read_json(status_path)
    if status and status.get("state") in ("done", "failed"):
        if status["state"] == "done" or not task.get("retry_failed"):
            return {**summary_row(task, d, status), "ran": False}
    if status is not None:
        # A failed run tried again: its old end is not its end any more.
        os.remove(status_path)
    attempts = _read_json(os.path.join(d, ATTEMPTS_FILE)) or []
    attempts.append({"host": socket.gethostname(), "pid": os.getpid(), "started": time.time()})
    _write_json(os.path.join(d, ATTEMPTS_FILE), attempts)
    threads = int(task.get("threads") or 1)
    _set_threads(threads)
    ckpt = os.path.join(d, cli.CHECKPOINT)
    resumable = os.path.exists(ckpt) and os.path.exists(os.path.join(d, cli.RUN_SETTINGS))
    if resumable and not (status and status.get("state") == "failed"):
        argv = ["run", "--resume", d]
    else:
        argv = ["run", task["case_path"], "--out", d, "--overwrite", "--flow", task["flow"]]
        for k, v in task["settings"]:
            argv += ["--set", f"{k}={v}"]
        for opt in ("coupling", "predictor", "seal"):
            if task.get(opt):
                argv += [f"--{opt}", task[opt]]
    if task.get("duration_s") is not None:
        argv += ["--duration", repr(float(task["duration_s"]))]
    argv += ["--checkpoint-every", str(int(task.get("checkpoint_every", 100)))]
    argv += ["--save-every", str(int(task.get("save_every", 100)))]
    start = time.perf_counter()
    with open(os.path.join(d, LOG_FILE), "a") as log:
        log.write(
            f"== attempt {len(attempts)} on {socket.gethostname()} pid {os.getpid()}: "
            f"voxrs {' '.join(argv)}\n"
        )
        log.flush()
        with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            try:
                rc = cli.main(argv)
            except KeyboardInterrupt:
                rc = cli.EXIT_INTERRUPTED
            except SystemExit as e:  # argparse on a bad option
                rc = e.code if isinstance(e.code, int) else cli.EXIT_USAGE
    wall = time.perf_counter() - start
    summary = _read_json(os.path.join(d, "metrics.json"))
    error = None
    if rc != 0:
        error = (summary or {}).get("run_error") or _last_error(os.path.join(d, LOG_FILE))
        if rc == cli.EXIT_INTERRUPTED:
            error = "interrupted"
    status = {
        "state": "done" if rc == 0 else "failed",
        "error": error,
        "exit_code": rc,
        "task_wall_s": wall + sum(a.get("task_wall_s", 0.0) for a in attempts[:-1]),
        "attempts": len(attempts),
    }
    if rc == cli.EXIT_INTERRUPTED:
        # Not an end: a later sweep resumes it. Say so in the row without a status file.
        return {**summary_row(task, d, {**status, "state": "interrupted"}), "ran": True}
    attempts[-1]["task_wall_s"] = wall
    _write_json(os.path.join(d, ATTEMPTS_FILE), attempts)
    _write_json(status_path, status)
    return {**summary_row(task, d, status), "ran": True}


def _set_threads(n: int) -> None:
    import voxrs

    try:
        if voxrs.num_threads() != n:
            voxrs.set_num_threads(n)
    except Exception:  # the pool of this process is already fixed: keep it
        pass


def _last_error(log_path: str) -> str:
    try:
        with open(log_path) as f:
            lines = [ln.strip() for ln in f if ln.strip()]
    except OSError:
        return "no log"
    for ln in reversed(lines):
        if ln.startswith("voxrs: error:") or ln.startswith("voxrs: internal error"):
            return ln.split(":", 2)[-1].strip()
    return lines[-1] if lines else "the run failed without a message"


# ---------------------------------------------------------------------------- rows


def classify(t, width_m) -> str:
    """Below or above threshold, from the glottal width of a run without settled cycles:
    ``static`` when the width moves less than 1 um over the last quarter, ``decaying``
    when the peak-to-peak of the second half falls window by window to under half its
    first value, ``not settled`` otherwise."""
    w = np.asarray(width_m, float)
    n = len(w)
    if n < 8:
        return "not settled"
    if np.ptp(w[3 * n // 4 :]) < STATIC_WIDTH_PTP_M:
        return "static"
    half = w[n // 2 :]
    win = np.array_split(half, 4)
    ptp = np.array([np.ptp(x) for x in win])
    if np.all(np.diff(ptp) <= 1e-3 * ptp[0]) and ptp[-1] < 0.5 * ptp[0]:
        return "decaying"
    return "not settled"


def summary_row(task: Dict[str, Any], d: str, status: Dict[str, Any]) -> Dict[str, Any]:
    """The table row of one run from what its directory holds."""
    row: Dict[str, Any] = {"run": task["name"], "flow": task["flow"]}
    row.update(dict(task["settings"]))
    row.update(
        state=status.get("state"),
        regime="failed" if status.get("state") == "failed" else None,
        error=status.get("error"),
        attempts=status.get("attempts"),
        task_wall_s=status.get("task_wall_s"),
    )
    summary = _read_json(os.path.join(d, "metrics.json")) or {}
    row["simulated_s"] = summary.get("simulated_s")
    row["requested_s"] = task.get("duration_s")
    row["steps"] = summary.get("steps")
    row["wall_s"] = summary.get("wall_s")
    metrics = summary.get("metrics") or {}
    for k in METRIC_COLUMNS:
        row[k] = metrics.get(k)
    peaks = metrics.get("psd_peaks_hz")
    row["psd_peaks_hz"] = " ".join(f"{p:.1f}" for p in peaks) if peaks else None
    row["mouth_spl_db"] = row["mean_glottal_flow_m2_s"] = None
    row["max_glottal_width_mm"] = summary.get("max_glottal_width_mm")
    row["commit"] = summary.get("commit")
    rec = _record(d)
    if rec is not None:
        t, w = rec["t"], rec["glottal_width_m"]
        if row["simulated_s"] is None:  # a run still going or stopped: its last save
            row["simulated_s"] = float(t[-1])
        sel = _analysis_window(t, w, ok="error" not in metrics)
        if "p_m_pa" in rec and sel.any():
            p = rec["p_m_pa"][sel] - np.mean(rec["p_m_pa"][sel])
            rms = float(np.sqrt(np.mean(p * p)))
            row["mouth_spl_db"] = 20.0 * math.log10(rms / 2e-5) if rms > 0 else None
        if "flow_rate_m2_s" in rec and sel.any():
            row["mean_glottal_flow_m2_s"] = float(np.mean(rec["flow_rate_m2_s"][sel]))
        if status.get("state") == "done":
            row["regime"] = "oscillating" if "error" not in metrics else classify(t, w)
    elif status.get("state") == "done":
        row["regime"] = "oscillating" if metrics and "error" not in metrics else "not settled"
    return row


def _record(d: str) -> Optional[Dict[str, np.ndarray]]:
    from voxrs import results

    path = os.path.join(d, results.RESULT_FILE)
    if not os.path.exists(path):
        return None
    try:
        r = results.open_result(path).record
    except Exception:
        return None
    keys = ("t", "glottal_width_m", "p_m_pa", "flow_rate_m2_s")
    out = {k: np.asarray(r[k], float) for k in keys if k in r}
    return out if "t" in out and "glottal_width_m" in out and len(out["t"]) else None


def _analysis_window(t, w, ok: bool) -> np.ndarray:
    """The settled cycles when there are some, else the second half of the run."""
    from voxrs import analysis

    sel = np.zeros(len(t), bool)
    if ok:
        try:
            c = analysis.settled_periods(t, w)
            t0, t1 = c.start_time_s[c.first_settled], c.start_time_s[-1]
            sel = (t >= t0) & (t <= t1)
        except analysis.AnalysisInputError:
            sel[:] = False
    if not sel.any():
        sel[len(t) // 2 :] = True
    return sel


# ---------------------------------------------------------------------------- sweep


@dataclass
class SweepResult:
    """What a sweep produced: one row per run (``rows``), the directory, the timing."""

    directory: str
    parameters: Dict[str, List[str]]
    rows: List[Dict[str, Any]]
    wall_s: float
    workers: int
    timing: Dict[str, Any] = field(default_factory=dict)

    def column(self, key: str, flow: Optional[str] = None) -> List[Any]:
        return [r.get(key) for r in self.rows if flow is None or r["flow"] == flow]

    def threshold(self, key: str, flow: str) -> Optional[Tuple[Optional[float], Optional[float]]]:
        """The phonation threshold along the numeric field ``key`` for ``flow`` as
        ``(highest value below it, lowest value that oscillates)``, from the runs that
        ended (failed runs say nothing about it): ``(None, v)`` when no ended run below
        ``v`` is below threshold (the threshold is at most ``v``), ``(v, None)`` when no
        ended run oscillates; None when no run of that flow ended. Runs that failed
        inside that interval: :meth:`threshold_failures`."""
        pts = sorted(
            (float(r[key]), r["regime"])
            for r in self.rows
            if r["flow"] == flow and r.get("regime") not in (None, "failed")
        )
        if not pts:
            return None
        above = next((v for v, g in pts if g in ("oscillating", "not settled")), None)
        below = [v for v, g in pts if g in ("decaying", "static") and (above is None or v < above)]
        return (below[-1] if below else None, above)

    def threshold_failures(self, key: str, flow: str) -> List[float]:
        """The values of ``key`` whose ``flow`` runs failed inside the interval
        :meth:`threshold` gives (open at an unknown end): where the threshold could
        be but is not known to lie. Empty when no failed run is inside it."""
        th = self.threshold(key, flow)
        lo, hi = th if th is not None else (None, None)
        return sorted(
            float(r[key])
            for r in self.rows
            if r["flow"] == flow
            and r.get("regime") == "failed"
            and (lo is None or float(r[key]) > lo)
            and (hi is None or float(r[key]) < hi)
        )

    def plot(self, key: Optional[str] = None, path: Optional[str] = None):
        """The classic figure of a sweep (see :func:`plot_sweep`)."""
        return plot_sweep(self, key or next(iter(self.parameters)), path)


def sweep(
    case,
    parameters: Mapping[str, Union[str, Sequence]],
    flows: Sequence[str] = ("compressible",),
    out: str = "sweep",
    duration: Optional[float] = None,
    fixed: Sequence[str] = (),
    coupling: Optional[str] = None,
    predictor: Optional[str] = None,
    seal: Optional[str] = None,
    scheduler: Optional[str] = None,
    client=None,
    n_workers: int = 2,
    threads_per_worker: int = 1,
    checkpoint_every: int = 100,
    retry_failed: bool = False,
    progress: Optional[Callable[[Dict[str, Any]], None]] = None,
) -> SweepResult:
    """Runs the grid of ``parameters`` (field -> values, or a ``"start:stop:step"``
    string) for each of ``flows`` as independent Dask tasks, one directory per run under
    ``out/runs/``, and writes ``out/summary.csv`` and ``out/summary.json``.

    * ``case``: a case file path or a :class:`voxrs.Case`; ``fixed``: further
      ``"table.key=value"`` overrides applied to every run (like ``voxrs run --set``).
    * ``duration``, ``coupling``, ``predictor``, ``seal``: as ``voxrs run``'s options
      (default: the case's).
    * ``scheduler``: the address of a running Dask scheduler; ``client``: an existing
      ``distributed.Client``; neither: a ``LocalCluster`` of ``n_workers`` processes with
      ``threads_per_worker`` threads each, closed at the end. Each run uses
      ``threads_per_worker`` threads of voxrs.
    * ``checkpoint_every``: steps between checkpoints of each run; a run whose worker
      died resumes from its last one.
    * ``retry_failed``: run the points that failed in an earlier call again.
    * ``progress``: called with each run's row as it ends.

    Returns a :class:`SweepResult`. Raises :class:`SweepError` for a sweep that cannot be
    planned (before any run starts); failures of runs are in the rows."""
    from voxrs import Case, load_case
    from voxrs.case import with_overrides

    params = {
        k: parse_values(v) if isinstance(v, str) else [_value_text(x) for x in v]
        for k, v in parameters.items()
    }
    runs = plan_runs(params, list(flows))
    base = case if isinstance(case, Case) else load_case(str(case))
    if fixed:
        try:
            base = with_overrides(base, list(fixed))
        except Exception as e:
            raise SweepError(f"fixed fields: {e}") from None
    # Every point must be a valid case: check them all before starting anything.
    for r in runs:
        try:
            with_overrides(base, [f"{k}={v}" for k, v in r.settings])
        except Exception as e:
            raise SweepError(f"point {r.name}: {e}") from None
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise SweepError(f"duration: got {duration}; allowed: a time > 0 [s]")
    if threads_per_worker < 1 or n_workers < 1:
        raise SweepError("n_workers and threads_per_worker: allowed: at least 1")
    os.makedirs(os.path.join(out, "runs"), exist_ok=True)
    case_path = os.path.abspath(os.path.join(out, "case.toml"))
    plan = {
        "case": base.name,
        "case_toml": base.toml,
        "parameters": params,
        "flows": list(flows),
        "duration_s": duration,
        "coupling": coupling,
        "predictor": predictor,
        "seal": seal,
        "runs": [r.name for r in runs],
    }
    _check_plan(out, plan)
    with open(case_path, "w") as f:
        f.write(base.toml)
    _write_json(os.path.join(out, PLAN_FILE), plan)
    common = {
        "directory": os.path.abspath(out),
        "case_path": case_path,
        "duration_s": duration,
        "coupling": coupling,
        "predictor": predictor,
        "seal": seal,
        "threads": threads_per_worker,
        "checkpoint_every": checkpoint_every,
        "retry_failed": retry_failed,
    }
    tasks = [{**common, "name": r.name, "settings": list(r.settings), "flow": r.flow} for r in runs]
    start = time.perf_counter()
    rows, workers = _run_tasks(tasks, scheduler, client, n_workers, threads_per_worker, progress)
    wall = time.perf_counter() - start
    order = {r.name: i for i, r in enumerate(runs)}
    rows.sort(key=lambda row: order[row["run"]])
    timing = _timing(rows, wall, workers)
    for row in rows:
        row.pop("ran", None)
    result = SweepResult(os.path.abspath(out), params, rows, wall, workers, timing)
    write_summary(result)
    return result


def _check_plan(out: str, plan: Dict[str, Any]) -> None:
    old = _read_json(os.path.join(out, PLAN_FILE))
    if old is None:
        return
    for k in ("case_toml", "duration_s", "coupling", "predictor", "seal"):
        if old.get(k) != plan[k]:
            what = "the case" if k == "case_toml" else k
            raise SweepError(
                f"out: '{out}' holds a sweep with another {what}; choose another directory "
                "(a sweep resumed must keep its case and options; points may be added)"
            )


def _run_tasks(tasks, scheduler, client, n_workers, threads_per_worker, progress):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError('sweeps need Dask: pip install "dask[distributed]"') from None
    own_cluster = own_client = None
    if client is None:
        if scheduler:
            client = own_client = Client(scheduler)
        else:
            own_cluster = LocalCluster(
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # any free port: several sweeps may run at once
                env={"RAYON_NUM_THREADS": str(threads_per_worker)},
            )
            client = own_client = Client(own_cluster)
    try:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        futures = {
            client.submit(run_point, t, key=f"voxrs-run-{t['name']}", pure=False): t for t in tasks
        }
        rows = []
        for fut in as_completed(futures):
            t = futures[fut]
            try:
                row = fut.result()
            except Exception as e:  # the task itself could not run (KilledWorker, ...)
                row = _lost_row(t, e)
            rows.append(row)
            if progress is not None:
                progress(row)
        return rows, workers
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _lost_row(task: Dict[str, Any], e: BaseException) -> Dict[str, Any]:
    """A run whose task never returned: the engine's error becomes its record."""
    d = os.path.join(task["directory"], "runs", task["name"])
    attempts = _read_json(os.path.join(d, ATTEMPTS_FILE)) or []
    status = {
        "state": "failed",
        "error": f"the task did not complete: {type(e).__name__}: {e}",
        "exit_code": None,
        "task_wall_s": None,
        "attempts": len(attempts),
    }
    os.makedirs(d, exist_ok=True)
    _write_json(os.path.join(d, STATUS_FILE), status)
    return summary_row(task, d, status)


def _timing(rows, wall, workers) -> Dict[str, Any]:
    """The engine's overhead: the sweep's wall time against the sum of the wall times of
    the runs it ran (each run's task from start to end, its case setup and report
    included; runs skipped because they ended in an earlier call are not counted)."""
    sums = [
        r["task_wall_s"]
        for r in rows
        if r.get("ran") and isinstance(r.get("task_wall_s"), (int, float))
    ]
    total = float(sum(sums))
    return {
        "sweep_wall_s": wall,
        "workers": workers,
        "runs": len(rows),
        "runs_ran": len(sums),
        "sum_task_wall_s": total,
        # 1 for a perfect engine: no idle worker, no overhead.
        "parallel_efficiency": total / (wall * workers) if wall > 0 and sums else None,
    }


def write_summary(result: SweepResult) -> Tuple[str, str]:
    """Writes ``summary.csv`` (one row per run) and ``summary.json`` (the rows, the
    swept fields, the timing, the thresholds) in the sweep's directory."""
    rows = result.rows
    cols: List[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    csv_path = os.path.join(result.directory, SUMMARY_CSV)
    with open(csv_path + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: "" if r.get(k) is None else r.get(k) for k in cols})
    os.replace(csv_path + ".tmp", csv_path)
    thresholds, unknown = {}, {}
    for key in result.parameters:
        for flow in sorted({r["flow"] for r in rows}):
            try:
                th = result.threshold(key, flow)
            except (TypeError, ValueError):
                th = None  # not a numeric field
            if th is not None:
                thresholds.setdefault(key, {})[flow] = list(th)
                failed = result.threshold_failures(key, flow)
                if failed:
                    unknown.setdefault(key, {})[flow] = failed
    json_path = os.path.join(result.directory, SUMMARY_JSON)
    _write_json(
        json_path,
        {
            "parameters": result.parameters,
            "timing": result.timing,
            "thresholds": thresholds,
            # Failed runs inside a threshold interval: it could lie there too.
            "threshold_failed_runs": unknown,
            "rows": rows,
            # The build of the runs (one, or each of several after a retry).
            "commit": _run_commits(rows),
        },
    )
    return csv_path, json_path


def _run_commits(rows) -> Union[str, List[str], None]:
    found = sorted({r["commit"] for r in rows if r.get("commit")})
    if not found:
        from voxrs import _core

        return getattr(_core, "__commit__", None)
    return found[0] if len(found) == 1 else found


def collect(directory: str) -> SweepResult:
    """The table of a sweep as its run directories hold it now, without running
    anything: ended runs as they ended, the others (running, interrupted, not started)
    with ``state = "incomplete"``. Writes ``summary.csv`` and ``summary.json`` (keeping
    the timing of the last call that ran the sweep)."""
    plan = _read_json(os.path.join(directory, PLAN_FILE))
    if plan is None:
        raise SweepError(f"'{directory}' holds no {PLAN_FILE} (not a sweep)")
    params = plan["parameters"]
    by_name = {r.name: r for r in plan_runs(params, plan["flows"])}
    rows = []
    for name in plan["runs"]:
        r = by_name.get(name)
        if r is None:
            continue
        task = {"name": name, "flow": r.flow, "settings": list(r.settings),
                "duration_s": plan.get("duration_s")}  # fmt: skip
        d = os.path.join(directory, "runs", name)
        status = _read_json(os.path.join(d, STATUS_FILE)) or {"state": "incomplete"}
        if status.get("attempts") is None:
            status["attempts"] = len(_read_json(os.path.join(d, ATTEMPTS_FILE)) or [])
        rows.append(summary_row(task, d, status))
    old = _read_json(os.path.join(directory, SUMMARY_JSON)) or {}
    t = old.get("timing") or {}
    res = SweepResult(
        os.path.abspath(directory),
        params,
        rows,
        float(t.get("sweep_wall_s") or 0.0),
        int(t.get("workers") or 1),
        t,
    )
    write_summary(res)
    return res


def open_sweep(directory: str) -> SweepResult:
    """A finished (or partly finished) sweep read back from its ``summary.json``."""
    s = _read_json(os.path.join(directory, SUMMARY_JSON))
    if s is None:
        raise SweepError(f"'{directory}' holds no {SUMMARY_JSON} (not a finished sweep)")
    t = s.get("timing") or {}
    return SweepResult(
        os.path.abspath(directory),
        s["parameters"],
        s["rows"],
        float(t.get("sweep_wall_s") or 0.0),
        int(t.get("workers") or 1),
        t,
    )


# ---------------------------------------------------------------------------- figure

PANELS = (
    ("f0_hz", "f0 [Hz]"),
    ("wg_max_mm", "W_g^max [mm]"),
    ("oq", "OQ [-]"),
    ("sq", "SQ [-]"),
    ("mouth_spl_db", "mouth SPL [dB]"),
    ("mean_glottal_flow_m2_s", "mean U_g [L/s per m]"),
)


def plot_sweep(result: SweepResult, key: str, path: Optional[str] = None):
    """f0, W_g^max, OQ, SQ, the mouth sound pressure level and the mean glottal flow
    against the swept numeric field ``key``, one line per flow model. Runs that
    oscillate are filled markers; below threshold (decaying, static) open markers
    (their SPL and flow only); failed runs a cross on the axis; the threshold interval
    of each flow model a shaded band. Returns the figure (saved to ``path`` if given)."""
    from voxrs.plotting import _pyplot

    plt = _pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(11, 6.2), sharex=True)
    colors = {"compressible": "tab:blue", "incompressible": "tab:orange"}
    flows = [f for f in FLOWS if any(r["flow"] == f for r in result.rows)]
    for ax, (col, label) in zip(axes.flat, PANELS):
        for i, flow in enumerate(flows):
            rs = sorted((r for r in result.rows if r["flow"] == flow), key=lambda r: float(r[key]))
            scale = 1e3 if col == "mean_glottal_flow_m2_s" else 1.0
            osc = [
                (float(r[key]), r[col] * scale)
                for r in rs
                if r.get("regime") == "oscillating" and r.get(col) is not None
            ]
            if osc:
                ax.plot(*zip(*osc), "o-", color=colors[flow], ms=5)
            low = [
                (float(r[key]), r[col] * scale)
                for r in rs
                if r.get("regime") in ("decaying", "static", "not settled")
                and r.get(col) is not None
            ]
            if low:
                ax.plot(*zip(*low), "o", mfc="none", color=colors[flow], ms=5)
            bad = [float(r[key]) for r in rs if r.get("regime") == "failed"]
            if bad:
                # On the axis, one row per air model (x in data, y in axes units).
                ax.plot(
                    bad,
                    [0.03 + 0.06 * i] * len(bad),
                    "x",
                    color=colors[flow],
                    ms=7,
                    transform=ax.get_xaxis_transform(),
                    clip_on=False,
                )
            th = result.threshold(key, flow)
            if th and th[0] is not None and th[1] is not None:
                ax.axvspan(th[0], th[1], color=colors[flow], alpha=0.12, lw=0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(key)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=colors[f], marker="o", label=f) for f in flows]
    handles += [
        Line2D([], [], color="0.4", marker="o", mfc="none", ls="none", label="below threshold"),
        Line2D([], [], color="0.4", marker="x", ls="none", label="failed"),
    ]
    axes[0, 0].legend(handles=handles, fontsize=7)
    fig.suptitle(
        f"sweep of {key}: filled = oscillating, open = below threshold or not settled, "
        "x = failed; band = threshold",
        fontsize=9,
    )
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=130)
    return fig


def print_row(row: Dict[str, Any], file=sys.stderr) -> None:
    """One line per finished run (the CLI's progress)."""
    bits = [f"{row['run']}: {row.get('state')}"]
    if row.get("regime"):
        bits.append(row["regime"])
    if row.get("f0_hz") is not None:
        bits.append(f"f0 {row['f0_hz']:.1f} Hz, Wg_max {row['wg_max_mm']:.3f} mm")
    if row.get("error"):
        bits.append(str(row["error"])[:200])
    print(", ".join(bits), file=file, flush=True)
