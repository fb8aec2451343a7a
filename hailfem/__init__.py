"""hailfem: random hail fields and the loads they put on a rigid target.

The pipeline, one stage a subpackage: ``field`` (Monte Carlo hail fields) ->
``mesh`` (gmsh stones) -> ``fem`` (explicit impact of one stone) -> ``run``
(many stones, cached) -> ``stitch`` and ``stats`` (field histories and design
statistics) -> ``cli`` / exports.
"""

from hailfem.errors import HailfemError, HailfemWarning, SimulationError, UsageError
from hailfem.field import (
    Domain,
    Field,
    FieldParameters,
    SizeDistribution,
    generate_ensemble,
    generate_field,
    load_field,
    paper_field_s0,
    save_field,
)

__version__ = "0.1.0"

__all__ = [
    "Domain",
    "Field",
    "FieldParameters",
    "HailfemError",
    "HailfemWarning",
    "SimulationError",
    "SizeDistribution",
    "UsageError",
    "__version__",
    "generate_ensemble",
    "generate_field",
    "load_field",
    "paper_field_s0",
    "save_field",
]
