"""The flow alone on the shipped [i:] airway, every solver option at its default, from
rest at the case's lung pressure (p = 0 at the lips, no-slip walls and folds).

With the undamped midpoint rule (rho_inf = 1) and the stabilization velocity
extrapolated with the step rate, this run failed at step 45 (t = 4.5 ms), after the
inlet flow rate had flipped sign from step to step and GMRES iterations had grown to
about 90 a step; incompressible, the end-of-step subglottal pressure saw-toothed
between about 500 and 0 Pa at a 270 Pa lung pressure. The default tests run past the
old failure; the slow ones run 0.05 s (500 steps) of each model.
"""

import pathlib

import numpy as np
import pytest
import voxrs
from voxrs import flow

ROOT = pathlib.Path(__file__).resolve().parents[1]
CASE_I = ROOT / "cases" / "vowel_i.toml"


def airway_run(model, steps):
    """Steps the airway flow from rest; returns the probe pressures (dict of arrays),
    the inlet flow rate per step and the step reports."""
    case = voxrs.load_case(CASE_I)
    mesh = case.air_mesh()
    lung = case.config["boundary"]["lung_pressure_pa"]
    conds = [
        flow.pressure("inlet", lung),
        flow.pressure("outlet", 0.0),
        flow.no_slip("walls"),
        flow.no_slip("fold_interface"),
    ]
    sim = voxrs.FlowSimulation(mesh, conds, model=model)
    probes = {name: [] for name in case.probes}
    inlet, reports = [], []
    for _ in range(steps):
        reports.append(sim.step())
        for name, (x, y) in case.probes.items():
            probes[name].append(sim.probe(x, y)[2])
        inlet.append(sim.flow_rate("inlet"))
    assert sim.time == pytest.approx(steps * 1e-4, rel=1e-12)
    return {k: np.asarray(v) for k, v in probes.items()}, np.asarray(inlet), reports, lung


def two_step_amplitude(x):
    """Amplitude of the 2-step (saw-tooth) component of a sampled signal: a quarter of
    the rms second difference (exactly the amplitude of a pure +-A saw-tooth)."""
    return float(np.sqrt(np.mean(np.diff(x, 2) ** 2)) / 4.0)


def nyquist_share(x):
    """The 2-step amplitude over the standard deviation of ``x``: about 1 for a
    saw-tooth, below 0.15 for an oscillation resolved by 8 or more steps a period."""
    return two_step_amplitude(x) / float(np.std(x))


def test_compressible_airway_at_defaults_runs_past_the_old_failure():
    probes, inlet, reports, lung = airway_run("compressible", 50)
    # The start from rest sends pressure waves up and down the trachea and tract, so
    # the inlet rate oscillates (and may reverse) physically; what must be absent is
    # the step-to-step flip of the undamped scheme.
    assert nyquist_share(inlet[5:]) < 0.3
    ps = probes["s"]
    assert nyquist_share(ps[5:]) < 0.3
    assert 0.0 < ps[-1] < 2.0 * lung
    assert all(r["iterations"] <= 8 for r in reports)


def test_incompressible_airway_end_of_step_pressure_is_smooth():
    probes, inlet, reports, lung = airway_run("incompressible", 30)
    # Inflow (the rate is outward through the inlet, so negative) at every step.
    assert np.all(inlet[2:] < 0.0), inlet
    ps = probes["s"]
    # Incompressible: the subglottal pressure settles near the lung pressure at once
    # (the tracheal loss is small) and the end-of-step values carry no 2-step mode.
    assert np.all(np.abs(ps[2:] - lung) < 0.2 * lung), ps
    assert two_step_amplitude(ps[2:]) < 0.005 * lung


@pytest.mark.slow
@pytest.mark.parametrize("model", ["compressible", "incompressible"])
def test_airway_at_defaults_for_50_ms(model):
    probes, inlet, reports, lung = airway_run(model, 500)
    assert nyquist_share(inlet[10:]) < 0.3
    ps = probes["s"]
    # Settled: the last 10 ms of the subglottal pressure within 10% of the lung pressure.
    assert np.all(np.abs(ps[-100:] - lung) < 0.1 * lung)
    # The jet's own unsteadiness keeps a small 2-step part in the end-of-step pressure
    # (measured 0.6 Pa incompressible, 0.2 Pa compressible; 243 Pa under the undamped
    # scheme): bounded in Pa, not relative to the nearly constant signal's spread.
    assert two_step_amplitude(ps[100:]) < 0.01 * lung
    substeps = sum(r["substeps"] for r in reports)
    print(
        f"{model}: 500 steps, {substeps} sub-steps, "
        f"{np.mean([r['gmres_iterations'] for r in reports]):.1f} GMRES it/step"
    )


def test_auto_factorization_takes_the_envelope_lu_on_the_airway_only():
    """``factorization="auto"`` (the default) picks the envelope LU on the long, thin
    airway and keeps the general LU on a square; a bad name is refused by name."""
    case = voxrs.load_case(CASE_I)
    conds = [flow.pressure("inlet", 270.0), flow.pressure("outlet", 0.0), flow.no_slip("walls")]
    airway = voxrs.FlowSimulation(case.air_mesh(), conds + [flow.no_slip("fold_interface")])
    assert airway.factorization == "envelope"
    square = voxrs.Mesh.rectangle(60, 60, size=(0.01, 0.01))
    box = [
        flow.pressure("left", 1.0),
        flow.pressure("right", 0.0),
        flow.no_slip("top"),
        flow.no_slip("bottom"),
    ]
    assert voxrs.FlowSimulation(square, box).factorization == "general"
    assert voxrs.FlowSimulation(square, box, factorization="envelope").factorization == "envelope"
    direct = voxrs.FlowSimulation(square, box, factorization="envelope", linear_solver="direct")
    assert direct.factorization == "general"
    with pytest.raises(voxrs.InputError, match="'band'"):
        voxrs.FlowSimulation(square, box, factorization="band")
