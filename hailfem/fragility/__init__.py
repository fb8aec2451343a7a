"""Fragility of a panel under hail: P(break) over hail size, speed, angle and tilt, and risk.

grid (``grid``: the sweep, validated at construction) -> each point a stone FE result
(``sweep``: through the cached stone stage, oblique arrivals as oblique stones) -> the
panel's response and its glass's P_break (``point``, ``loads``: the plate and glass
stages, cached per point) -> the table (``table``) -> damage functions of hail diameter or
kinetic energy (``damage``), the annual breakage at a site from a hazard curve
(``hazard``), the storm's breakage against tilt (``stow``) -> files and plots (``job``).
See ``hailfem fragility``.

The names below are imported on first use (PEP 562), so that the command line can read the
grid's declared options without loading the solver and plate stacks.
"""

from __future__ import annotations

from hailfem.lazy import lazy_names

_WHERE = {
    "COLUMNS": "table",
    "DEFAULT_FALL_SPEED": "defaults",
    "DEFAULT_KNOT_TOLERANCE": "defaults",
    "INTENSITIES": "damage",
    "AnnualBreakage": "hazard",
    "DamageFunction": "damage",
    "DamageSlice": "job",
    "FragilityGrid": "grid",
    "FragilityJobResult": "job",
    "FragilityResult": "sweep",
    "FragilityTable": "table",
    "HazardCurve": "hazard",
    "Kinematics": "grid",
    "PanelSetup": "point",
    "PointResult": "point",
    "PointStore": "point",
    "PresetOutcome": "sweep",
    "Storm": "stow",
    "StowResult": "stow",
    "annual_breakage": "hazard",
    "damage_function": "damage",
    "evaluate_point": "point",
    "fragility_job": "job",
    "preset_list": "sweep",
    "read_damage_function": "damage",
    "read_hazard": "hazard",
    "read_table": "table",
    "record_load": "loads",
    "run_fragility": "sweep",
    "stow_study": "stow",
    "thin_knots": "loads",
}

__all__ = sorted(_WHERE)


__getattr__, __dir__ = lazy_names(__name__, _WHERE, globals())
