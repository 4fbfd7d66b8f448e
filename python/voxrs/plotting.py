"""Figures of meshes and fields (matplotlib, imported lazily)."""

from __future__ import annotations

from typing import Optional

import numpy as np


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg") and not _has_display():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _has_display() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


# VTK cell type -> number of corners (tri3, quad4, tri6, quad9).
_CORNERS = {5: 3, 9: 4, 22: 3, 28: 4}


def cell_polygons(mesh, nodes: Optional[np.ndarray] = None) -> list:
    """Corner coordinates of every cell (list of (k, 2) arrays), optionally at moved nodes.

    Quadratic cells are drawn by their corners (straight sides).
    """
    xy = mesh.nodes if nodes is None else np.asarray(nodes)
    types = np.asarray(mesh.cell_types)
    return [xy[c[: _CORNERS[int(t)]]] for c, t in zip(mesh.cells, types)]


def plot_mesh(
    mesh,
    ax=None,
    color_by: str = "region",
    nodes: Optional[np.ndarray] = None,
    show_tags: bool = True,
    edgecolor: str = "k",
    linewidth: float = 0.2,
    scale: float = 1e3,
    path: Optional[str] = None,
):
    """Plot ``mesh`` with cells coloured by region; tagged edges drawn in colour.

    ``nodes`` draws the mesh at other coordinates (a deformed configuration).
    Coordinates are multiplied by ``scale`` (default: metres to millimetres).
    Returns the axes; writes the figure to ``path`` if given.
    """
    plt = _pyplot()
    from matplotlib.collections import LineCollection, PolyCollection

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 5))
    polys = [p * scale for p in cell_polygons(mesh, nodes)]
    regions = np.asarray(mesh.regions)
    ids = np.unique(regions)
    cmap = plt.get_cmap("tab10")
    colors = (
        [cmap(int(np.searchsorted(ids, r)) % 10) for r in regions] if color_by == "region" else "w"
    )
    ax.add_collection(
        PolyCollection(polys, facecolors=colors, edgecolors=edgecolor, linewidths=linewidth)
    )
    names = mesh.region_names
    for k, r in enumerate(ids):
        ax.plot([], [], "s", color=cmap(k % 10), label=names.get(int(r), f"region {int(r)}"))
    if show_tags:
        xy = (mesh.nodes if nodes is None else np.asarray(nodes)) * scale
        tcmap = plt.get_cmap("Set1")
        for k, (name, edges) in enumerate(mesh.tags.items()):
            segs = xy[np.asarray(edges)]
            ax.add_collection(
                LineCollection(segs, colors=[tcmap(k % 9)], linewidths=1.5, label=name)
            )
    ax.autoscale_view()
    ax.set_aspect("equal")
    unit = "mm" if scale == 1e3 else "m" if scale == 1 else f"x{scale:g}"
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.legend(loc="best", fontsize=7)
    if path is not None:
        ax.figure.savefig(path, dpi=150, bbox_inches="tight")
    return ax
