"""Contact between deformable bodies (the two vocal folds), from Python.

The numerics are in Rust (``voxrs_contact``): a :class:`ContactPair` of two tagged
surfaces of a :class:`voxrs.SolidModel` (symmetric two-pass node-to-segment,
augmented Lagrangian, regularized Coulomb friction), or a surface against a rigid
line. This module adds the solves that take pairs, the pre-adduction of a case,
the simulated EGG and a plot of the contact pressure along a surface.

Results of a pair (``ContactPair.results(model)``, ``transient_contact_results``,
``Case.preadduction()["contact"]``) are a dict with ``surfaces`` (one dict per
surface: ``tag``, ``nodes``, ``reference_xy_m`` (n, 2), ``gap_m``, ``pressure_pa``,
``friction_traction_pa``, ``status`` (0 open, 1 stick, 2 slip), ``segments``
(m, 2), ``segment_pressure_pa``, ``segment_status``, ``contact_elements``,
``contact_length_m``, ``force_n_per_m``), ``max_penetration_m`` and
``frictional_work_j_per_m``. Forces are per unit depth (plane strain).

A pair carries a committed history from one solve to the next (multipliers,
friction's stick points and tractions, the closed set): ``ContactPair.state()``
returns it as a dict of numpy arrays and ``ContactPair.set_state(state)`` hands it
to a pair of the same surfaces. :func:`transient` copies the pairs with their state.
In time steps the contact is the penalty alone, while a static solve ends with the
multipliers of its last update, which a time step would add to the penalty force:
to start a transient in equilibrium from a static state, ``pair.settle(model,
stages)`` solves it again with the multipliers taken away in stages and leaves none
(the pre-adduction does this; its ``model`` and ``pair`` are ready to continue, see
:meth:`voxrs.Case.preadduction`).
"""

from __future__ import annotations

import json
from typing import Optional, Sequence

import numpy as np

from voxrs import _core

ContactPair = _core.ContactPair

#: Status codes of ``status`` and ``segment_status``.
OPEN, STICK, SLIP = 0, 1, 2


def static_solve(model, pairs: Sequence, load_steps: int = 1, **newton) -> dict:
    """Static equilibrium of ``model`` with the contact ``pairs`` in ``load_steps``
    load steps, from (and into) ``model.displacement``.

    ``newton`` takes ``max_iterations``, ``rtol``, ``line_search``. Returns
    ``{"newton_iterations": [...], "solves_per_step": [...]}`` (one Newton solve per
    load step and per multiplier update).
    """
    return dict(_core.static_solve_with_contact(model, list(pairs), load_steps, **newton))


def transient(model, pairs: Sequence, dt: float, alpha: float = -0.05, **kwargs):
    """An HHT-alpha :class:`voxrs.SolidTransient` of a copy of ``model`` with copies
    of the contact ``pairs`` and their committed state (``u0``, default
    ``model.displacement``, ``v0``, ``max_iterations``, ``rtol``, ``line_search`` as
    ``SolidModel.transient``). Read the pairs' results with
    :func:`transient_results`."""
    return _core.transient_with_contact(model, list(pairs), dt, alpha, **kwargs)


def transient_results(transient, k: int = 0) -> dict:
    """Results of contact pair ``k`` of a transient made by :func:`transient`."""
    return dict(_core.transient_contact_results(transient, k))


def egg_signal(
    elements_in_contact: Sequence[int],
    total_elements: int = 24,
    dt_s: float = 1e-4,
    sigma_s: float = 2e-4,
) -> np.ndarray:
    """The simulated EGG of the paper (2.6): the fraction of the medial elements in
    contact per sample, Gaussian-smoothed with standard deviation ``sigma_s`` [s]
    (the paper does not give its width; 0 returns the raw fraction)."""
    counts = [int(c) for c in elements_in_contact]
    return np.asarray(_core.egg_signal(counts, total_elements, dt_s, sigma_s))


def preadduction(case, load_steps: int = 4) -> dict:
    """The pre-adduction of ``case`` (a :class:`voxrs.Case`): see
    :meth:`voxrs.Case.preadduction`."""
    return dict(_core.preadduction(case.data, load_steps))


def plot_contact_pressure(results: dict, path: Optional[str] = None, ax=None, axis: int = 1):
    """Contact pressure [kPa] along each surface of ``results`` (a pair's results, or
    a pre-adduction dict), against the reference coordinate ``axis`` (1 = y, the
    vertical position along the medial wall) in mm, over the contact zone and half a
    millimetre around it. Saves to ``path`` if given; returns the axes."""
    import matplotlib

    if path is not None and ax is None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if "contact" in results and "surfaces" not in results:
        results = results["contact"]
    if ax is None:
        _, ax = plt.subplots(figsize=(5.0, 3.4))
    markers = ["o", "s", "^", "v"]
    closed = []
    for k, s in enumerate(results["surfaces"]):
        xy = np.asarray(s["reference_xy_m"])
        order = np.argsort(xy[:, axis])
        p = np.asarray(s["pressure_pa"])[order] * 1e-3
        closed.extend(xy[order, axis][p > 0] * 1e3)
        ax.plot(
            xy[order, axis] * 1e3,
            p,
            marker=markers[k % len(markers)],
            ms=3.5,
            lw=1.0,
            label=s["tag"],
        )
    if closed:
        # the contact zone and half a millimetre around it
        ax.set_xlim(min(closed) - 0.5, max(closed) + 0.5)
    ax.set_xlabel(("x", "y")[axis] + " (reference) [mm]")
    ax.set_ylabel("contact pressure [kPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if path is not None:
        ax.figure.tight_layout()
        ax.figure.savefig(path, dpi=150)
    return ax


def _summary(r: dict) -> dict:
    keys = (
        "contact_elements",
        "medial_elements",
        "contact_length_mm",
        "max_contact_pressure_pa",
        "left_force_n",
        "right_force_n",
        "newton_iterations",
    )
    return {k: r[k] for k in keys}


def cmd_preadduct(args) -> int:
    """``voxrs preadduct CASE [--json] [--load-steps N] [--figure PATH]``."""
    import voxrs

    case = voxrs.load_case(args.case)
    r = case.preadduction(load_steps=args.load_steps)
    out = {"case": case.name, **_summary(r)}
    if args.figure:
        plot_contact_pressure(r, path=args.figure)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"case {case.name}: pre-adduction")
        print(f"medial elements in contact: {r['contact_elements']} of {r['medial_elements']}")
        print(f"contact length: {r['contact_length_mm']:.3f} mm")
        print(f"max contact pressure: {r['max_contact_pressure_pa']:.1f} Pa")
        print(
            f"contact force per unit depth: left {r['left_force_n']:.4f} N/m, "
            f"right {r['right_force_n']:.4f} N/m"
        )
        if args.figure:
            print(f"wrote {args.figure}")
    return 0


def add_preadduct_parser(sub) -> None:
    """Adds the ``preadduct`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("preadduct", help="pre-adduction of the folds (static contact step)")
    p.add_argument("case", help="case file (TOML)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--load-steps", type=int, default=4, help="load steps (default 4)")
    p.add_argument("--figure", default=None, help="plot the medial pressure profile here")
    p.set_defaults(func=cmd_preadduct)
