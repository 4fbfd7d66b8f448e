"""Figures of the phonation model, after the paper's Fig. 1: (a) the four-layered
folds, (b) the meshes in the glottal region, (c) the whole model (trachea, folds,
vocal tract) with the probe points.

The whole model is tall and narrow (about 25 cm by 3 cm), so it gets the full height of
the figure on the left; (a) and (b) share the right, above one legend of every region
(tissue layers and air parts in distinct colours), the probes and the zoom box.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from voxrs.plotting import _pyplot, draw_regions, region_label


def _ids(mesh):
    return [int(r) for r in np.unique(np.asarray(mesh.regions))]


# What the probe letters of the built-in geometry stand for (docs/case-format.md).
PROBE_MEANING = {
    "s": "30 mm below the folds",
    "g": "1 mm below the folds (glottis)",
    "e": "30 mm above the folds",
    "m": "5 mm inside the lips",
}
_ZOOM = "#d62728"


def model_figure(case, path: Optional[str] = None, glottis_box_mm=(-2.0, 2.0, -4.5, 1.0)):
    """Three panels like the paper's Fig. 1 for ``case`` (a ``voxrs.case.Case``).

    ``glottis_box_mm`` = (x0, x1, y0, y1) of the glottal detail (b), drawn as a box in (c).
    Returns the figure; writes it to ``path`` (format by extension) if given.
    """
    plt = _pyplot()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle
    from matplotlib.ticker import MaxNLocator

    folds, air = case.fold_mesh(), case.air_mesh()
    fig = plt.figure(figsize=(12, 8), layout="constrained")
    grid = fig.add_gridspec(2, 3, width_ratios=[0.9, 1.5, 1.5], height_ratios=[3.2, 1.0])
    ax_c = fig.add_subplot(grid[:, 0])
    ax_a = fig.add_subplot(grid[0, 1])
    ax_b = fig.add_subplot(grid[0, 2])
    ax_legend = fig.add_subplot(grid[1, 1:])
    ax_legend.axis("off")

    handles = {}
    handles.update(draw_regions(ax_a, folds, edgecolor="0.35", linewidth=0.1))
    ax_a.set_title("a) four-layered vocal folds")

    handles.update(draw_regions(ax_b, air, linewidth=0.2))
    draw_regions(ax_b, folds, linewidth=0.2)
    x0, x1, y0, y1 = glottis_box_mm
    ax_b.set_xlim(x0, x1)
    ax_b.set_ylim(y0, y1)
    ax_b.set_title("b) meshes in the glottal region")
    for side in ax_b.spines.values():
        side.set_edgecolor(_ZOOM)
        side.set_linewidth(1.5)

    draw_regions(ax_c, air, linewidth=0.05)
    draw_regions(ax_c, folds, linewidth=0.0)
    ax_c.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, color=_ZOOM, lw=1.5))
    probes = case.probes
    for name, (x, y) in probes.items():
        ax_c.plot([x * 1e3], [y * 1e3], "o", color="k", ms=4, zorder=5)
        ax_c.annotate(
            name,
            (x * 1e3, y * 1e3),
            xytext=(5, 0),
            textcoords="offset points",
            fontsize=9,
            va="center",
            fontweight="bold",
        )
    ax_c.set_title(f"c) {case.name}: whole model")
    ax_c.xaxis.set_major_locator(MaxNLocator(3))

    for ax in (ax_a, ax_b, ax_c):
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        if ax is not ax_b:
            ax.autoscale_view()

    tissue = {region_label(folds, r): handles[region_label(folds, r)] for r in _ids(folds)}
    air_parts = {k: v for k, v in handles.items() if k not in tissue}
    others = {}
    for name in probes:
        meaning = PROBE_MEANING.get(name, "probe")
        others[f"{name}: probe {meaning}"] = Line2D([], [], marker="o", color="k", ls="", ms=4)
    others["zoom of panel b"] = Patch(fill=False, edgecolor=_ZOOM, lw=1.5)
    for k, (title, group) in enumerate(
        [("vocal-fold tissue", tissue), ("air", air_parts), ("marks in panel c", others)]
    ):
        leg = ax_legend.legend(
            list(group.values()),
            list(group.keys()),
            title=title,
            loc="upper left",
            bbox_to_anchor=(k * 0.3, 1.0),
            fontsize=9,
            title_fontsize=9,
            frameon=False,
            alignment="left",
        )
        ax_legend.add_artist(leg)
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig
