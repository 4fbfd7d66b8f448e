"""The Re 20 cylinder drag beside a peer FE code (issue 14): voxrs (steady Newton,
curved quad9 and tri6, equal order, stabilized) and scikit-fem (Taylor–Hood P2/P1 on
the same curved tri6 meshes, Newton, SuperLU), same machine, same run, one thread
each. For each code and mesh level: unknowns, drag / lift / pressure-difference
errors, Newton iterations, wall time of the solve (assembly, factorizations and
back-substitutions; mesh building not included).

scikit-fem runs in its own environment, never a dependency of voxrs:

    python3 -m venv benchmarks/peer/.venv
    benchmarks/peer/.venv/bin/pip install scikit-fem meshio numpy scipy
    python benchmarks/bench_cylinder_peer.py     # writes results/bench_cylinder_peer.json
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import voxrs

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "examples"))
import cylinder_re20  # noqa: E402

PEER = HERE / "peer" / ".venv" / "bin" / "python"
LEVELS = [1, 2, 3, 4, 5, 6]


def main() -> None:
    voxrs.set_num_threads(1)
    rows = []
    host = {"loadavg_start": os.getloadavg(), "cpus": os.cpu_count()}
    for level in LEVELS:
        for kind in ("quad9", "tri6"):
            r = cylinder_re20.run(level, kind)
            r.pop("residual_history")
            rows.append({"code": f"voxrs {voxrs.__version__} ({kind})", **r})
            print(rows[-1]["code"], level, r["n_dofs"], f"{r['drag_error']:.2e}",
                  f"{r['solve_s']:.2f} s", flush=True)  # fmt: skip
        if PEER.exists():
            m = cylinder_re20.build_mesh(level, "tri6")
            with tempfile.TemporaryDirectory() as tmp:
                path = Path(tmp) / "mesh.npz"
                np.savez(path, nodes=np.asarray(m.nodes), cells=np.asarray(m.cells)[:, :6])
                env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
                out = subprocess.run(
                    [str(PEER), str(HERE / "peer" / "skfem_cylinder.py"), str(path)],
                    capture_output=True,
                    text=True,
                    env=env,
                    check=True,
                )
            r = json.loads(out.stdout.strip().splitlines()[-1])
            r.pop("residual_history")
            rows.append({"level": level, **r})
            print(r["code"], level, r["n_dofs"], f"{r['drag_error']:.2e}",
                  f"{r['solve_s']:.2f} s", flush=True)  # fmt: skip
    host["loadavg_end"] = os.getloadavg()
    res = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "host": host, "runs": rows}
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "bench_cylinder_peer.json").write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
