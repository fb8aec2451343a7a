"""Stage 1 of the pipeline: random hail fields and the statistics that need no FE."""

from hailfem.field.arrival import contact_times, half_extent, symmetry_axis, tilt
from hailfem.field.conventional import sequential_centres
from hailfem.field.distribution import SizeDistribution
from hailfem.field.generate import draw_count, field_rng, generate_ensemble, generate_field
from hailfem.field.grid import cells_per_axis, grid_centres
from hailfem.field.interference import (
    InterferenceResult,
    clopper_pearson,
    exact_interference_probability,
    interference_probability,
    interference_study,
)
from hailfem.field.io import (
    field_from_csv,
    field_from_dict,
    field_to_csv,
    field_to_dict,
    load_field,
    paper_field_s0,
    save_field,
)
from hailfem.field.model import COUNT_LAWS, Domain, Field, FieldParameters
from hailfem.field.stats import (
    EnsembleSummary,
    FieldSummary,
    diameter_histogram,
    expected_interval,
    impact_intervals,
    summarise_ensemble,
    summarise_field,
)

__all__ = [
    "COUNT_LAWS",
    "Domain",
    "EnsembleSummary",
    "Field",
    "FieldParameters",
    "FieldSummary",
    "InterferenceResult",
    "SizeDistribution",
    "cells_per_axis",
    "clopper_pearson",
    "contact_times",
    "diameter_histogram",
    "draw_count",
    "exact_interference_probability",
    "expected_interval",
    "field_from_csv",
    "field_from_dict",
    "field_rng",
    "field_to_csv",
    "field_to_dict",
    "generate_ensemble",
    "generate_field",
    "grid_centres",
    "half_extent",
    "impact_intervals",
    "interference_probability",
    "interference_study",
    "load_field",
    "paper_field_s0",
    "save_field",
    "sequential_centres",
    "summarise_ensemble",
    "summarise_field",
    "symmetry_axis",
    "tilt",
]
