"""The coupled phonation simulation: ``voxrs.Simulation`` and its ``Result``.

The model of the paper (both folds, pre-adduction, contact with friction, the airway
of the case, glottal closure) runs in Rust (``crates/coupling``); this module steps
it, reads its recorded signals and hands them to :mod:`voxrs.analysis`.

    import voxrs
    sim = voxrs.Simulation("cases/vowel_i.toml", flow="compressible")
    result = sim.run(0.2, progress=True)
    print(result.metrics())
    result.plot_waveforms("fig4.png")

A long run can be written to a checkpoint and continued from it, bit for bit as if it
had not stopped (docs/restart.md):

    sim.run(0.1, checkpoint="run.ckpt")        # or sim.save_checkpoint("run.ckpt")
    sim = voxrs.Simulation.resume("cases/vowel_i.toml", "run.ckpt", flow="compressible")
    sim.run(0.1)
"""

from __future__ import annotations

import json
import os
import sys
import time as _time
import warnings
from typing import Any, Callable, Dict, Optional, Union

import numpy as np

from . import _core, analysis
from .case import Case, load_case

__all__ = ["Simulation", "Result", "load_result", "checkpoint_info"]


def _as_case(case: Union[str, os.PathLike, Case]) -> Case:
    if isinstance(case, Case):
        return case
    if isinstance(case, (str, os.PathLike)):
        return load_case(os.fspath(case))
    raise _core.InputError(
        "Simulation: case must be a voxrs.Case or the path of a case file, "
        f"not {type(case).__name__}"
    )


def _as_path(path: Union[str, os.PathLike], what: str) -> str:
    if isinstance(path, (str, os.PathLike)):
        return os.fspath(path)
    raise _core.InputError(f"{what} must be a path (str or os.PathLike), not {type(path).__name__}")


def checkpoint_info(path: Union[str, os.PathLike]) -> Dict[str, Any]:
    """What the checkpoint file at ``path`` says about itself, without building a model
    (its frame and checksum are checked; a damaged file raises
    :class:`voxrs.CheckpointError`): ``bytes``, ``format_version``, ``voxrs_version``,
    ``threads`` (of the run that wrote it), ``steps``, ``time_s``, ``fingerprint_hash``
    and ``fingerprint``, the case fields, options and model the run was built from
    (``{"case:<field>" | "option:<name>" | "model:<property>": value}``)."""
    return dict(_core.checkpoint_info(_as_path(path, "checkpoint_info: path")))


class _LevelQueries:
    """The queries of a run at its current (a live Simulation) or last recorded (a
    Result) time level, from ``_last(key)`` and ``_probe_names()``."""

    def glottal_width(self) -> float:
        """Smallest distance in x between the folds [m]."""
        return self._last("glottal_width_m")

    def fold_edges(self) -> np.ndarray:
        """x of the most medial point of the left and the right fold [m]."""
        return np.array([self._last("left_edge_x_m"), self._last("right_edge_x_m")])

    def probes(self) -> Dict[str, Dict[str, float]]:
        """Pressure [Pa] and flow velocity along the airway [m/s] at each probe."""
        return {
            n: {"p_pa": self._last(f"p_{n}_pa"), "v_m_s": self._last(f"v_{n}_m_s")}
            for n in self._probe_names()
        }

    def glottal_flow(self) -> float:
        """Glottal flow rate U_g [m^2/s] (per unit depth)."""
        return self._last("flow_rate_m2_s")

    def contact_elements(self) -> int:
        """Medial contact elements of the left fold in contact (of 24)."""
        return int(self._last("contact_elements"))


class Simulation(_LevelQueries):
    """The paper's coupled model of ``case`` (a :class:`voxrs.Case` or a path).

    ``flow`` ("compressible" / "incompressible") overrides the case's ``[flow] model``
    and ``dt`` [s] its ``[time] step_s``. ``coupling`` (default: the case's ``[time]
    coupling``, itself "explicit" when absent) is "explicit" (the paper's
    staggered scheme, one pass a step) or "implicit" (sub-iterations with Aitken
    relaxation until the interface displacement changes by less than ``tolerance``
    times its step increment, at most ``max_subiterations``). ``predictor`` says where
    the fluid mesh is taken at the new time level: "previous" (the solid's last
    position, as the paper) or "linear" (``u + dt v``); default: the case's ``[time]
    predictor``, itself "previous" when absent. ``acceleration`` says how the
    implicit sub-iterations find the next interface position: "aitken" (relaxation)
    or "iqn-ils" (interface quasi-Newton, for strong added mass: incompressible air
    in a nearly closed glottis); default: the case's ``[time] acceleration``, itself
    "aitken" when absent. ``seal`` says which glottal
    rows below the closure gap stop the flow (default: the case's
    ``[boundary] closure_seal``, itself "downstream" when absent): "downstream" (the two rows on the
    supraglottal side; the air below them keeps the subglottal pressure on the
    folds), "whole" (all of them) or "valve" (none: the cells beside each row below
    the gap resist the flow as the folds' real gap there would, so the glottis closes
    as a valve; docs/coupling.md).

    Building it runs the pre-adduction and puts the air at rest around the folds with
    the lung pressure at the trachea. Every step records the signals (see
    :meth:`history`); a failed step raises and leaves the simulation, and what was
    recorded, as it was.

    Checkpoints (docs/restart.md): :meth:`save_checkpoint` writes everything the run's
    future depends on (flow, structure, contact, closure, the solvers' kept factors,
    the recorded history) to a file; ``checkpoint`` (a path, or use :meth:`resume`)
    builds the model of ``case`` with these options and continues from such a file
    instead of from rest. The continued run is bit for bit the run that wrote the
    checkpoint would have been (same voxrs build and number of threads). The case and
    the options must be those of that run: a checkpoint of another case, other
    options, or a damaged or truncated file raises :class:`voxrs.CheckpointError`
    naming what differs or what is wrong.
    """

    def __init__(
        self,
        case: Union[str, os.PathLike, Case],
        flow: Optional[str] = None,
        coupling: Optional[str] = None,
        predictor: Optional[str] = None,
        dt: Optional[float] = None,
        rho_inf: float = 0.8,
        hht_alpha: float = -0.05,
        tolerance: float = 1e-3,
        max_subiterations: int = 20,
        seal: Optional[str] = None,
        checkpoint: Union[str, os.PathLike, None] = None,
        acceleration: Optional[str] = None,
    ):
        self.case = _as_case(case)
        if checkpoint is not None:
            checkpoint = _as_path(checkpoint, "Simulation: checkpoint")
            threads = checkpoint_info(checkpoint)["threads"]
            if threads != _core.num_threads():
                warnings.warn(
                    f"the checkpoint {checkpoint} was written by a run on {threads} threads, "
                    f"this one has {_core.num_threads()}: the run continues correctly, but "
                    "not bit for bit as it would have (voxrs.set_num_threads)",
                    stacklevel=2,
                )
        self._sim = _core.PhonationSimulation(
            self.case.data,
            flow=flow,
            coupling=coupling,
            predictor=predictor,
            dt=dt,
            rho_inf=rho_inf,
            hht_alpha=hht_alpha,
            tolerance=tolerance,
            max_subiterations=max_subiterations,
            seal=seal,
            checkpoint=checkpoint,
            acceleration=acceleration,
        )
        self.options = {
            "flow": self._sim.flow_model,
            "coupling": self._sim.coupling,
            "predictor": self._sim.predictor,
            "dt_s": self._sim.dt,
            "rho_inf": rho_inf,
            "hht_alpha": hht_alpha,
            "tolerance": tolerance,
            "max_subiterations": max_subiterations,
            "seal": self._sim.seal,
            "acceleration": self._sim.acceleration,
        }

    @classmethod
    def resume(
        cls,
        case: Union[str, os.PathLike, Case],
        checkpoint: Union[str, os.PathLike],
        **options: Any,
    ) -> "Simulation":
        """The run of ``case`` continued from the ``checkpoint`` file that
        :meth:`save_checkpoint` (or :meth:`run` with ``checkpoint``) wrote:
        ``Simulation(case, **options, checkpoint=checkpoint)``. ``options`` (``flow``,
        ``coupling``, ``dt``, ...) must be those the run was built with; the case may
        differ only in fields that do not change the run (its name and description,
        ``time.duration_s``, the ``[output]`` settings but the probes). Otherwise, or
        for a damaged file, :class:`voxrs.CheckpointError` names what differs. The
        history of the run so far comes back with it; the next steps are bit for bit
        those the run would have taken."""
        return cls(case, checkpoint=checkpoint, **options)

    def save_checkpoint(self, path: Union[str, os.PathLike]) -> Dict[str, Any]:
        """Writes a checkpoint of the run to ``path`` (atomically: a temporary file
        beside it, synced and renamed over it, so a kill while writing leaves the
        previous file intact) and returns what :func:`voxrs.checkpoint_info` reads from
        it (``bytes``, ``steps``, ``time_s``, ...). Continue with :meth:`resume`."""
        return dict(self._sim.save_checkpoint(_as_path(path, "save_checkpoint: path")))

    # -- stepping -----------------------------------------------------------------
    def step(self, n: int = 1) -> Dict[str, Any]:
        """Advances ``n`` coupled steps (GIL released); returns the last step's report."""
        return dict(self._sim.step(n))

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return self._sim.time

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return self._sim.dt

    @property
    def steps(self) -> int:
        """Coupled steps taken."""
        return self._sim.steps

    @property
    def flow_model(self) -> str:
        return self._sim.flow_model

    @property
    def coupling(self) -> str:
        """The coupling scheme: "explicit" or "implicit"."""
        return self._sim.coupling

    @property
    def predictor(self) -> str:
        """The interface predictor: "previous" or "linear"."""
        return self._sim.predictor

    @property
    def seal(self) -> str:
        """How the closed glottis stops the flow: "downstream", "whole" or "valve"."""
        return self._sim.seal

    @property
    def mesh_rebases(self) -> int:
        """How many times the air mesh motion was re-linearized about the current mesh
        (``[flow] mesh_motion = "incremental"``; 0 for the reference motion)."""
        return self._sim.mesh_rebases

    # -- queries (current time level) ---------------------------------------------
    def history(self) -> Dict[str, np.ndarray]:
        """The signals recorded at every time level, initial state first (dict of numpy
        arrays, SI units in the keys). Keys include ``t``, ``glottal_width_m``,
        ``width_inferior_m``, ``width_superior_m``, ``left_edge_x_m``,
        ``right_edge_x_m``, ``p_<probe>_pa`` and ``v_<probe>_m_s`` for the probes s,
        g, e, m, ``flow_rate_m2_s`` (U_g), ``glottal_velocity_m_s`` (v_g, the flow
        velocity at probe g), ``mach``, ``contact_elements``, ``contact_length_m``
        (EGG), energies and works [J/m], and the wall time of each phase [s]."""
        h = {k: np.asarray(v) for k, v in self._sim.history().items()}
        if "v_g_m_s" in h:
            h["glottal_velocity_m_s"] = h["v_g_m_s"]
        return h

    def _last(self, key: str) -> float:
        return float(self._sim.history(last_only=True)[key])

    def _probe_names(self):
        return self._sim.probe_names

    def displacement(self, nodes) -> np.ndarray:
        """Displacement [m] of fold nodes (indices of the fold mesh), shape (k, 2)."""
        return np.asarray(self._sim.displacement(nodes))

    def fields(self) -> Dict[str, np.ndarray]:
        """Current air node positions, velocity, pressure, and deformed fold nodes."""
        return dict(self._sim.fields())

    def phase_times(self) -> Dict[str, float]:
        """Wall time spent in each phase so far [s]."""
        return dict(self._sim.phase_times())

    def preadduction(self) -> Dict[str, float]:
        """What the pre-adduction gave (contact elements, length, pressure)."""
        return dict(self._sim.preadduction())

    # -- running ------------------------------------------------------------------
    def run(
        self,
        duration: float,
        progress: Union[bool, Callable[[float, float], None], None] = None,
        chunk: int = 10,
        checkpoint: Union[str, os.PathLike, None] = None,
        checkpoint_every: int = 100,
    ) -> "Result":
        """Steps until ``time >= start + duration`` [s] and returns the :class:`Result`
        of the whole run so far. ``progress``: True prints a line every ``chunk``
        steps; a callable gets ``(time, end)``. If a step fails, the error is raised
        with the result up to then as its ``result`` attribute.

        ``checkpoint`` (a path): a checkpoint of the run is written there every
        ``checkpoint_every`` steps, at the end, and when the run is interrupted
        (Ctrl-C); each replaces the last (see :meth:`save_checkpoint`,
        :meth:`resume`). The one written on Ctrl-C continues as this process would
        have after the interruption (the step cut off may have refreshed the flow's
        kept LU factors, so it can differ in round-off from a run never interrupted);
        the others continue bit for bit as the run itself."""
        if not (isinstance(duration, (int, float)) and np.isfinite(duration) and duration > 0):
            raise _core.InputError(
                f"Simulation.run: duration = {duration!r} must be a time > 0 [s]"
            )
        if checkpoint is not None:
            checkpoint = _as_path(checkpoint, "Simulation.run: checkpoint")
            if not (isinstance(checkpoint_every, int) and checkpoint_every >= 1):
                raise _core.InputError(
                    f"Simulation.run: checkpoint_every = {checkpoint_every!r} must be an "
                    "integer >= 1 (steps)"
                )
        end = self.time + float(duration)
        n_total = int(round((end - self.time) / self.dt))
        start = _time.perf_counter()
        done = 0
        try:
            while done < n_total:
                k = min(chunk, n_total - done)
                if checkpoint is not None:
                    k = min(k, checkpoint_every - self.steps % checkpoint_every)
                self.step(k)
                done += k
                if checkpoint is not None and (
                    self.steps % checkpoint_every == 0 or done == n_total
                ):
                    self.save_checkpoint(checkpoint)
                if callable(progress):
                    progress(self.time, end)
                elif progress:
                    el = _time.perf_counter() - start
                    rate = el / done
                    print(
                        f"  t = {self.time * 1e3:7.2f} ms of {end * 1e3:.1f} ms, "
                        f"width {self.glottal_width() * 1e3:.3f} mm, {rate * 1e3:.0f} ms/step, "
                        f"{rate * (n_total - done):.0f} s left",
                        file=sys.stderr,
                        flush=True,
                    )
        except KeyboardInterrupt as e:
            # The interrupted step left the run at its start: a state to continue from.
            if checkpoint is not None:
                self.save_checkpoint(checkpoint)
            e.result = self.result(wall_s=_time.perf_counter() - start)
            raise
        except BaseException as e:
            e.result = self.result(wall_s=_time.perf_counter() - start)
            raise
        return self.result(wall_s=_time.perf_counter() - start)

    def result(self, wall_s: Optional[float] = None) -> "Result":
        """The run so far as a :class:`Result`."""
        meta = {
            "case": self.case.path if hasattr(self.case, "path") else None,
            "case_name": self.case.config["case"]["name"],
            "closure_gap_m": self.case.config["boundary"]["closure_gap_mm"] * 1e-3,
            "psd_window": self.case.config["output"]["psd_window"],
            "options": self.options,
            "wall_s": wall_s,
            "steps": self.steps,
            "preadduction": self.preadduction(),
            "mesh_rebases": self.mesh_rebases,
            "version": _core.__version__,
            "commit": getattr(_core, "__commit__", "unknown"),
            "probe_names": list(self._sim.probe_names),
        }
        return Result(self.history(), meta)


class Result(_LevelQueries):
    """The recorded signals of a run (``record``, a dict of numpy arrays) and its
    metadata (``meta``); :meth:`metrics` computes the paper's quantities."""

    def __init__(self, record: Dict[str, np.ndarray], meta: Dict[str, Any]):
        self.record = record
        self.meta = meta

    # -- the queries of a live Simulation, at the last recorded time level ----------
    def history(self) -> Dict[str, np.ndarray]:
        """The recorded signals (as :meth:`Simulation.history`)."""
        return dict(self.record)

    def _last(self, key: str) -> float:
        x = self.record.get(key)
        if x is None or len(x) == 0:
            raise _core.InputError(f"Result: the record has no '{key}'")
        return float(x[-1])

    @property
    def time(self) -> float:
        """Time of the last recorded level [s]."""
        return self._last("t")

    @property
    def steps(self) -> int:
        """Coupled steps the run took."""
        return int(self.meta.get("steps", len(self.record.get("t", [])) - 1))

    def _probe_names(self):
        return self.meta.get("probe_names") or sorted(
            k[2:-3] for k in self.record if k.startswith("p_") and k.endswith("_pa")
        )

    @property
    def duration_s(self) -> float:
        t = self.record["t"]
        return float(t[-1] - t[0]) if len(t) else 0.0

    def at_alpha_levels(self, key: str):
        """A recorded signal at the air's alpha levels: ``(t, values)`` with
        ``t_{n+alpha_f} = t_n + alpha_f (t_{n+1} - t_n)`` and
        ``x_n + alpha_f (x_{n+1} - x_n)``, one entry per step, ``alpha_f = 1 / (1 +
        rho_inf)`` of the run's flow scheme (``meta["options"]["rho_inf"]``).

        The air's discrete equations hold there, and the forces on the folds are
        taken there; the recorded values are those at the steps' ends, where the
        pressures carry the generalized-alpha scheme's two-step mode (strongly in
        incompressible air after a sudden closure; docs/results.md). For a probe in a
        moving part of the air mesh (g) the values are those at the probe's point,
        not at the nodes' alpha-level positions."""
        x = self.record.get(key)
        if x is None:
            raise _core.InputError(
                f"Result.at_alpha_levels: the record has no '{key}'; allowed: "
                + ", ".join(sorted(self.record))
            )
        rho_inf = (self.meta.get("options") or {}).get("rho_inf")
        if not isinstance(rho_inf, (int, float)) or not 0.0 <= rho_inf <= 1.0:
            raise _core.InputError(
                f"Result.at_alpha_levels: the run's rho_inf is {rho_inf!r} "
                "(meta['options']['rho_inf']); allowed: a number in [0, 1]"
            )
        af = 1.0 / (1.0 + float(rho_inf))
        x = np.asarray(x, dtype=float)
        t = np.asarray(self.record["t"], dtype=float)
        return t[:-1] + af * np.diff(t), x[:-1] + af * np.diff(x)

    def _analysis_record(self) -> Dict[str, np.ndarray]:
        r = self.record
        out = {k: r[k] for k in ("t", "glottal_width_m") if k in r}
        for src, dst in (
            ("flow_rate_m2_s", "flow_rate_m2_s"),
            ("glottal_velocity_m_s", "glottal_velocity_m_s"),
            ("v_g_m_s", "glottal_velocity_m_s"),
            ("p_m_pa", "p_m_pa"),
            ("p_s_pa", "p_s_pa"),
            ("p_e_pa", "p_e_pa"),
            ("mach", "mach"),
            ("width_inferior_m", "width_inferior_m"),
            ("width_superior_m", "width_superior_m"),
            ("left_edge_x_m", "left_edge_x_m"),
            ("right_edge_x_m", "right_edge_x_m"),
            ("contact_length_m", "contact_length_m"),
        ):
            if src in r and dst not in out:
                out[dst] = r[src]
        return out

    def metrics(self, **settle) -> Dict[str, Any]:
        """Wg_max, OQ, ClQ, SQ, f0 over the settled cycles, the formant peaks of the
        mouth-pressure PSD (512-sample Hamming), the largest glottal velocity and
        Mach number (see :func:`voxrs.analysis.metrics`). The glottis counts as
        closed while the folds touch (width 0)."""
        return analysis.metrics(
            self._analysis_record(),
            closure_threshold_m=0.0,
            psd_window=int(self.meta.get("psd_window") or 512),
            **settle,
        )

    def plot_waveforms(self, path: Optional[str] = None, **kw):
        """The paper's Fig. 4 panels for this run (see :func:`voxrs.analysis.plot_waveforms`)."""
        return analysis.plot_waveforms(self._analysis_record(), path=path, **kw)

    def to_wav(
        self,
        path: str,
        rate_hz: int = 44100,
        signal: str = "p_m_pa",
        radiation: bool = False,
        settled: bool = True,
        peak: float = 0.9,
        min_full_scale_pa: float = 1.0,
    ) -> Dict[str, Any]:
        """Writes the mouth pressure as a 16-bit mono WAV file, so the vowel can be heard.

        * The part written is the settled cycles (``settled=True``, when they can be
          found; otherwise, and with ``settled=False``, the second half of the run:
          the start-up transient is left out; all of a run under 16 samples).
        * The signal is band-limited resampled from the simulation's rate to
          ``rate_hz`` (zero-padding of its spectrum: an ideal low-pass at the original
          Nyquist frequency, so no images), its mean removed, a 5 ms raised-cosine
          fade at each end, and normalized so its largest sample is ``peak`` of full
          scale, but with full scale at least ``min_full_scale_pa`` (1 Pa, 94 dB SPL):
          a nearly silent run (closed folds) stays nearly silent instead of having its
          numerical noise raised to full scale.
        * ``radiation=True`` applies the radiation at the lips as a first difference
          (``p[n] - p[n-1]``, +6 dB/octave: the far-field pressure of a small piston is
          the time derivative of its volume velocity), for a brighter, more natural
          sound from the in-tract pressure.

        Returns ``{"path", "rate_hz", "samples", "duration_s", "from_s", "scale_pa"}``
        (``scale_pa``: the pressure of full scale before normalization)."""
        import wave

        r = self.record
        if signal not in r:
            raise _core.InputError(f"to_wav: signal '{signal}' is not in the record")
        t, x = np.asarray(r["t"], float), np.asarray(r[signal], float)
        if len(t) < 8:
            raise _core.InputError(f"to_wav: {len(t)} samples; allowed: at least 8")
        if not (isinstance(rate_hz, int) and 8000 <= rate_hz <= 192000):
            raise _core.InputError(
                f"to_wav: rate_hz = {rate_hz!r}; allowed: an integer 8000 to 192000"
            )
        if not (0.0 < peak <= 1.0):
            raise _core.InputError(f"to_wav: peak = {peak!r}; allowed: (0, 1]")
        start = len(t) // 2 if len(t) >= 16 else 0  # a very short run: all of it
        if settled:
            try:
                cyc = analysis.settled_periods(t, r["glottal_width_m"])
                start = int(cyc.settled_samples.start)
            except analysis.AnalysisInputError:
                pass
        t, x = t[start:], x[start:]
        dt = float(np.median(np.diff(t)))
        # Uniform samples (cut steps make the record uneven).
        tu = t[0] + dt * np.arange(int(round((t[-1] - t[0]) / dt)) + 1)
        x = np.interp(tu, t, x)
        if radiation:
            x = np.diff(x, prepend=x[0])
        x = x - x.mean()
        n_in = len(x)
        n_out = int(round(n_in * rate_hz * dt))
        spec = np.fft.rfft(x)
        out = np.fft.irfft(spec, n_out) * (n_out / n_in)
        fade = min(len(out) // 4, int(0.005 * rate_hz))
        if fade > 1:
            w = 0.5 * (1 - np.cos(np.pi * np.arange(fade) / fade))
            out[:fade] *= w
            out[-fade:] *= w[::-1]
        m = float(np.abs(out).max())
        scale = max(m / peak, min_full_scale_pa)
        pcm = np.round(out / scale * 32767).astype("<i2")
        with wave.open(str(path), "wb") as f:
            f.setnchannels(1)
            f.setsampwidth(2)
            f.setframerate(rate_hz)
            f.writeframes(pcm.tobytes())
        return {
            "path": str(path),
            "rate_hz": rate_hz,
            "samples": int(len(pcm)),
            "duration_s": len(pcm) / rate_hz,
            "from_s": float(t[0]),
            "scale_pa": scale,
        }

    def save(self, path: str) -> None:
        """Writes the record and metadata: an HDF5 result file when ``path`` ends in
        ``.h5`` or ``.hdf5`` (the format of ``voxrs run``, docs/results.md, with the
        metrics), otherwise a ``.npz`` file. :func:`voxrs.open_result` reads both."""
        if str(path).endswith((".h5", ".hdf5")):
            from .results import write_result

            write_result(path, self, getattr(self, "case_toml", None))
            return
        np.savez_compressed(path, __meta__=json.dumps(self.meta, default=str), **self.record)


def load_result(path: str) -> Result:
    """Reads a :class:`Result` written by :meth:`Result.save`."""
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["__meta__"]))
        record = {k: z[k] for k in z.files if k != "__meta__"}
    return Result(record, meta)
