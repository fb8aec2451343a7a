"""Solver settings, composed of one options object per model slot plus the run's numerics.

Every option is declared once (:func:`hailfem.options.option`): its default, range, unit
and help are what validation, the command line and the summaries read.  Which model fills
a slot is the type of its options object (``CrushedIceOptions`` -> ``crush``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

from hailfem.errors import UsageError
from hailfem.fem import models
from hailfem.fem.models.bulk_viscosity import BulkViscosityOptions
from hailfem.fem.models.crushed_ice import CrushedIceOptions
from hailfem.fem.models.kinematic_contact import KinematicContactOptions
from hailfem.fem.models.nodal_pressure import NodalPressureOptions
from hailfem.fem.models.von_mises import VonMisesOptions
from hailfem.options import declared_options, flat_name, option, validate_options

__all__ = [
    "SolverSettings",
    "TimeStepOptions",
    "RunOptions",
    "OutputOptions",
    "MODEL_SLOTS",
    "GROUPS",
]

# settings fields that hold a model's options, and the slot they fill
MODEL_SLOTS = {
    "constitutive": "constitutive",
    "volumetric": "volumetric",
    "failure": "failure",
    "viscosity": "viscosity",
    "contact": "contact",
}


@dataclass(frozen=True)
class TimeStepOptions:
    """The explicit step and what an element's step may do."""

    safety_factor: float = option(
        0.9,
        low=0.0,
        high=2.0,
        low_open=True,
        cli="--safety-factor",
        help="time step / stable step (elements and contact)",
    )
    distortion_erosion: float = option(
        0.7,
        low=0.0,
        high=0.9,
        cli="--distortion-erosion",
        help="an element whose stable step falls below this fraction of the mesh's initial "
        "step (or that inverts) leaves the mesh as particles, with failure models that erode; "
        "the flattest elements of the crushed pile otherwise set the step. The run's step sits "
        "at this floor: a lower one costs steps and keeps more of the pile, which carries "
        "load on fast flat stones (validation/time_step: their 50 us-mean peaks rise until "
        "0.3); --failure crush-plateau keeps that pile as a compression-only plateau instead",
    )
    mass_scaled_step: float = option(
        1.0,
        low=1.0,
        high=3.0,
        cli="--mass-scaled-step",
        help="raise the mesh's initial stable step to this multiple of its smallest element's "
        "by adding mass to the elements below it (element mass scaling; the added mass is in "
        "every summary); the distortion floor and the collapse limit, fractions of that step, "
        "rise with it; 1: off",
    )
    max_added_mass: float = option(
        0.01,
        low=0.0,
        high=0.05,
        cli="--max-added-mass",
        help="largest mass that --mass-scaled-step may add, as a fraction of the stone's; a "
        "step that needs more stops with an error",
    )
    min_step_ratio: float = option(
        0.01,
        low=0.0,
        high=0.9,
        cli="--min-step-ratio",
        help="stop with an error when an element that may not leave the mesh has its step "
        "fall below this fraction of the initial step",
    )

    def __post_init__(self) -> None:
        validate_options(self)


@dataclass(frozen=True)
class RunOptions:
    """When a run ends and what it checks."""

    end_time_factor: float = option(
        3.0,
        low=0.0,
        high=1e4,
        low_open=True,
        cli="--end-time-factor",
        help="hard time limit as a multiple of g1/v0, the stone's crossing time",
    )
    quiet_time_factor: float = option(
        0.05,
        low=0.0,
        high=1e4,
        cli="--quiet-time-factor",
        help="end once the force has been zero for this multiple of g1/|v|, the stone's "
        "crossing time at its own speed (at least 10 output intervals) and the load is "
        "done (--end-rule); above --end-time-factor times |v|/v_n every run goes to its time "
        "limit",
    )
    end_rule: str = option(
        "momentum",
        choices=("momentum", "forecast"),
        cli="--end-rule",
        help="when a quiet run's load is done: 'momentum', less than 0.02 m v in the node "
        "velocities towards the plane; 'forecast', less than --arriving-momentum will still "
        "land before the time limit, its pieces flying as rigid bodies (it ends a stone "
        "that spins away, and follows one whose pieces strike again)",
    )
    arriving_momentum: float = option(
        0.001,
        low=0.0,
        high=1.0,
        low_open=True,
        cli="--arriving-momentum",
        help="with --end-rule forecast, a quiet run ends when the momentum that will still "
        "land on the plane before the time limit (its pieces flying as rigid bodies, loose "
        "particles straight) is below this fraction of m v; a rigid piece's strike gives "
        "back at most twice the normal momentum it brings, so the normal impulse of the "
        "strikes the forecast sees is at most twice this fraction of m v",
    )
    energy_limit: float = option(
        0.05,
        low=0.0,
        high=10.0,
        low_open=True,
        cli="--energy-limit",
        help="largest energy balance error, as a fraction of the initial energy",
    )
    gravity: float = option(
        0.0,
        unit="m/s^2",
        low=0.0,
        high=1e3,
        cli="--gravity",
        help="gravity along -z; 0 because an impact lasts under a millisecond",
    )

    def __post_init__(self) -> None:
        validate_options(self)
        if self.end_rule == "forecast" and self.gravity > 0.0:
            # the forecast flies the pieces without gravity: a rising piece would come back
            raise UsageError(
                f"--end-rule forecast needs --gravity 0 (got {self.gravity:g} m/s^2): its "
                "pieces fly without gravity"
            )


@dataclass(frozen=True)
class OutputOptions:
    """What the run records."""

    output_interval: float = option(
        1e-6,
        unit="s",
        low=1e-9,
        high=1e-3,
        cli="--output-interval",
        cli_unit="us",
        cli_scale=1e6,
        help="interval of the resampled force history and of the driver's checks",
    )
    force_filter: str = option(
        "butter4-50kHz",
        text=True,
        cli="--force-filter",
        aliases=("--filter",),
        help="zero-phase filter of the reported force: raw, meanNus, butterK-FkHz, cfcN",
    )
    frame_interval: float | None = option(
        None,
        unit="s",
        low=1e-9,
        high=1.0,
        none_ok=True,
        help="interval of ParaView frames; None writes none",
    )

    def __post_init__(self) -> None:
        validate_options(self)
        from hailfem.fem.signals import check_filter

        check_filter(self.force_filter, self.output_interval)


# settings fields that hold plain option groups
GROUPS = {"time_step": TimeStepOptions, "run": RunOptions, "output": OutputOptions}


@dataclass(frozen=True)
class SolverSettings:
    """Numerical and physical choices of a stone run: one options object per model slot
    (its type says which model) and the option groups of the run.

    Build from keyword names with :meth:`of` (``SolverSettings.of(failure="erode",
    failure_delay=0.0)``, the command line's names in SI units).
    """

    constitutive: Any = field(default_factory=VonMisesOptions)
    volumetric: Any = field(default_factory=NodalPressureOptions)
    failure: Any = field(default_factory=CrushedIceOptions)
    viscosity: Any = field(default_factory=BulkViscosityOptions)
    contact: Any = field(default_factory=KinematicContactOptions)
    time_step: TimeStepOptions = field(default_factory=TimeStepOptions)
    run: RunOptions = field(default_factory=RunOptions)
    output: OutputOptions = field(default_factory=OutputOptions)

    def __post_init__(self) -> None:
        for name, slot in MODEL_SLOTS.items():
            m = models.model_of(getattr(self, name))
            if m.slot != slot:
                raise UsageError(f"{name}: {m.name!r} is a {m.slot} model, not a {slot} model")
        for name, cls in GROUPS.items():
            if not isinstance(getattr(self, name), cls):
                raise UsageError(f"{name} must be {cls.__name__}")
        if self.run.end_rule == "forecast" and self.model_name("contact") == "panel":
            # the forecast knows the fixed plane z = 0, not a panel that moves
            raise UsageError(
                "--end-rule forecast works with a rigid target (--contact kinematic or "
                "penalty), not with --contact panel"
            )

    # --- which models -----------------------------------------------------------------
    def model(self, slot: str) -> models.Model:
        """The model that fills ``slot``."""
        return models.model_of(getattr(self, slot))

    def model_name(self, slot: str) -> str:
        return self.model(slot).name

    # --- keyword construction (the command line's names) ---------------------------------
    @classmethod
    def of(cls, **flat: Any) -> SolverSettings:
        """Settings from keyword names: ``failure``, ``contact``, ``volumetric`` (model
        names) and any declared option by its keyword name (SI units)."""
        base = cls()
        chosen = {
            name: flat.pop(name, None) or base.model_name(slot)
            for name, slot in MODEL_SLOTS.items()
        }
        unused = dict(flat)
        parts: dict[str, Any] = {}
        for name, slot in MODEL_SLOTS.items():
            m = models.model(slot, chosen[name])
            parts[name] = _build(m.options, unused)
        for name, group in GROUPS.items():
            parts[name] = _build(group, unused)
        if unused:
            owners = _option_owners()
            msgs = []
            for key in sorted(unused):
                if key not in owners:
                    msgs.append(f"{key!r} is no solver option")
                else:
                    slot, where = owners[key]
                    msgs.append(
                        f"{key!r} applies to {slot} models {', '.join(where)}, not {chosen[slot]!r}"
                    )
            raise UsageError("; ".join(msgs))
        return cls(**parts)

    def with_options(self, **flat: Any) -> SolverSettings:
        """A copy with some keyword options changed (models kept unless named)."""
        return SolverSettings.of(**{**self.flat(), **flat})

    def flat(self) -> dict[str, Any]:
        """Keyword form: model names and every declared option (inverse of :meth:`of`)."""
        out: dict[str, Any] = {}
        for name in MODEL_SLOTS:
            out[name] = self.model_name(name)
        for name in (*MODEL_SLOTS, *GROUPS):
            obj = getattr(self, name)
            for f, info in declared_options(obj):
                out[flat_name(f, info)] = getattr(obj, f.name)
        return out

    # --- serialisation ------------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON form: each slot as ``{"model": name, option: value}``, groups as dicts."""
        d: dict[str, Any] = {}
        for name in MODEL_SLOTS:
            d[name] = {"model": self.model_name(name), **asdict(getattr(self, name))}
        for name in GROUPS:
            d[name] = asdict(getattr(self, name))
        return d

    @classmethod
    def from_dict(cls, d: dict) -> SolverSettings:
        unknown = set(d) - set(MODEL_SLOTS) - set(GROUPS)
        if unknown:
            raise UsageError(f"unknown solver settings {sorted(unknown)}")
        parts: dict[str, Any] = {}
        try:
            for name, slot in MODEL_SLOTS.items():
                if name in d:
                    sub = dict(d[name])
                    m = models.model(slot, sub.pop("model"))
                    parts[name] = m.options(**sub)
            for name, group in GROUPS.items():
                if name in d:
                    parts[name] = group(**d[name])
        except (TypeError, KeyError) as e:
            raise UsageError(f"malformed solver settings: {e}") from None
        return cls(**parts)

    def replace_group(self, name: str, **values: Any) -> SolverSettings:
        """A copy with fields of one option group replaced (e.g. ``output``)."""
        return replace(self, **{name: replace(getattr(self, name), **values)})

    def describe(self) -> dict:
        """The physics of a run in words and numbers: model names, their options."""
        return {
            name: {"model": self.model_name(name), "what": self.model(name).doc}
            | asdict(getattr(self, name))
            for name in MODEL_SLOTS
        }


def _build(cls, unused: dict) -> Any:
    kw = {}
    for f, info in declared_options(cls):
        key = flat_name(f, info)
        if key in unused:
            kw[f.name] = unused.pop(key)
    return cls(**kw)


def _option_owners() -> dict[str, tuple[str, tuple[str, ...]]]:
    owners: dict[str, tuple[str, list[str]]] = {}
    for name, slot in MODEL_SLOTS.items():
        for m in models.MODELS[slot].values():
            for f, info in declared_options(m.options):
                owners.setdefault(flat_name(f, info), (name, []))[1].append(m.name)
    return {k: (s, tuple(v)) for k, (s, v) in owners.items()}


def all_declarations():
    """``(owner, field, info)`` of every declared solver option (models and groups)."""
    out = []
    for slot in MODEL_SLOTS.values():
        for m in models.MODELS[slot].values():
            for f, info in declared_options(m.options):
                out.append((f"{slot}:{m.name}", f, info))
    for name, group in GROUPS.items():
        for f, info in declared_options(group):
            out.append((name, f, info))
    return out
