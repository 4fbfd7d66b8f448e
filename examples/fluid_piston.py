"""A general fluid-structure problem through voxrs.FsiSimulation: the "fluid piston".

A channel of incompressible liquid (50 mm x 10 mm, water-like) is driven by a
pressure of 100 Pa switched on at t = 0 at its inlet and ends on an elastic block
(10 mm long, E = 100 kPa, nu = 0.3, 1000 kg/m^3) clamped at its far end. The walls
slip, so the liquid moves as a rigid column and the block is in uniaxial strain.
Exact answers: the interface settles at ``u_s = p L_s / M`` with
``M = E (1 - nu) / ((1 + nu)(1 - 2 nu))``, and oscillates about it at ``f = k c_s /
(2 pi)``, ``k L_s tan(k L_s) = rho_s L_s / (rho_f L_f)`` (the liquid column is an
added mass five times the block's). The explicit staggered scheme is unstable for
such an added mass; the implicit scheme (Aitken) converges.

    python examples/fluid_piston.py [--steps 500] [--plot docs/figures/fluid_piston.png]
"""

import argparse
import math

import numpy as np
import voxrs
from voxrs import flow

H, LF, LS = 0.01, 0.05, 0.01
RHO_F, RHO_S, E, NU, P = 1000.0, 1000.0, 1e5, 0.3, 100.0


def exact():
    m = E * (1 - NU) / ((1 + NU) * (1 - 2 * NU))
    ratio = RHO_S * LS / (RHO_F * LF)
    a, b = 1e-9, math.pi / 2 - 1e-9
    for _ in range(200):
        c = 0.5 * (a + b)
        a, b = (c, b) if c * math.tan(c) < ratio else (a, c)
    return P * LS / m, 0.5 * (a + b) / LS * math.sqrt(m / RHO_S) / (2 * math.pi)


def build(coupling="implicit"):
    fluid = voxrs.Mesh.rectangle(40, 4, origin=(0.0, 0.0), size=(LF, H))
    block = voxrs.Mesh.rectangle(10, 4, origin=(LF, 0.0), size=(LS, H))
    solid = voxrs.SolidModel(block, {0: {"E": E, "nu": NU, "rho": RHO_S, "model": "linear"}})
    solid.fix("right", [0, 1])
    solid.fix("top", [1])
    solid.fix("bottom", [1])
    conditions = [
        flow.pressure("left", P),
        flow.slip("top", 1),
        flow.slip("bottom", 1),
        flow.moving_wall("right"),
    ]
    sim = voxrs.FsiSimulation(
        fluid,
        conditions,
        solid,
        interface=("right", "left"),
        model="incompressible",
        air={"density_kg_m3": RHO_F, "viscosity_pa_s": 1e-3},
        dt=1e-4,
        coupling=coupling,
        tolerance=1e-6,
        max_subiterations=50,
    )
    xy = np.asarray(block.nodes)
    probe = int(np.argmin(np.abs(xy[:, 0] - LF) + np.abs(xy[:, 1] - 0.5 * H)))
    return sim, probe


def run(steps=500):
    sim, probe = build()
    t, u, sub = [], [], 0
    for _ in range(steps):
        sub += sim.step()["subiterations"]
        t.append(sim.time)
        u.append(sim.displacement()[probe, 0])
    return np.array(t), np.array(u), sub / steps


def frequency(t, u, level):
    a, b = u[:-1] - level, u[1:] - level
    k = np.nonzero((a < 0) & (b >= 0))[0]
    ups = t[k] + (t[k + 1] - t[k]) * a[k] / (a[k] - b[k])
    return (len(ups) - 1) / (ups[-1] - ups[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--plot", default=None)
    args = ap.parse_args()
    u_s, f_exact = exact()
    t, u, sub = run(args.steps)
    f = frequency(t, u, u_s)
    print(
        f"frequency {f:.3f} Hz (exact {f_exact:.3f} Hz), mean displacement {u.mean():.4e} m "
        f"(exact {u_s:.4e} m), {sub:.2f} coupling sub-iterations a step"
    )
    # The explicit scheme on the same problem.
    sim, probe = build("explicit")
    try:
        sim.step(200)
        growth = np.abs(sim.displacement()[probe, 0] - u_s) / u_s
        print(f"explicit coupling: |u - u_s| / u_s = {growth:.3g} after 200 steps (unstable)")
    except voxrs.VoxrsError as e:
        print(f"explicit coupling failed (added-mass instability): {str(e)[:120]}...")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 3.2))
        ax.plot(t * 1e3, u * 1e6, label="voxrs (implicit coupling)")
        ax.axhline(u_s * 1e6, color="k", ls="--", lw=1, label="exact static deflection")
        ax.set_xlabel("t [ms]")
        ax.set_ylabel("interface displacement [µm]")
        ax.set_title(f"fluid piston: f = {f:.2f} Hz (exact {f_exact:.2f} Hz)")
        ax.legend(loc="lower right", fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
