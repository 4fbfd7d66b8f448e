"""voxrs: open, fast finite-element simulation of human voice production.

The numerics live in Rust (``voxrs._core``); this package adds what Python users
expect: plotting, case loading, the command line.
"""

from voxrs._core import (  # noqa: F401
    ConvergenceError,
    CaseError,
    InputError,
    Mesh,
    MeshError,
    SolverError,
    VoxrsError,
    __version__,
    num_threads,
    set_num_threads,
)
from voxrs.plotting import plot_mesh  # noqa: F401
from voxrs.case import Case, load_case, read_gmsh  # noqa: F401

__all__ = [
    "Mesh",
    "VoxrsError",
    "InputError",
    "MeshError",
    "CaseError",
    "SolverError",
    "ConvergenceError",
    "plot_mesh",
    "Case",
    "load_case",
    "read_gmsh",
    "num_threads",
    "set_num_threads",
    "__version__",
]
