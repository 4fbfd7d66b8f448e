"""voxrs: open, fast finite-element simulation of human voice production.

The numerics live in Rust (``voxrs._core``); this package adds what Python users
expect: plotting, case loading, the command line.

Names are imported on first use (PEP 562), so ``import voxrs`` and the ``voxrs``
command start without loading numpy and the extension until they are needed; a Ctrl-C
in that time is then handled by the command like any other.
"""

from __future__ import annotations

import importlib

# name -> module that defines it
_EXPORTS = {
    "CaseError": "voxrs._core",
    "CheckpointError": "voxrs._core",
    "ConvergenceError": "voxrs._core",
    "FlowSimulation": "voxrs._core",
    "FsiSimulation": "voxrs._core",
    "InputError": "voxrs._core",
    "Mesh": "voxrs._core",
    "MeshError": "voxrs._core",
    "MeshMotion": "voxrs._core",
    "Simulation": "voxrs.simulation",
    "Result": "voxrs.simulation",
    "load_result": "voxrs.simulation",
    "open_result": "voxrs.results",
    "checkpoint_info": "voxrs.simulation",
    "SolidModel": "voxrs._core",
    "SolidTransient": "voxrs._core",
    "SolverError": "voxrs._core",
    "VoxrsError": "voxrs._core",
    "__version__": "voxrs._core",
    "num_threads": "voxrs._core",
    "set_num_threads": "voxrs._core",
    "Case": "voxrs.case",
    "load_case": "voxrs.case",
    "read_gmsh": "voxrs.case",
    "ContactPair": "voxrs.contact",
    "plot_contact_pressure": "voxrs.contact",
    "plot_flow_field": "voxrs.flow",
    "plot_mesh": "voxrs.plotting",
    "damping_ratio": "voxrs.solid",
    "plot_deformed": "voxrs.solid",
    "plot_modes": "voxrs.solid",
    "rayleigh_coefficients": "voxrs.solid",
    "sweep": "voxrs.sweeps",
    "open_sweep": "voxrs.sweeps",
    "SweepResult": "voxrs.sweeps",
    "SweepError": "voxrs.sweeps",
}

_SUBMODULES = (
    "_core",
    "analysis",
    "case",
    "cli",
    "contact",
    "figures",
    "flow",
    "plotting",
    "results",
    "simulation",
    "solid",
    "sweeps",
)

__all__ = [
    "Mesh",
    "VoxrsError",
    "InputError",
    "MeshError",
    "CaseError",
    "CheckpointError",
    "SolverError",
    "ConvergenceError",
    "plot_mesh",
    "FlowSimulation",
    "MeshMotion",
    "Simulation",
    "FsiSimulation",
    "Result",
    "load_result",
    "open_result",
    "results",
    "checkpoint_info",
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
    "analysis",
    "Case",
    "load_case",
    "read_gmsh",
    "num_threads",
    "set_num_threads",
    "sweep",
    "open_sweep",
    "SweepResult",
    "SweepError",
    "sweeps",
    "__version__",
]


def __getattr__(name: str):
    if name in _SUBMODULES:
        if name == "_core":
            importlib.import_module("numpy")
        return importlib.import_module(f"voxrs.{name}")
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'voxrs' has no attribute {name!r}")
    if module == "voxrs._core":
        # numpy first: the extension loads numpy's C API while it initializes.
        importlib.import_module("numpy")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
