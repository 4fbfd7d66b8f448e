"""Solid mechanics helpers: Rayleigh coefficients and figures of deformed meshes and
mode shapes.

The numerics are in Rust (``voxrs.SolidModel``, ``voxrs.SolidTransient``); this module
only wraps them for Python users and draws with matplotlib (through
``voxrs.plotting``).
"""

from __future__ import annotations

from typing import Optional, Sequence, Tuple

import numpy as np

from voxrs import _core
from voxrs.plotting import _pyplot, plot_mesh


def rayleigh_coefficients(
    zeta1: float, f1_hz: float, zeta2: float, f2_hz: float
) -> Tuple[float, float]:
    """Rayleigh ``(alpha [1/s], beta [s])`` with damping ratio ``zeta1`` at ``f1_hz`` and
    ``zeta2`` at ``f2_hz``, from ``zeta = alpha / (2 omega) + beta omega / 2``.

    ``rayleigh_coefficients(0.2, 70.65, 0.3, 142.54)`` gives the SLP values of Hájek et
    al. (alpha = 60.38 1/s, beta = 5.95e-4 s).
    """
    return _core.rayleigh_coefficients(zeta1, f1_hz, zeta2, f2_hz)


def damping_ratio(alpha: float, beta: float, f_hz) -> np.ndarray:
    """Modal damping ratio of Rayleigh damping ``(alpha, beta)`` at ``f_hz`` (array-like)."""
    w = 2.0 * np.pi * np.asarray(f_hz, dtype=float)
    return alpha / (2.0 * w) + beta * w / 2.0


def plot_deformed(
    mesh,
    displacement,
    magnification: float = 1.0,
    ax=None,
    show_reference: bool = True,
    scale: float = 1e3,
    path: Optional[str] = None,
    title: Optional[str] = None,
):
    """Draw ``mesh`` deformed by ``displacement`` ((n_nodes, 2) [m], times
    ``magnification``) over its reference outline. Returns the axes; writes ``path``."""
    plt = _pyplot()
    u = np.asarray(displacement, dtype=float).reshape(-1, 2)
    if u.shape[0] != mesh.n_nodes:
        raise _core.InputError(f"displacement has {u.shape[0]} nodes, the mesh {mesh.n_nodes}")
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 5))
    if show_reference:
        from matplotlib.collections import PolyCollection

        from voxrs.plotting import cell_polygons

        polys = [p * scale for p in cell_polygons(mesh)]
        ax.add_collection(
            PolyCollection(
                polys, facecolors="none", edgecolors="0.7", linewidths=0.3, linestyles=":"
            )
        )
    plot_mesh(mesh, ax=ax, nodes=mesh.nodes + magnification * u, show_tags=False, scale=scale)
    if title:
        ax.set_title(title)
    if path is not None:
        ax.figure.savefig(path, dpi=150, bbox_inches="tight")
    return ax


def plot_modes(
    mesh,
    freqs_hz: Sequence[float],
    shapes,
    n: Optional[int] = None,
    amplitude: float = 0.1,
    scale: float = 1e3,
    path: Optional[str] = None,
):
    """Draw the first ``n`` mode shapes (``shapes``: (k, n_nodes, 2), as ``SolidModel.modal``
    returns), each scaled so its largest displacement is ``amplitude`` times the mesh
    size. Returns the figure; writes ``path``."""
    plt = _pyplot()
    shapes = np.asarray(shapes, dtype=float)
    k = len(freqs_hz) if n is None else min(n, len(freqs_hz))
    if k == 0:
        raise _core.InputError("no modes to plot")
    cols = min(k, 3)
    rows = (k + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.5 * cols, 3.8 * rows), squeeze=False)
    size = np.ptp(mesh.nodes, axis=0).max()
    for i in range(rows * cols):
        ax = axes[i // cols][i % cols]
        if i >= k:
            ax.axis("off")
            continue
        s = shapes[i]
        peak = np.abs(s).max()
        mag = amplitude * size / peak if peak > 0 else 0.0
        plot_deformed(
            mesh,
            s,
            magnification=mag,
            ax=ax,
            scale=scale,
            title=f"mode {i + 1}: {freqs_hz[i]:.2f} Hz",
        )
        if ax.get_legend() is not None:
            ax.get_legend().remove()
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=150, bbox_inches="tight")
    return fig
