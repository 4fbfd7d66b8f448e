"""A first session with voxrs, step by step (about 10 s on 2 cores).

Run it from the repository root after installing voxrs (see docs/guide.md):

    python examples/tutorial.py [output directory, default out/tutorial]

It prints what it computes and checks each result against what it should be, so it
fails loudly if something is off (tests/test_examples.py runs it). Every quantity is in
SI units unless its name says otherwise (``_hz``, ``_mm``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import voxrs

ROOT = Path(__file__).resolve().parent.parent


def step(title: str) -> None:
    print(f"\n== {title}")


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)

    step("1. A case file: the paper's model of the vowel [i:]")
    case = voxrs.load_case(str(ROOT / "cases" / "vowel_i.toml"))
    print(case)  # the case is validated on load: a bad field raises voxrs.CaseError
    folds, air = case.fold_mesh(), case.air_mesh()
    print(f"fold mesh: {folds.n_cells} cells, regions {sorted(folds.region_names.values())}")
    print(f"air mesh:  {air.n_cells} cells, boundary tags {sorted(air.tags)}")
    print(f"probes (m): {case.probes}")

    step("2. Modal analysis: the fold's natural frequencies and the tract's formants")
    fold_hz = case.fold_frequencies()  # the case's output.fold_modes, ascending
    formants_hz = case.formants(3)
    print("fold natural frequencies [Hz]:", [round(f, 2) for f in fold_hz])
    print("tract formants [Hz]:", [round(f, 1) for f in formants_hz])
    # The paper: 70.65 and 142.54 Hz, formants 318 and 1957 Hz (docs/references.md R1).
    assert abs(fold_hz[0] - 70.65) / 70.65 < 0.02
    assert abs(formants_hz[0] - 318) / 318 < 0.03

    step("3. Figures: the model (like the paper's Fig. 1) and one mesh")
    from voxrs.figures import model_figure

    model_figure(case, path=str(out / "model.png"))
    voxrs.plot_mesh(case.left_fold_mesh(), path=str(out / "left_fold.png"))
    print(f"wrote {out / 'model.png'} and {out / 'left_fold.png'}")

    step("4. The solid solver on a mesh of your own: a clamped beam")
    length, height, youngs = 0.05, 0.005, 1e5  # m, m, Pa
    beam = voxrs.Mesh.rectangle(40, 4, size=(length, height))  # tags left/right/bottom/top
    model = voxrs.SolidModel(beam, {0: {"E": youngs, "nu": 0.0, "rho": 1000.0}})
    model.fix("left")  # both components on the edges tagged "left"
    freqs_hz, shapes = model.modal(2)
    print(f"beam natural frequencies [Hz]: {np.round(freqs_hz, 2)}; shapes {shapes.shape}")
    # Euler-Bernoulli: f1 = 1.875^2 / (2 pi L^2) sqrt(E I / (rho A)).
    f1 = 1.875104**2 / (2 * np.pi * length**2) * np.sqrt(youngs * height**2 / 12 / 1000.0)
    assert abs(freqs_hz[0] - f1) / f1 < 0.05, (freqs_hz[0], f1)
    model.add_traction("right", (0.0, -10.0))  # Pa on the right end
    u = model.static_solve(load_steps=2)  # large-deformation Newton, m
    print(f"tip deflection under 10 Pa: {u[:, 1].min() * 1e3:.3f} mm")
    assert u[:, 1].min() < 0
    voxrs.plot_deformed(beam, u, magnification=2.0, path=str(out / "beam.png"))

    step("5. The flow solver: Poiseuille flow in a channel")
    channel = voxrs.Mesh.rectangle(16, 8, size=(4e-3, 1e-3))
    conditions = [
        voxrs.flow.pressure("left", 0.01),  # Pa
        voxrs.flow.pressure("right", 0.0),
        voxrs.flow.no_slip("top"),
        voxrs.flow.no_slip("bottom"),
    ]
    sim = voxrs.FlowSimulation(channel, conditions, model="incompressible", dt=1.0, rho_inf=0.0)
    report = sim.step(12)
    vx, vy, p = sim.probe(2e-3, 0.5e-3)
    umax = 0.01 / 4e-3 * (1e-3) ** 2 / (8 * 1.81351e-5)  # the analytic centreline velocity
    print(f"centreline velocity {vx:.5f} m/s (analytic {umax:.5f}), pressure {p:.4f} Pa")
    print(f"last step: {report['iterations']} Newton iterations")
    assert abs(vx - umax) < 0.05 * umax

    step("6. Errors name the argument, the value and what is allowed")
    try:
        voxrs.Mesh.rectangle(-1, 5)
    except voxrs.InputError as e:
        print(f"voxrs.InputError: {e}")
    print("\ndone")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "out" / "tutorial")
