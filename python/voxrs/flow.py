"""Helpers around :class:`voxrs.FlowSimulation` (the Rust flow solver).

The time loop, probes and fields are computed in Rust; this module only builds
boundary-condition lists and draws fields with matplotlib.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from voxrs._core import FlowSimulation, Mesh

__all__ = [
    "FlowSimulation",
    "moving_wall",
    "no_slip",
    "plot_flow_field",
    "pressure",
    "slip",
    "traction",
    "velocity",
]


def _timed(d: dict[str, Any], profile: str, ramp_s: float) -> dict[str, Any]:
    if profile != "uniform":
        d["profile"] = profile
    if ramp_s:
        d["ramp_s"] = float(ramp_s)
    return d


def pressure(
    tag: str, value_pa, *, profile: str = "uniform", ramp_s: float = 0.0
) -> dict[str, Any]:
    """Prescribed pressure [Pa] on ``tag`` (weak, traction ``-p n``).

    ``value_pa`` is a number or a callable ``f(x, y, t)`` [m, s] returning one (called
    where the solver needs it). ``profile="parabolic"`` scales a constant value by
    ``4 s (1 - s)`` along the tag; ``ramp_s`` starts it smoothly from 0,
    ``(1 - cos(pi t / ramp_s)) / 2`` until ``t = ramp_s``."""
    v = value_pa if callable(value_pa) else float(value_pa)
    return _timed({"kind": "pressure", "tag": tag, "value": v}, profile, ramp_s)


def velocity(
    tag: str, vx, vy=None, *, profile: str = "uniform", ramp_s: float = 0.0
) -> dict[str, Any]:
    """Prescribed velocity [m/s] on ``tag`` (strong): constant ``(vx, vy)``, or a
    callable ``vx = f(x, y, t)`` returning ``(vx, vy)`` (then ``vy`` is omitted).
    ``profile`` and ``ramp_s`` as for :func:`pressure`: a parabolic inflow of peak
    ``(vx, vy)`` is ``velocity("inlet", 1.5, 0.0, profile="parabolic")``."""
    if callable(vx):
        if vy is not None:
            raise TypeError("velocity(tag, f): with a callable, give no vy")
        return _timed({"kind": "velocity", "tag": tag, "value": vx}, profile, ramp_s)
    if vy is None:
        raise TypeError("velocity(tag, vx, vy): vy is missing")
    return _timed(
        {"kind": "velocity", "tag": tag, "value": (float(vx), float(vy))}, profile, ramp_s
    )


def no_slip(tag: str) -> dict[str, Any]:
    """No-slip wall on ``tag``."""
    return {"kind": "no_slip", "tag": tag}


def slip(tag: str, component: int) -> dict[str, Any]:
    """Zero velocity component ``component`` (0 = x, 1 = y) on ``tag``."""
    return {"kind": "slip", "tag": tag, "component": int(component)}


def moving_wall(tag: str) -> dict[str, Any]:
    """Wall that moves with the mesh (v = mesh velocity) on ``tag``."""
    return {"kind": "moving_wall", "tag": tag}


def traction(tag: str, tx: float, ty: float) -> dict[str, Any]:
    """Prescribed traction [Pa] on ``tag`` (weak)."""
    return {"kind": "traction", "tag": tag, "value": (float(tx), float(ty))}


def plot_flow_field(
    sim: FlowSimulation,
    mesh: Mesh,
    path: str | None = None,
    field: str = "pressure",
    quiver: bool = True,
    ax: Any = None,
) -> Any:
    """Colour plot of ``field`` (pressure, density, vorticity, speed) on the current
    configuration with velocity arrows; saves to ``path`` if given. Returns the axes."""
    import matplotlib

    if ax is None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.tri as mtri

    xy = np.asarray(sim.coordinates)
    values = {
        "pressure": lambda: np.asarray(sim.pressure),
        "density": lambda: np.asarray(sim.density),
        "vorticity": lambda: np.asarray(sim.vorticity),
        "speed": lambda: np.linalg.norm(np.asarray(sim.velocity), axis=1),
    }
    if field not in values:
        from voxrs._core import InputError

        raise InputError(f"plot_flow_field: field: got {field!r}; allowed: {sorted(values)}")
    c = values[field]()
    from voxrs.plotting import corner_triangles

    tri = mtri.Triangulation(xy[:, 0], xy[:, 1], corner_triangles(mesh.cells, mesh.cell_types))
    fig = None
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 3))
    units = {"pressure": "Pa", "density": "kg/m^3", "vorticity": "1/s", "speed": "m/s"}
    pc = ax.tripcolor(tri, c, shading="gouraud", cmap="viridis")
    ax.figure.colorbar(pc, ax=ax, label=f"{field} [{units[field]}]")
    if quiver:
        v = np.asarray(sim.velocity)
        step = max(1, len(xy) // 400)
        ax.quiver(
            xy[::step, 0], xy[::step, 1], v[::step, 0], v[::step, 1], color="white", width=0.002
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"t = {sim.time:.4e} s")
    if path is not None and fig is not None:
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
    return ax
