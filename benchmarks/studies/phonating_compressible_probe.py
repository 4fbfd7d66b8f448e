"""The phonating case in compressible air, printing every millisecond the range of the
subglottal pressure over the last 5 ms, the widest glottis, the largest speed and the
flow's Newton iterations: to see whether the subglottal resonance grows.

    python benchmarks/studies/phonating_compressible_probe.py TAG COUPLING RHO_INF DURATION_S

COUPLING is explicit or implicit. The record goes to
benchmarks/results/phonating_probe_<TAG>_compressible.npz every 10 ms.
"""

import os
import sys
import time

import numpy as np
import voxrs

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASE = os.path.join(ROOT, "cases", "vowel_i_phonating.toml")


def main():
    tag, coupling = sys.argv[1], sys.argv[2]
    rho_inf, duration = float(sys.argv[3]), float(sys.argv[4])
    sim = voxrs.Simulation(CASE, flow="compressible", coupling=coupling, rho_inf=rho_inf)
    out = os.path.join(ROOT, "benchmarks", "results", f"phonating_probe_{tag}_compressible.npz")
    start = time.perf_counter()
    n = int(round(duration / sim.dt)) // 10
    for k in range(n):
        sim.step(10)
        r = sim.result().record
        t = r["t"]
        s = t > t[-1] - 0.005
        rate = (time.perf_counter() - start) / (10 * (k + 1))
        print(
            f"{t[-1] * 1e3:.1f} ms p_s {r['p_s_pa'][s].min():.0f}..{r['p_s_pa'][s].max():.0f} "
            f"wg {r['glottal_width_m'][s].max() * 1e3:.3f} "
            f"vmax {r['max_velocity_m_s'][s].max():.1f} "
            f"flow_it {np.mean(r['flow_iterations'][-10:]):.1f} {rate:.2f} s/step",
            flush=True,
        )
        if k % 10 == 9 or k + 1 == n:
            sim.result().save(out)


if __name__ == "__main__":
    main()
