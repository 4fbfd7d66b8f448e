"""Figures of meshes and fields (matplotlib, imported lazily).

Regions have fixed colours by name, so a figure reads the same everywhere: tissue in
warm colours (epithelium, SLP, ligament, muscle), air in blues of clearly different
lightness (subglottal, glottis, supraglottal). Boundary tags are lines of distinct
colours *and* dash patterns, drawn widest first, so tags that share edges stay visible.
"""

from __future__ import annotations

from typing import Dict, Optional

import numpy as np

# Colours of the built-in region names (ids in voxrs.case.LAYER_IDS / AIR_IDS).
REGION_COLORS: Dict[str, str] = {
    "epithelium": "#e7298a",  # magenta
    "slp": "#fdb863",  # light orange
    "ligament": "#b35806",  # brown
    "muscle": "#7f2704",  # dark red-brown
    "subglottal": "#c6dbef",  # pale blue
    "glottis": "#2171b5",  # strong blue: the jet region, not tissue
    "supraglottal": "#9ecae1",  # mid blue
    "tract": "#9ecae1",
}
_FALLBACK = ["#66c2a5", "#8da0cb", "#a6d854", "#ffd92f", "#e5c494", "#b3b3b3"]
# Tag lines: colours not used by the regions, and dash patterns.
_TAG_COLORS = ["#000000", "#1b9e77", "#d95f02", "#7570b3", "#66a61e", "#e6ab02", "#666666"]
_TAG_STYLES = ["-", "--", ":", "-."]


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg") and not _has_display():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _has_display() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def supported_formats() -> list:
    """File extensions matplotlib can write (``png``, ``pdf``, ``svg``, ...), sorted."""
    from matplotlib.backend_bases import FigureCanvasBase

    return sorted(FigureCanvasBase.get_supported_filetypes())


def region_color(name: Optional[str], index: int) -> str:
    """The colour of region ``name`` (fixed for the built-in names), else a fallback."""
    if name in REGION_COLORS:
        return REGION_COLORS[name]
    return _FALLBACK[index % len(_FALLBACK)]


def region_colors(mesh) -> Dict[int, str]:
    """``{region id: colour}`` for every region of ``mesh``."""
    names = dict(mesh.region_names)
    ids = [int(r) for r in np.unique(np.asarray(mesh.regions))]
    return {r: region_color(names.get(r), k) for k, r in enumerate(ids)}


# Legend labels of the built-in region names.
REGION_LABELS: Dict[str, str] = {
    "slp": "SLP (superficial lamina propria)",
    "glottis": "glottis (air between the folds)",
    "subglottal": "subglottal (trachea)",
    "supraglottal": "supraglottal (vocal tract)",
}


def region_label(mesh, region: int) -> str:
    """Legend label of ``region``: its name (spelled out for the built-in ones) or id."""
    names = dict(mesh.region_names)
    name = names.get(int(region))
    if name is None:
        return f"region {int(region)}"
    return REGION_LABELS.get(name, name)


# VTK cell type -> number of corners (tri3, quad4, tri6, quad9).
_CORNERS = {5: 3, 9: 4, 22: 3, 28: 4}


def corner_triangles(cells, cell_types) -> np.ndarray:
    """Triangles over the cells' corners, shape (k, 3): a triangle as it is, a quad as
    two (quadratic cells by their corners), for matplotlib's ``Triangulation``."""
    tris = []
    for c, t in zip(np.asarray(cells), np.asarray(cell_types)):
        n = [int(i) for i in c[: _CORNERS[int(t)]]]
        tris.append(n[:3])
        if len(n) == 4:
            tris.append([n[0], n[2], n[3]])
    return np.asarray(tris)


def cell_polygons(mesh, nodes: Optional[np.ndarray] = None) -> list:
    """Corner coordinates of every cell (list of (k, 2) arrays), optionally at moved nodes.

    Quadratic cells are drawn by their corners (straight sides).
    """
    xy = mesh.nodes if nodes is None else np.asarray(nodes)
    types = np.asarray(mesh.cell_types)
    return [xy[c[: _CORNERS[int(t)]]] for c, t in zip(mesh.cells, types)]


def draw_regions(ax, mesh, nodes=None, scale=1e3, edgecolor="k", linewidth=0.2, alpha=1.0):
    """Fills the cells of ``mesh`` by region colour; returns legend handles by label."""
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Patch

    colors = region_colors(mesh)
    regions = np.asarray(mesh.regions)
    polys = [p * scale for p in cell_polygons(mesh, nodes)]
    ax.add_collection(
        PolyCollection(
            polys,
            facecolors=[colors[int(r)] for r in regions],
            edgecolors=edgecolor,
            linewidths=linewidth,
            alpha=alpha,
        )
    )
    return {
        region_label(mesh, r): Patch(facecolor=c, edgecolor="k", linewidth=0.5, alpha=alpha)
        for r, c in colors.items()
    }


def draw_tags(ax, mesh, nodes=None, scale=1e3, tags=None):
    """Draws the tagged boundary edges; returns legend handles by tag name."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    xy = (mesh.nodes if nodes is None else np.asarray(nodes)) * scale
    names = list(mesh.tags) if tags is None else list(tags)
    handles = {}
    n = len(names)
    for k, name in enumerate(names):
        edges = np.asarray(mesh.tags[name])
        color = _TAG_COLORS[k % len(_TAG_COLORS)]
        style = _TAG_STYLES[(k // len(_TAG_COLORS) + k) % len(_TAG_STYLES)]
        # Widest first: a tag drawn later over a shared edge leaves the earlier visible.
        lw = 1.0 + 2.0 * (n - k) / max(n, 1)
        ax.add_collection(
            LineCollection(xy[edges], colors=[color], linewidths=lw, linestyles=style, zorder=3 + k)
        )
        handles[name] = Line2D([], [], color=color, lw=lw, ls=style)
    return handles


def _few_ticks_if_narrow(ax) -> None:
    """A tall, narrow domain (the whole airway) gets three x ticks, not crowded ones."""
    from matplotlib.ticker import MaxNLocator

    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    if abs(y1 - y0) > 3 * abs(x1 - x0):
        ax.xaxis.set_major_locator(MaxNLocator(3))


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
    """Plot ``mesh`` with cells coloured by region; tagged edges drawn as lines.

    ``color_by`` is ``"region"`` or ``"none"`` (white cells). ``nodes`` draws the mesh at
    other coordinates (a deformed configuration). Coordinates are multiplied by
    ``scale`` (default: metres to millimetres). The legends (regions, boundary tags)
    sit outside the axes. Returns the axes; writes the figure to ``path`` if given.
    """
    if color_by not in ("region", "none"):
        from voxrs._core import InputError

        raise InputError(f"plot_mesh: color_by: got {color_by!r}; allowed: 'region', 'none'")
    plt = _pyplot()

    if ax is None:
        _, ax = plt.subplots(figsize=(8, 5))
    if color_by == "region":
        reg = draw_regions(ax, mesh, nodes, scale, edgecolor, linewidth)
    else:
        from matplotlib.collections import PolyCollection

        polys = [p * scale for p in cell_polygons(mesh, nodes)]
        ax.add_collection(
            PolyCollection(polys, facecolors="w", edgecolors=edgecolor, linewidths=linewidth)
        )
        reg = {}
    tag_handles = draw_tags(ax, mesh, nodes, scale) if show_tags else {}
    ax.autoscale_view()
    ax.set_aspect("equal")
    _few_ticks_if_narrow(ax)
    unit = "mm" if scale == 1e3 else "m" if scale == 1 else f"x{scale:g}"
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    if reg:
        leg = ax.legend(
            list(reg.values()),
            list(reg.keys()),
            title="regions",
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            fontsize=8,
            title_fontsize=8,
            frameon=False,
        )
        ax.add_artist(leg)
    if tag_handles:
        ax.legend(
            list(tag_handles.values()),
            list(tag_handles.keys()),
            title="boundary tags",
            loc="lower left",
            bbox_to_anchor=(1.02, 0.0),
            fontsize=8,
            title_fontsize=8,
            frameon=False,
            handlelength=3.0,
        )
    if path is not None:
        ax.figure.savefig(path, dpi=150, bbox_inches="tight")
    return ax
