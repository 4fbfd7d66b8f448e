"""Figures a reader understands: every region in a legend (tissue and air in distinct
colours), probes and zoom explained, plot_mesh's legends outside the axes and each
boundary tag drawn in its own colour and dash pattern."""

from pathlib import Path

import matplotlib.colors as mcolors
import voxrs
from matplotlib.collections import LineCollection
from matplotlib.legend import Legend
from voxrs.figures import model_figure
from voxrs.plotting import REGION_COLORS

CASE = Path(__file__).resolve().parent.parent / "cases" / "vowel_i.toml"


def _legend_texts(fig):
    out = []
    for ax in fig.axes:
        for child in ax.get_children():
            if isinstance(child, Legend):
                out += [t.get_text() for t in child.get_texts()]
                out.append(child.get_title().get_text())
    return out


def test_model_figure_explains_every_region_probe_and_the_zoom(tmp_path):
    case = voxrs.load_case(str(CASE))
    fig = model_figure(case, path=str(tmp_path / "m.png"))
    texts = _legend_texts(fig)
    for want in [
        "epithelium",
        "SLP (superficial lamina propria)",
        "ligament",
        "muscle",
        "subglottal (trachea)",
        "glottis (air between the folds)",
        "supraglottal (vocal tract)",
        "zoom of panel b",
    ]:
        assert want in texts, (want, texts)
    for probe in case.probes:
        assert any(t.startswith(f"{probe}: probe") for t in texts), (probe, texts)


def test_air_colours_are_far_from_the_tissue_colours():
    # The glottal air once looked like the ligament: every air colour must differ from
    # every tissue colour by a clear distance in RGB (max 1.73).
    tissue = [REGION_COLORS[k] for k in ("epithelium", "slp", "ligament", "muscle")]
    air = [REGION_COLORS[k] for k in ("subglottal", "glottis", "supraglottal")]
    for a in air:
        for t in tissue:
            d = sum((x - y) ** 2 for x, y in zip(mcolors.to_rgb(a), mcolors.to_rgb(t))) ** 0.5
            assert d > 0.4, (a, t, d)


def test_plot_mesh_legends_sit_outside_and_tags_are_distinguishable():
    case = voxrs.load_case(str(CASE))
    mesh = case.fold_mesh()
    ax = voxrs.plot_mesh(mesh)
    legends = [c for c in ax.get_children() if isinstance(c, Legend)]
    assert {leg.get_title().get_text() for leg in legends} == {"regions", "boundary tags"}
    for leg in legends:
        x_anchor = leg.get_bbox_to_anchor().transformed(ax.transAxes.inverted()).x0
        assert x_anchor > 1.0, x_anchor
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(lines) == len(mesh.tags) >= 2
    styles = {
        (mcolors.to_hex(c.get_colors()[0]), str(c.get_linestyle()), float(c.get_linewidth()[0]))
        for c in lines
    }
    assert len(styles) == len(lines)
