"""Case files: ``voxrs.load_case(path)`` and the meshes and probes of a case.

The case is parsed and validated in Rust (``voxrs.CaseError`` names the field, the
value and what is allowed). The built-in geometry (M5 folds, trachea, tract from an
area function) is meshed in Rust; a case with a ``[geometry.mesh_files]`` table uses
Gmsh ``.msh`` files instead, read here through meshio (optional dependency) with
physical groups mapped to regions (surfaces) and boundary tags (curves).
"""

from __future__ import annotations

from typing import Dict, List, Optional, Tuple

import numpy as np

from voxrs import _core

# Region ids of the built-in meshes, so Gmsh physical surfaces can be matched by name.
LAYER_IDS = {"epithelium": 1, "slp": 2, "ligament": 3, "muscle": 4}
AIR_IDS = {"subglottal": 10, "glottis": 11, "supraglottal": 12}


def read_gmsh(path: str, region_ids: Optional[Dict[str, int]] = None) -> "_core.Mesh":
    """Reads a 2D Gmsh mesh into a ``voxrs.Mesh``.

    Triangles and quads become cells, also Gmsh's second-order ones (6-node
    triangles and 9-node quads, with their mid nodes where Gmsh put them, e.g. on a
    curved boundary; a mesh mixing first- and second-order cells is refused); the
    physical surface of each cell gives its region (id from ``region_ids`` by physical
    name, else the physical tag); each physical curve (2- or 3-node lines) becomes a
    boundary tag of its name (every edge of a tagged curve must be a face of a cell).
    Needs ``meshio`` (``pip install meshio``).
    """
    try:
        import meshio
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise _core.InputError(
            "reading Gmsh files needs meshio: pip install meshio (or voxrs[mesh])"
        ) from e
    try:
        m = meshio.read(path)
    except Exception as e:  # meshio raises many kinds
        raise _core.MeshError(f"cannot read Gmsh file {path}: {e}") from e
    names_by_tag: Dict[Tuple[int, int], str] = {}
    for name, (tag, dim) in (m.field_data or {}).items():
        names_by_tag[(int(dim), int(tag))] = name
    phys = m.cell_data.get("gmsh:physical")
    if phys is None:
        raise _core.MeshError(f"{path}: no physical groups (gmsh:physical) in the file")
    cells: List[List[int]] = []
    regions: List[int] = []
    edges: Dict[str, List[Tuple[int, int]]] = {}
    # meshio name -> (width of the voxrs cell row, padding)
    kinds = {"triangle": 3, "quad": 4, "triangle6": 6, "quad9": 9}
    orders = set()
    for block, tags in zip(m.cells, phys):
        if block.type in kinds:
            orders.add(2 if block.type in ("triangle6", "quad9") else 1)
            pad = [-1] if block.type == "triangle" else []
            for conn, t in zip(block.data, tags):
                name = names_by_tag.get((2, int(t)), f"region {int(t)}")
                rid = (region_ids or {}).get(name, int(t))
                cells.append([int(v) for v in conn] + pad)
                regions.append(rid)
        elif block.type in ("line", "line3"):
            for conn, t in zip(block.data, tags):
                name = names_by_tag.get((1, int(t)), f"curve {int(t)}")
                edges.setdefault(name, []).append((int(conn[0]), int(conn[1])))
        elif block.type in ("quad8", "triangle10", "quad16"):
            raise _core.MeshError(
                f"{path}: cells of type {block.type!r}; allowed: triangle, quad, triangle6, "
                "quad9 (Gmsh: Mesh.ElementOrder = 2 with Mesh.SecondOrderIncomplete = 0)"
            )
    if not cells:
        raise _core.MeshError(f"{path}: no triangles or quads in physical surfaces")
    if len(orders) > 1:
        raise _core.MeshError(
            f"{path}: first- and second-order cells mixed; allowed: one order for the mesh"
        )
    width = max(len(c) for c in cells)
    cells = [c + [-1] * (width - len(c)) for c in cells]
    used = np.unique(np.array([v for c in cells for v in c if v >= 0]))
    remap = -np.ones(len(m.points), dtype=np.int64)
    remap[used] = np.arange(len(used))
    pts = np.asarray(m.points)[used, :2]
    arr = np.array([[remap[v] if v >= 0 else -1 for v in c] for c in cells], dtype=np.int64)
    # Gmsh orders cells counter-clockwise in the xy plane; flip any that are not
    # (corners reversed; quadratic cells: their edge mid nodes with them).
    flips = {
        3: [0, 2, 1],
        4: [0, 3, 2, 1],
        6: [0, 2, 1, 5, 4, 3],
        9: [0, 3, 2, 1, 7, 6, 5, 4, 8],
    }
    for k, c in enumerate(arr):
        c = c[c >= 0]
        corners = pts[c[: 3 if len(c) in (3, 6) else 4]]
        x, y = corners[:, 0], corners[:, 1]
        area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        if area < 0:
            arr[k, : len(c)] = c[flips[len(c)]]
    mesh = _core.Mesh(pts, arr, np.asarray(regions, dtype=np.int64))
    for name, pairs in edges.items():
        want = {(int(remap[a]), int(remap[b])) for a, b in pairs}
        want |= {(b, a) for a, b in want}
        mesh = _tag_pairs(mesh, name, want)
    # voxrs.Mesh built from arrays carries no region names; the ids follow
    # ``region_ids`` (LAYER_IDS / AIR_IDS for the built-in names).
    return mesh


def _tag_pairs(mesh, name, pairs):
    """Tags the exterior edges whose node pair is in ``pairs`` (by their midpoints)."""
    xy = mesh.nodes
    mids = {}
    for a, b in pairs:
        if a < b:
            mids[
                (
                    round(float((xy[a, 0] + xy[b, 0]) / 2), 15),
                    round(float((xy[a, 1] + xy[b, 1]) / 2), 15),
                )
            ] = True
    return mesh.with_boundary_tag(name, lambda x, y: (round(x, 15), round(y, 15)) in mids)


class Case:
    """A validated case file with lazily built meshes.

    ``data`` is the Rust-side case; ``toml`` its text; ``fold_mesh()`` both folds,
    ``left_fold_mesh()`` one fold, ``air_mesh()`` the air, ``probes`` the probe
    points ``{name: (x, y)}`` in metres.
    """

    def __init__(self, data: "_core.CaseData", path: Optional[str] = None):
        self.data = data
        self.path = path
        self._meshes: Optional[dict] = None

    @property
    def name(self) -> str:
        return self.data.name

    @property
    def toml(self) -> str:
        """The validated case as TOML text."""
        return self.data.to_toml()

    @property
    def config(self) -> dict:
        """The validated case as nested dicts (``config["geometry"]["fold"]``, ...)."""
        try:
            import tomllib
        except ImportError:  # Python < 3.11
            import tomli as tomllib  # type: ignore[no-redef]
        return tomllib.loads(self.toml)

    def _built(self) -> dict:
        if self._meshes is None:
            files = self.data.mesh_files
            if files is None:
                self._meshes = dict(_core.build_phonation_meshes(self.data))
            else:
                folds = read_gmsh(files[0], LAYER_IDS)
                air = read_gmsh(files[1], AIR_IDS)
                self._meshes = {"folds": folds, "left_fold": folds, "air": air, "probes": {}}
        return self._meshes

    def fold_mesh(self) -> "_core.Mesh":
        """Both vocal folds (regions epithelium, slp, ligament, muscle)."""
        return self._built()["folds"]

    def left_fold_mesh(self) -> "_core.Mesh":
        """The left fold alone (the built-in geometry; with Gmsh files, the fold file)."""
        return self._built()["left_fold"]

    def air_mesh(self) -> "_core.Mesh":
        """The air: trachea, glottis and vocal tract."""
        return self._built()["air"]

    @property
    def probes(self) -> Dict[str, Tuple[float, float]]:
        """Probe points s, g, e, m (metres)."""
        return dict(self._built()["probes"])

    def fold_frequencies(self, n: Optional[int] = None) -> List[float]:
        """Lowest natural frequencies of one fold (Hz), ascending."""
        n = self.data.modal_counts[0] if n is None else n
        return list(_core.fold_frequencies(self.left_fold_mesh(), self.data, n))

    def formants(self, n: Optional[int] = None) -> List[float]:
        """Lowest resonances of the tract (Hz), ascending: closed glottis, open lips."""
        n = self.data.modal_counts[1] if n is None else n
        return list(_core.tract_formants(self.air_mesh(), self.data, n))

    def preadduction(self, load_steps: int = 4) -> dict:
        """The pre-adduction (paper, 2.5): both folds, ``glottal_gap_mm`` apart and
        free (no symmetry plane), pushed together by the prescribed medial displacement
        ``adduction.lateral_displacement_mm`` of their lateral ends in a static step with
        the medial contact pair (Coulomb ``boundary.contact_friction``).

        Returns ``contact_elements`` (medial elements of one fold in contact, of
        ``medial_elements``), ``contact_length_mm``, ``max_contact_pressure_pa``,
        ``left_force_n`` and ``right_force_n`` (magnitudes of the contact resultant on
        each fold per unit depth, N/m; ``*_force_vector_n_per_m`` and
        ``*_clamp_reaction_n_per_m`` give the vectors), ``newton_iterations`` (per
        Newton solve; the last is the settling solve with the penalty alone), and the
        state: ``displacement_m`` (n_nodes, 2) on ``fold_mesh()``,
        ``cell_cauchy_stress_pa`` (n_cells, 4: xx, yy, xy, zz), ``contact`` (per-node
        results, see ``voxrs.contact``), and, ready to continue, ``model`` (a
        :class:`voxrs.SolidModel` of both folds with their materials and clamps, its
        ``displacement`` at the pre-adducted state) and ``pair`` (the
        :class:`voxrs.ContactPair` of the fold surfaces with its committed state:
        friction's stick points and tractions, the closed set; no multipliers, as in
        time steps). A transient from them starts in equilibrium with the contact
        closed::

            r = case.preadduction()
            tr = voxrs.contact.transient(r["model"], [r["pair"]], dt=1e-4)
            tr.step()   # same contact force as r["left_force_vector_n_per_m"]
        """
        return dict(_core.preadduction(self.data, load_steps))

    def __repr__(self) -> str:
        return f"Case(name={self.name!r}, path={self.path!r})"


def _toml_value(text: str) -> str:
    """A command-line value as a TOML value: numbers, booleans, quoted strings and
    lists as written; any other word as a string."""
    import re

    t = text.strip()
    if re.fullmatch(r"[+-]?(\d[\d_]*)(\.\d*)?([eE][+-]?\d+)?|[+-]?\.\d+([eE][+-]?\d+)?", t):
        return t
    if t in ("true", "false") or t.startswith(("[", '"', "'")):
        return t
    return '"' + t.replace("\\", "\\\\").replace('"', '\\"') + '"'


def with_overrides(case: Case, settings) -> Case:
    """A copy of ``case`` with fields replaced, each ``"table.key=value"`` (dotted as in
    the case file: ``boundary.lung_pressure_pa=540``, ``flow.model=incompressible``).
    The result is validated like a case file; an unknown key is an error naming it."""
    lines = case.toml.split("\n")
    for item in settings:
        if "=" not in item:
            raise _core.InputError(
                f"--set {item!r}: allowed: key=value, e.g. boundary.lung_pressure_pa=540"
            )
        key, value = (x.strip() for x in item.split("=", 1))
        table, _, field = key.rpartition(".")
        if not table or not field:
            raise _core.InputError(
                f"--set {item!r}: the key must be table.field, e.g. boundary.lung_pressure_pa"
            )
        current, done = None, False
        for i, line in enumerate(lines):
            st = line.strip()
            if st.startswith("[") and st.endswith("]"):
                current = st.strip("[]").strip()
                continue
            if current == table and st.split("=", 1)[0].strip() == field and "=" in st:
                lines[i] = f"{field} = {_toml_value(value)}"
                done = True
                break
        if not done:
            raise _core.InputError(
                f"--set {item!r}: the case has no field '{field}' in [{table}] "
                "(see docs/case-format.md)"
            )
    data = _core.CaseData.parse("\n".join(lines), f"{case.path or case.name} with --set", "")
    return Case(data, case.path)


def load_case(path: str) -> Case:
    """Reads and validates a case file; raises ``voxrs.CaseError`` naming the bad field."""
    return Case(_core.CaseData.load(str(path)), str(path))
