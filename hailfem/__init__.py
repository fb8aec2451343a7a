"""hailfem: random hail fields and the loads they put on a rigid target.

The pipeline, one stage a subpackage: ``field`` (Monte Carlo hail fields) ->
``mesh`` (gmsh stones) -> ``fem`` (explicit impact of one stone) -> ``stone``
(one stone end to end) -> ``run`` (many stones, cached) -> ``stitch`` and
``stats`` (field histories and design statistics) -> ``cli`` / exports.

Top-level names are imported on first use, so that ``import hailfem`` (and the
command line) starts fast.
"""

from importlib import import_module

from hailfem.errors import HailfemError, HailfemWarning, SimulationError, UsageError

__version__ = "0.1.0"

_LAZY = {
    "Domain": "hailfem.field",
    "Field": "hailfem.field",
    "FieldParameters": "hailfem.field",
    "SizeDistribution": "hailfem.field",
    "generate_ensemble": "hailfem.field",
    "generate_field": "hailfem.field",
    "load_field": "hailfem.field",
    "paper_field_s0": "hailfem.field",
    "save_field": "hailfem.field",
    "Material": "hailfem.fem",
    "SolverSettings": "hailfem.fem",
    "simulate": "hailfem.fem",
    "MeshSpec": "hailfem.mesh",
    "mesh_stone": "hailfem.mesh",
    "StoneSpec": "hailfem.stone",
    "StoneResult": "hailfem.stone",
    "simulate_stone": "hailfem.stone",
}

__all__ = [
    "HailfemError",
    "HailfemWarning",
    "SimulationError",
    "UsageError",
    "__version__",
    *sorted(_LAZY),
]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'hailfem' has no attribute {name!r}")
