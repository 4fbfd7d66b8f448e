"""Contact from Python: pairs on a SolidModel (static, transient), results as numpy
arrays, the pre-adduction of the shipped [i:] case, the CLI, the EGG, bad input."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import voxrs
from voxrs import contact

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VOWEL_I = os.path.join(ROOT, "cases", "vowel_i.toml")

MAT = {"E": 1e4, "nu": 0.3, "rho": 1000.0, "model": "linear"}


def two_blocks(gap=0.01):
    """Two unit squares, 4 x 2 and 5 x 2 quads, one above the other, ``gap`` apart,
    tagged low_top / up_bottom (the faces that touch), low_bottom / up_top."""

    def block(nx, ny, y0):
        xs, ys = np.linspace(0, 1, nx + 1), np.linspace(y0, y0 + 1, ny + 1)
        pts = np.array([[x, y] for y in ys for x in xs])
        cells = []
        for j in range(ny):
            for i in range(nx):
                a = j * (nx + 1) + i
                cells.append([a, a + 1, a + nx + 2, a + nx + 1])
        return pts, np.array(cells)

    p1, c1 = block(4, 2, 0.0)
    p2, c2 = block(5, 2, 1.0 + gap)
    pts = np.vstack([p1, p2])
    cells = np.vstack([c1, c2 + len(p1)])
    mesh = voxrs.Mesh(pts, cells, np.zeros(len(cells), dtype=np.int64))
    for name, y in (
        ("low_bottom", 0.0),
        ("low_top", 1.0),
        ("up_bottom", 1.0 + gap),
        ("up_top", 2.0 + gap),
    ):
        mesh = mesh.with_boundary_tag(name, lambda x, yy, y=y: abs(yy - y) < 1e-9)
    return mesh


def pressed_blocks(push=0.03, gap=0.01):
    model = voxrs.SolidModel(two_blocks(gap), {0: MAT})
    model.fix("low_bottom", "xy")
    model.prescribe("up_top", "y", -push)
    model.fix("up_top", "x")
    return model


def test_static_contact_of_two_blocks_gives_the_uniform_pressure():
    push, gap = 0.03, 0.01
    model = pressed_blocks(push, gap)
    pair = voxrs.ContactPair(model, "low_top", "up_bottom", gap_tolerance=1e-6)
    rep = contact.static_solve(model, [pair], load_steps=2)
    assert len(rep["solves_per_step"]) == 2 and min(rep["newton_iterations"]) >= 1
    r = pair.results(model)
    assert r["max_penetration_m"] <= 1e-6
    low, up = r["surfaces"]
    assert low["tag"] == "low_top" and isinstance(low["pressure_pa"], np.ndarray)
    assert low["pressure_pa"].shape == (5,) and up["pressure_pa"].shape == (6,)
    assert low["reference_xy_m"].shape == (5, 2)
    assert (low["status"] > 0).all() and (up["status"] > 0).all()
    # equal and opposite resultants; the load is between the clamped (E/(1-nu^2)) and
    # the laterally free (E) uniaxial stiffness of the two blocks in series
    fl, fu = low["force_n_per_m"], up["force_n_per_m"]
    assert abs(fl[1] + fu[1]) <= 1e-9 * abs(fl[1])
    strain = (push - gap) / 2.0
    assert MAT["E"] * strain * 0.9 < abs(fl[1]) < MAT["E"] / (1 - 0.3**2) * strain * 1.5
    assert low["contact_elements"] == 4 and up["contact_elements"] == 5
    assert low["contact_length_m"] == pytest.approx(1.0)


def test_settled_static_state_starts_a_transient_in_equilibrium():
    """After ``settle`` (no multipliers left, the penalty alone as in time steps) a
    transient from the static state keeps its contact force; straight after the
    static solve (its multipliers still there) the first step's force is not it."""
    model = pressed_blocks()
    pair = voxrs.ContactPair(model, "low_top", "up_bottom")
    contact.static_solve(model, [pair], load_steps=2)

    def first_step_force(p):
        tr = contact.transient(model, [p], dt=0.01, alpha=-0.05)
        tr.step()
        return np.array(contact.transient_results(tr)["surfaces"][0]["force_n_per_m"])

    unsettled = first_step_force(pair)
    its = pair.settle(model, stages=2)
    assert len(its) == 2 and all(isinstance(i, int) for i in its)
    assert all(np.all(p["multiplier_pa"] == 0.0) for p in pair.state()["passes"])
    f_static = np.array(pair.results(model)["surfaces"][0]["force_n_per_m"])
    f_step = first_step_force(pair)
    assert np.linalg.norm(f_step - f_static) <= 1e-6 * np.linalg.norm(f_static)
    assert np.linalg.norm(unsettled - f_static) > 1e-2 * np.linalg.norm(f_static)
    with pytest.raises(voxrs.InputError, match="stages"):
        pair.settle(model, stages=0)


def test_transient_with_contact_keeps_penetration_within_tolerance():
    model = voxrs.SolidModel(two_blocks(0.005), {0: MAT})
    model.fix("low_bottom", "xy")
    model.fix("up_top", "xy")
    pair = voxrs.ContactPair(model, "low_top", "up_bottom", friction=1.0)
    y = model.mesh.nodes[:, 1]
    v0 = np.zeros((len(y), 2))
    v0[:, 1] = np.where(y <= 1.0, 0.2 * y, -0.2 * (2.005 - y))
    tr = contact.transient(model, [pair], dt=0.01, alpha=-0.1, v0=v0)
    closed = 0
    for _ in range(40):
        tr.step()
        r = contact.transient_results(tr)
        assert r["max_penetration_m"] <= pair.gap_tolerance * 2.5
        closed += int(any((s["status"] > 0).any() for s in r["surfaces"]))
    assert closed > 0
    with pytest.raises(voxrs.InputError):
        contact.transient_results(tr, 3)


def test_contact_input_errors_name_the_problem():
    model = pressed_blocks()
    with pytest.raises(voxrs.InputError, match="twice"):
        voxrs.ContactPair(model, "low_top", "low_top")
    with pytest.raises(voxrs.VoxrsError, match="nope"):
        voxrs.ContactPair(model, "low_top", "nope")
    with pytest.raises(voxrs.InputError, match="friction_coefficient"):
        voxrs.ContactPair(model, "low_top", "up_bottom", friction=-1.0)
    with pytest.raises(voxrs.InputError, match="penalty_factor"):
        voxrs.ContactPair(model, "low_top", "up_bottom", penalty_factor=0.0)
    with pytest.raises(voxrs.InputError, match="rigid_point"):
        voxrs.ContactPair(model, "low_top")


def test_block_on_rigid_line():
    model = pressed_blocks()
    pair = voxrs.ContactPair(model, "up_bottom", rigid_point=(0.0, 1.0), rigid_normal=(0.0, 1.0))
    contact.static_solve(model, [pair])
    (s,) = pair.results(model)["surfaces"]
    assert (s["pressure_pa"] > 0).all()


def test_egg_signal():
    e = contact.egg_signal([0, 12, 24], 24, 1e-4, 0.0)
    assert np.allclose(e, [0.0, 0.5, 1.0])
    s = contact.egg_signal([0] * 20 + [24] * 20, 24, 1e-4, 3e-4)
    assert s[0] < 1e-6 and s[-1] > 1 - 1e-6 and np.all(np.diff(s) >= 0)
    with pytest.raises(voxrs.InputError):
        contact.egg_signal([25], 24)


@pytest.fixture(scope="module")
def pre():
    return voxrs.load_case(VOWEL_I).preadduction()


def test_preadduction_of_the_shipped_case(pre):
    assert isinstance(pre["contact_elements"], int)
    assert 0 < pre["contact_elements"] <= pre["medial_elements"] == 24
    assert 0 < pre["contact_length_mm"] <= 3.5
    assert pre["max_contact_pressure_pa"] > 0
    lf, rf = pre["left_force_n"], pre["right_force_n"]
    assert lf > 0 and abs(lf - rf) <= 0.01 * lf
    for side in ("left", "right"):
        f = np.array(pre[f"{side}_force_vector_n_per_m"])
        react = np.array(pre[f"{side}_clamp_reaction_n_per_m"])
        assert np.allclose(f + react, 0.0, atol=0.01 * lf)
    mesh = voxrs.load_case(VOWEL_I).fold_mesh()
    assert pre["displacement_m"].shape == (mesh.n_nodes, 2)
    assert pre["cell_cauchy_stress_pa"].shape == (mesh.n_cells, 4)


def test_transient_continues_from_the_preadducted_state(pre):
    """The pre-adduction hands on its model and its pair with the committed contact
    state: a transient started from them (no extra load) keeps the contact closed on
    the same nodes with the same contact force after its first step, to the Newton
    tolerance (rtol 1e-10 of the force scale: 1e-6 is far above it)."""
    model, pair = pre["model"], pre["pair"]
    assert isinstance(model, voxrs.SolidModel) and isinstance(pair, voxrs.ContactPair)
    np.testing.assert_array_equal(model.displacement, pre["displacement_m"])
    tr = contact.transient(model, [pair], dt=1e-4, alpha=-0.05)
    rep = tr.step()
    assert rep["newton_iterations"] <= 3
    r = contact.transient_results(tr)
    for k, side in enumerate(("left", "right")):
        f0 = np.array(pre[f"{side}_force_vector_n_per_m"])
        f1 = np.array(r["surfaces"][k]["force_n_per_m"])
        assert np.linalg.norm(f1 - f0) <= 1e-6 * np.linalg.norm(f0), (side, f0, f1)
        closed0 = pre["contact"]["surfaces"][k]["status"] > 0
        np.testing.assert_array_equal(r["surfaces"][k]["status"] > 0, closed0)
    assert r["surfaces"][0]["contact_elements"] == pre["contact"]["surfaces"][0]["contact_elements"]


def test_contact_state_round_trip_and_errors(pre):
    pair = pre["pair"]
    st = pair.state()
    assert [p["slave"] for p in st["passes"]] == ["left_fold_surface", "right_fold_surface"]
    p0 = st["passes"][0]
    n = len(pre["contact"]["surfaces"][0]["nodes"])
    assert p0["multiplier_pa"].shape == (n,) and p0["point_m"].shape == (n, 2)
    assert np.all(p0["multiplier_pa"] == 0.0)  # handed on for time steps: the penalty alone
    assert p0["closed"].dtype == bool and p0["closed"].any()
    closed = p0["closed"]
    assert np.all(p0["segment"][closed] >= 0)
    # a copy of the pair of the same surfaces takes it over
    other = voxrs.ContactPair(
        pre["model"], "left_fold_surface", "right_fold_surface", friction=1.0, reach=2e-3
    )
    other.set_state(st)
    st2 = other.state()
    for a, b in zip(st["passes"], st2["passes"]):
        for key in ("multiplier_pa", "segment", "xi", "point_m", "traction_pa", "closed"):
            np.testing.assert_array_equal(a[key], b[key])
    bad = pair.state()
    bad["passes"][0]["traction_pa"] = bad["passes"][0]["traction_pa"][:-1]
    with pytest.raises(voxrs.InputError, match="traction_pa has"):
        other.set_state(bad)
    bad = pair.state()
    bad["passes"][1]["segment"][0] = 10**6
    with pytest.raises(voxrs.InputError, match="segment"):
        other.set_state(bad)
    with pytest.raises(voxrs.InputError, match="must be a dict"):
        other.set_state([1, 2])


def test_plot_of_medial_pressure(pre, tmp_path):
    path = tmp_path / "p.png"
    ax = voxrs.plot_contact_pressure(pre, path=str(path))
    assert path.stat().st_size > 1000
    assert len(ax.lines) == 2


def test_cli_preadduct_json():
    out = subprocess.run(
        [sys.executable, "-m", "voxrs.cli", "preadduct", VOWEL_I, "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    d = json.loads(out.stdout)
    for k in (
        "contact_elements",
        "contact_length_mm",
        "max_contact_pressure_pa",
        "left_force_n",
        "right_force_n",
    ):
        assert k in d
    assert isinstance(d["contact_elements"], int)
