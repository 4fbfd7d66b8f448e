"""Flow alone on the shipped [i:] airway from rest at the case's lung pressure.

The study of benchmarks/studies/airway_stability.md: steps the flow with the solver's
defaults, or with the options given, prints the probe pressures, the inlet flow rate and
the iterations every 10 steps, and writes one row per step as JSON (``--out``):
``[time, newton_iterations, gmres_iterations, factorizations, step_s, probe_pressures,
inlet_flow_rate, substeps, backtracks]``.

    python benchmarks/studies/airway_flow_from_rest.py --steps 600 --out run.json
    python benchmarks/studies/airway_flow_from_rest.py --rho-inf 1.0 \
        --extra '{"stabilization_velocity": "extrapolated", "max_step_cuts": 0}'
"""

import argparse
import json
import os
import time

import voxrs
from voxrs import flow

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

ap = argparse.ArgumentParser()
ap.add_argument("--model", default="compressible")
ap.add_argument("--steps", type=int, default=500)
ap.add_argument("--rho-inf", type=float, default=None)
ap.add_argument("--solver", default=None)
ap.add_argument("--extra", default="{}")
ap.add_argument("--out", default=None)
a = ap.parse_args()
case = voxrs.load_case(os.path.join(ROOT, "cases", "vowel_i.toml"))
mesh = case.air_mesh()
lung = case.config["boundary"]["lung_pressure_pa"]
conds = [
    flow.pressure("inlet", lung),
    flow.pressure("outlet", 0.0),
    flow.no_slip("walls"),
    flow.no_slip("fold_interface"),
]
kw = json.loads(a.extra)
if a.rho_inf is not None:
    kw["rho_inf"] = a.rho_inf
if a.solver:
    kw["linear_solver"] = a.solver
sim = voxrs.FlowSimulation(mesh, conds, model=a.model, **kw)
probes = case.probes
rows = []
t0 = time.time()
for k in range(a.steps):
    try:
        r = sim.step()
    except Exception as e:
        print("FAILED at step", k + 1, "t =", sim.time, type(e).__name__, str(e)[:300])
        break
    pr = {n: sim.probe(*xy)[2] for n, xy in probes.items()}
    rows.append(
        (
            sim.time,
            r["iterations"],
            r["gmres_iterations"],
            r["factorizations"],
            r["total_s"],
            pr,
            sim.flow_rate("inlet"),
            r["substeps"],
            r["backtracks"],
        )
    )
    if (k + 1) % 10 == 0 or k < 5:
        print(
            f"{k + 1:4d} t={sim.time * 1e3:.2f}ms it={r['iterations']} "
            f"gm={r['gmres_iterations']} lu={r['factorizations']} sub={r['substeps']} "
            f"{r['total_s'] * 1e3:.0f}ms "
            + " ".join(f"{n}={v:.1f}" for n, v in pr.items())
            + f" Q={rows[-1][6] * 1e3:.4f}L/s",
            flush=True,
        )
print("wall", time.time() - t0, "steps", len(rows))
if a.out:
    with open(a.out, "w") as f:
        json.dump(rows, f)
