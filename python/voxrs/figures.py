"""Figures of the phonation model, after the paper's Fig. 1: (a) the four-layered
folds, (b) the meshes in the glottal region, (c) the whole model (trachea, folds,
vocal tract) with the probe points."""

from __future__ import annotations

from typing import Optional

import numpy as np

from voxrs.plotting import _pyplot, cell_polygons


def _draw(ax, mesh, cmap_name: str, lw: float, alpha: float = 1.0, scale: float = 1e3):
    plt = _pyplot()
    from matplotlib.collections import PolyCollection

    regions = np.asarray(mesh.regions)
    ids = np.unique(regions)
    cmap = plt.get_cmap(cmap_name)
    colors = [cmap(int(np.searchsorted(ids, r)) % cmap.N) for r in regions]
    polys = [p * scale for p in cell_polygons(mesh)]
    ax.add_collection(
        PolyCollection(polys, facecolors=colors, edgecolors="k", linewidths=lw, alpha=alpha)
    )
    names = mesh.region_names
    for k, r in enumerate(ids):
        ax.plot([], [], "s", color=cmap(k % cmap.N), label=names.get(int(r), f"region {int(r)}"))


def model_figure(case, path: Optional[str] = None, glottis_box_mm=(-2.0, 2.0, -4.5, 1.0)):
    """Three panels like the paper's Fig. 1 for ``case`` (a ``voxrs.case.Case``).

    ``glottis_box_mm`` = (x0, x1, y0, y1) of the glottal detail (b). Returns the figure;
    writes it to ``path`` (PNG/PDF by extension) if given.
    """
    plt = _pyplot()
    folds, air = case.fold_mesh(), case.air_mesh()
    fig = plt.figure(figsize=(13, 7))
    ax_a = fig.add_subplot(1, 3, 1)
    ax_b = fig.add_subplot(1, 3, 2)
    ax_c = fig.add_subplot(1, 3, 3)
    _draw(ax_a, folds, "Set2", 0.1)
    ax_a.set_title("a) four-layered vocal folds")
    ax_a.legend(loc="lower center", fontsize=7)
    _draw(ax_b, air, "Pastel1", 0.2, 0.8)
    _draw(ax_b, folds, "Set2", 0.2)
    x0, x1, y0, y1 = glottis_box_mm
    ax_b.set_xlim(x0, x1)
    ax_b.set_ylim(y0, y1)
    ax_b.set_title("b) glottal region")
    _draw(ax_c, air, "Pastel1", 0.05, 0.8)
    _draw(ax_c, folds, "Set2", 0.0)
    from matplotlib.patches import Rectangle

    ax_c.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, color="r", lw=1.0))
    for name, (x, y) in case.probes.items():
        ax_c.plot([x * 1e3], [y * 1e3], "o", color="tab:blue", ms=4)
        ax_c.annotate(
            name, (x * 1e3, y * 1e3), xytext=(4, 0), textcoords="offset points", fontsize=8
        )
    ax_c.set_title(f"c) {case.name}: whole model")
    for ax in (ax_a, ax_b, ax_c):
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        if ax is not ax_b:
            ax.autoscale_view()
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=150, bbox_inches="tight")
    return fig
