"""voxrs: open, fast finite-element simulation of human voice production.

The numerics live in Rust (``voxrs._core``); this package adds what Python users
expect: plotting, case loading, the command line.
"""

from voxrs import contact, flow  # noqa: F401
from voxrs._core import (  # noqa: F401
    CaseError,
    ConvergenceError,
    FlowSimulation,
    InputError,
    Mesh,
    MeshError,
    MeshMotion,
    SolidModel,
    SolidTransient,
    SolverError,
    VoxrsError,
    __version__,
    num_threads,
    set_num_threads,
)
from voxrs.case import Case, load_case, read_gmsh  # noqa: F401
from voxrs.contact import ContactPair, plot_contact_pressure  # noqa: F401
from voxrs.flow import plot_flow_field  # noqa: F401
from voxrs.plotting import plot_mesh  # noqa: F401
from voxrs.solid import damping_ratio, plot_deformed, plot_modes, rayleigh_coefficients  # noqa: F401

__all__ = [
    "Mesh",
    "VoxrsError",
    "InputError",
    "MeshError",
    "CaseError",
    "SolverError",
    "ConvergenceError",
    "plot_mesh",
    "FlowSimulation",
    "MeshMotion",
    "flow",
    "plot_flow_field",
    "SolidModel",
    "SolidTransient",
    "rayleigh_coefficients",
    "damping_ratio",
    "plot_deformed",
    "plot_modes",
    "contact",
    "ContactPair",
    "plot_contact_pressure",
    "Case",
    "load_case",
    "read_gmsh",
    "num_threads",
    "set_num_threads",
    "__version__",
]
