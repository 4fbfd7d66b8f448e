"""The phonating [i:] case (cases/vowel_i_phonating.toml) with another coupling scheme
or time step: f0 and Wg_max against the explicit run at the paper's step.

    python benchmarks/studies/phonating_schemes.py --tag implicit --coupling implicit
    python benchmarks/studies/phonating_schemes.py --tag dt5e-5 --dt 5e-5
    python benchmarks/studies/phonating_schemes.py --tag explicit-linear30 --predictor linear \
        --duration 0.03 [--set boundary.lung_pressure_pa=500]

Writes benchmarks/results/phonating_<tag>_<model>.npz and prints the metrics (JSON).
"""

import argparse
import json
import math
import os
import time

import voxrs

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CASE = os.path.join(ROOT, "cases", "vowel_i_phonating.toml")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tag", required=True)
    ap.add_argument("--flow", default="incompressible")
    ap.add_argument("--coupling", default="explicit")
    ap.add_argument("--predictor", default="previous", help="previous (the paper) or linear")
    ap.add_argument("--dt", type=float, default=None)
    ap.add_argument("--duration", type=float, default=0.06)
    ap.add_argument("--rel-tol", type=float, default=0.1, help="settled-period tolerance")
    ap.add_argument("--set", action="append", default=[], help="case field, table.key=value")
    args = ap.parse_args()
    case = voxrs.load_case(CASE)
    if args.set:
        from voxrs.case import with_overrides

        case = with_overrides(case, args.set)
    sim = voxrs.Simulation(
        case, flow=args.flow, coupling=args.coupling, predictor=args.predictor, dt=args.dt
    )
    start = time.perf_counter()
    try:
        res = sim.run(args.duration, progress=True, chunk=50)
        error = None
    except (voxrs.VoxrsError, KeyboardInterrupt) as e:
        res, error = e.result, str(e) or type(e).__name__
    res.meta["wall_s"] = time.perf_counter() - start
    res.meta["error"] = error
    res.save(os.path.join(ROOT, "benchmarks", "results", f"phonating_{args.tag}_{args.flow}.npz"))
    try:
        m = res.metrics(rel_tol=args.rel_tol)
    except voxrs.analysis.AnalysisInputError as e:
        m = {"error": str(e)}
    out = {
        "tag": args.tag,
        "flow": args.flow,
        "coupling": args.coupling,
        "predictor": args.predictor,
        "set": args.set,
        "dt_s": sim.dt,
        "duration_s": res.duration_s,
        "wall_s": res.meta["wall_s"],
        "run_error": error,
        "metrics": {k: v for k, v in m.items() if not (isinstance(v, float) and math.isnan(v))},
    }
    print(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
