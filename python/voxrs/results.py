"""Results on disk: one HDF5 file per run, and field snapshots as XDMF + HDF5.

**The run file** (``result.h5``, written by :func:`write_result`, read back by
:func:`open_result`):

* ``/record/<name>``: every time series of the run (float64, one entry per recorded
  time level, the initial state first), named as in :meth:`voxrs.Simulation.history`
  with the SI unit in the name (``p_s_pa``, ``glottal_width_m``, ...); each dataset's
  ``unit`` attribute repeats it.
* ``/metrics``: the paper's quantities of the settled cycles (``Result.metrics()``), one
  attribute each (lists as arrays); an ``error`` attribute instead when the run has no
  settled oscillation to measure.
* ``/case``: the case file the run was made from (TOML text, after ``--set``).
* root attributes: ``format`` (``"voxrs-result"``), ``format_version``, ``voxrs_version``,
  ``commit`` (the git commit the extension was built from), ``meta`` (the run's metadata
  as JSON: options, steps, wall time, the pre-adduction, an error if the run stopped).

The file is replaced atomically (written beside, then renamed), so a run killed while
writing leaves the previous complete file.

**Field snapshots** (:class:`SnapshotWriter`): ``fields.h5`` holds the meshes'
connectivity once and, per snapshot, the node coordinates of the deformed
configuration and the fields (air: velocity, pressure, mesh displacement; folds:
displacement); ``fields_air.xdmf`` and ``fields_folds.xdmf`` describe them as XDMF 3
temporal collections, which ParaView opens and ``meshio.xdmf.TimeSeriesReader`` reads.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Optional, Sequence

import numpy as np

from . import _core

__all__ = ["write_result", "open_result", "SnapshotWriter", "RESULT_FILE", "FORMAT_VERSION"]

RESULT_FILE = "result.h5"
SNAPSHOT_FILE = "fields.h5"
FORMAT = "voxrs-result"
FORMAT_VERSION = 1


def _h5py():
    try:
        import h5py
    except ImportError as e:  # a dependency of the package; say so if missing
        raise _core.InputError("results on disk need h5py (pip install h5py): " + str(e)) from None
    return h5py


_UNITS = (
    ("_j_per_m", "J/m"),
    ("_m2_s", "m^2/s"),
    ("_m_s", "m/s"),
    ("_pa", "Pa"),
    ("_hz", "Hz"),
    ("_mm", "mm"),
    ("_m", "m"),
    ("_s", "s"),
)


def unit_of(name: str) -> str:
    """The SI unit written in a signal's name ("-" for a count or a ratio)."""
    if name == "t":
        return "s"
    for suffix, unit in _UNITS:
        if name.endswith(suffix):
            return unit
    return "-"


def write_result(path: str, result, case_toml: Optional[str] = None, metrics=None) -> str:
    """Writes ``result`` (a :class:`voxrs.Result`) to the HDF5 file ``path``, with the
    case text and the metrics (computed here when not given; an analysis error is kept
    as the metrics' ``error``). Atomic: the file is complete or the old one stays."""
    h5py = _h5py()
    from .analysis import AnalysisInputError

    if metrics is None:
        try:
            metrics = result.metrics()
        except AnalysisInputError as e:
            metrics = {"error": str(e)}
    path = os.fspath(path)
    tmp = path + ".part"
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["voxrs_version"] = _core.__version__
            f.attrs["commit"] = getattr(_core, "__commit__", "unknown")
            f.attrs["meta"] = json.dumps(result.meta, default=str)
            g = f.create_group("record")
            for k, v in result.record.items():
                d = g.create_dataset(k, data=np.asarray(v, dtype=float))
                d.attrs["unit"] = unit_of(k)
            m = f.create_group("metrics")
            for k, v in (metrics or {}).items():
                if v is None:
                    continue
                if isinstance(v, (list, tuple, np.ndarray)):
                    m.attrs[k] = np.asarray(v, dtype=float)
                elif isinstance(v, (bool, int, float, np.floating, np.integer, str)):
                    m.attrs[k] = v
                else:
                    m.attrs[k] = json.dumps(v, default=str)
            if case_toml is not None:
                f.create_dataset("case", data=case_toml)
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.remove(tmp)
        except OSError:
            pass
        if isinstance(e, RuntimeError):  # h5py reports some write failures so
            raise as_os_error(e, path) from None
        raise
    return path


def as_os_error(e: Exception, path: str) -> OSError:
    """An HDF5 write failure (h5py raises some as ``RuntimeError``) as the
    ``OSError`` it is, with its errno when HDF5 names one (28: the disk is full)."""
    import errno
    import re

    if isinstance(e, OSError):
        return e
    m = re.search(r"errno = (\d+)", str(e))
    code = int(m.group(1)) if m else errno.EIO
    return OSError(code, os.strerror(code), path)


def _read_h5(path: str):
    h5py = _h5py()
    from .simulation import Result

    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise _core.InputError(f"open_result: {path} is not a readable HDF5 file ({e})") from None
    with f:
        if f.attrs.get("format") != FORMAT:
            raise _core.InputError(
                f"open_result: {path} is not a voxrs result (format attribute "
                f"{f.attrs.get('format')!r}; expected {FORMAT!r})"
            )
        version = int(f.attrs.get("format_version", 0))
        if version > FORMAT_VERSION:
            raise _core.InputError(
                f"open_result: {path} has format version {version}; this voxrs reads up to "
                f"{FORMAT_VERSION} (upgrade voxrs)"
            )
        meta = json.loads(f.attrs["meta"])
        record = {k: np.asarray(d[()]) for k, d in f["record"].items()}
        metrics = {}
        for k, v in f["metrics"].attrs.items():
            metrics[k] = v.tolist() if isinstance(v, np.ndarray) else _plain(v)
        case = f["case"][()].decode() if "case" in f else None
        meta.setdefault("commit", str(f.attrs.get("commit", "unknown")))
    res = Result(record, meta)
    res.stored_metrics = metrics
    res.case_toml = case
    res.path = path
    return res


def _plain(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v


def open_result(path: str):
    """Reads a run back as a :class:`voxrs.Result`: a run directory (its
    ``result.h5``), an HDF5 result file, or a ``.npz`` record of
    :meth:`voxrs.Result.save`. The result answers the same queries as a live
    :class:`voxrs.Simulation` at its last time level (``time``, ``glottal_width()``,
    ``fold_edges()``, ``probes()``, ``glottal_flow()``, ``contact_elements()``,
    ``history()``), and ``metrics()``; ``stored_metrics`` and ``case_toml`` hold what
    the file recorded."""
    path = os.fspath(path)
    if os.path.isdir(path):
        inner = os.path.join(path, RESULT_FILE)
        if not os.path.exists(inner):
            raise _core.InputError(
                f"open_result: the directory {path} holds no {RESULT_FILE} (not a voxrs run)"
            )
        path = inner
    if not os.path.exists(path):
        raise _core.InputError(f"open_result: {path} does not exist")
    if path.endswith(".npz"):
        from .simulation import load_result

        return load_result(path)
    return _read_h5(path)


# -- field snapshots -----------------------------------------------------------------

_XDMF_CELL = {3: "Triangle", 4: "Quadrilateral", 6: "Triangle_6", 9: "Quadrilateral_9"}
_XDMF_MIXED_CODE = {3: 4, 4: 5, 6: 36, 9: 50}


def _connectivity(mesh):
    cells = np.asarray(mesh.cells, dtype=np.int64)
    sizes = (cells >= 0).sum(axis=1)
    return cells, sizes


class SnapshotWriter:
    """Field snapshots of a :class:`voxrs.Simulation` in ``directory``: call
    :meth:`write` at each time to keep. Each snapshot is complete on disk before the
    XDMF files list it (they are rewritten atomically), so a killed run leaves every
    snapshot it listed readable."""

    def __init__(self, directory: str, sim, resume: bool = False):
        self.dir = os.fspath(directory)
        self.h5 = os.path.join(self.dir, SNAPSHOT_FILE)
        self.sim = sim
        self.times: list = []
        air, folds = sim._sim.meshes()
        self.meshes = {"air": air, "folds": folds}
        self.reference = {
            "air": np.asarray(air.nodes, dtype=float),
            "folds": np.asarray(folds.nodes, dtype=float),
        }
        h5py = _h5py()
        if resume and os.path.exists(self.h5):
            # A resumed run: keep the snapshots up to the checkpoint's time, drop later
            # ones (the resumed run writes them again, identically).
            with h5py.File(self.h5, "a") as f:
                for k in sorted(k for k in f["air"].keys() if k.isdigit()):
                    t = float(f["air"][k].attrs["t"])
                    if t <= sim.time + 0.5 * sim.dt:
                        self.times.append(t)
                    else:
                        del f["air"][k]
                        del f["folds"][k]
            return
        with h5py.File(self.h5, "w") as f:
            f.attrs["format"] = "voxrs-fields"
            f.attrs["format_version"] = FORMAT_VERSION
            for name, mesh in self.meshes.items():
                cells, sizes = _connectivity(mesh)
                g = f.create_group(name)
                if np.all(sizes == sizes[0]):
                    g.create_dataset("topology", data=cells[:, : sizes[0]])
                else:
                    flat = []
                    for c, n in zip(cells, sizes):
                        flat += [_XDMF_MIXED_CODE[int(n)], *c[:n].tolist()]
                    g.create_dataset("topology", data=np.asarray(flat, dtype=np.int64))
                g.attrs["cell_size"] = int(sizes[0]) if np.all(sizes == sizes[0]) else -1
                g.attrs["n_cells"] = len(cells)
                g.create_dataset("reference_nodes", data=self.reference[name])
                g.create_dataset("region", data=np.asarray(mesh.regions, dtype=np.int64))

    def write(self) -> None:
        """Appends the fields of the simulation's current time level."""
        h5py = _h5py()
        fields = self.sim.fields()
        k = len(self.times)
        step = f"{k:06d}"
        air_x = np.asarray(fields["air_nodes"], dtype=float)
        fold_x = np.asarray(fields["fold_nodes"], dtype=float)
        try:
            self._append(h5py, step, fields, air_x, fold_x)
        except RuntimeError as e:
            raise as_os_error(e, self.h5) from None
        self.times.append(float(self.sim.time))
        self._write_xdmf(
            "air",
            [
                ("velocity", "Vector", 2),
                ("pressure", "Scalar", 1),
                ("mesh_displacement", "Vector", 2),
            ],
        )
        self._write_xdmf("folds", [("displacement", "Vector", 2)])

    def _append(self, h5py, step, fields, air_x, fold_x) -> None:
        with h5py.File(self.h5, "a") as f:
            a = f["air"].create_group(step)
            a.create_dataset("nodes", data=air_x)
            a.create_dataset("velocity", data=np.asarray(fields["velocity"], dtype=float))
            a.create_dataset("pressure", data=np.asarray(fields["pressure"], dtype=float))
            a.create_dataset("mesh_displacement", data=air_x - self.reference["air"])
            a.attrs["t"] = self.sim.time
            s = f["folds"].create_group(step)
            s.create_dataset("nodes", data=fold_x)
            s.create_dataset("displacement", data=fold_x - self.reference["folds"])
            s.attrs["t"] = self.sim.time
            f.flush()

    def _write_xdmf(self, name: str, attributes: Sequence) -> None:
        mesh = self.meshes[name]
        cells, sizes = _connectivity(mesh)
        n_nodes = len(self.reference[name])
        h5 = os.path.basename(self.h5)
        uniform = bool(np.all(sizes == sizes[0]))
        if uniform:
            topo = (
                f'<Topology TopologyType="{_XDMF_CELL[int(sizes[0])]}" '
                f'NumberOfElements="{len(cells)}">'
                f'<DataItem DataType="Int" Precision="8" Format="HDF" '
                f'Dimensions="{len(cells)} {int(sizes[0])}">{h5}:/{name}/topology</DataItem>'
                "</Topology>"
            )
        else:
            n_flat = int(len(cells) + sizes.sum())
            topo = (
                f'<Topology TopologyType="Mixed" NumberOfElements="{len(cells)}">'
                f'<DataItem DataType="Int" Precision="8" Format="HDF" '
                f'Dimensions="{n_flat}">{h5}:/{name}/topology</DataItem></Topology>'
            )
        grids = []
        for k, t in enumerate(self.times):
            step = f"{k:06d}"
            attrs = "".join(
                f'<Attribute Name="{a}" AttributeType="{kind}" Center="Node">'
                f'<DataItem DataType="Float" Precision="8" Format="HDF" '
                f'Dimensions="{n_nodes}{"" if dim == 1 else f" {dim}"}">'
                f"{h5}:/{name}/{step}/{a}</DataItem></Attribute>"
                for a, kind, dim in attributes
            )
            grids.append(
                f'<Grid Name="{name}_{step}" GridType="Uniform"><Time Value="{t!r}"/>'
                f"{topo}"
                f'<Geometry GeometryType="XY"><DataItem DataType="Float" Precision="8" '
                f'Format="HDF" Dimensions="{n_nodes} 2">{h5}:/{name}/{step}/nodes</DataItem>'
                f"</Geometry>{attrs}</Grid>"
            )
        xml = (
            '<?xml version="1.0"?>\n<Xdmf Version="3.0"><Domain>'
            f'<Grid Name="{name}" GridType="Collection" CollectionType="Temporal">\n'
            + "\n".join(grids)
            + "\n</Grid></Domain></Xdmf>\n"
        )
        path = os.path.join(self.dir, f"fields_{name}.xdmf")
        tmp = path + ".part"
        with open(tmp, "w") as f:
            f.write(xml)
        os.replace(tmp, path)


def result_summary(result, metrics: Dict[str, Any]) -> Dict[str, Any]:
    """The headline numbers of a run as one dict (the CLI's ``metrics.json``)."""
    r = result.record
    return {
        "case": result.meta.get("case_name"),
        "flow": (result.meta.get("options") or {}).get("flow"),
        "simulated_s": result.duration_s,
        "wall_s": result.meta.get("wall_s"),
        "steps": result.meta.get("steps"),
        "run_error": result.meta.get("error"),
        "max_glottal_width_mm": float(np.max(r["glottal_width_m"]) * 1e3)
        if len(r.get("glottal_width_m", [])) > 0
        else None,
        "metrics": metrics,
        "commit": result.meta.get("commit"),
    }
