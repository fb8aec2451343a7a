"""The slot interfaces: every stage the fused loop calls, with its argument list.

Each name below is a generic kernel function.  When numba compiles the loop for a given
set of model records, each call resolves, by the record's type, to the stage its model
registered (:class:`hailfem.fem.models.base.Model`) and is inlined: no runtime branch on
the model, and a model's stages are compiled only into loops that use it.

A stage gets the arrays it writes as arguments, never by reading them out of a record the
caller has unpacked too: two handles of one array inside one compiled loop are not known to
alias, and writes through one were not seen through the other (measured: the contact force
never reached the nodes).

Arguments (SI; ``e`` an element index; six stress components are ``xx, yy, zz, xy, yz,
zx``; ``solid`` the :class:`hailfem.fem.records.Solid` constants):
"""

from __future__ import annotations

from numba.extending import overload

from hailfem.fem.models.base import STAGES

__all__ = list(
    "deviatoric_stress yield_stress yield_floor volumetric_prepass mean_stress volumetric_leave "
    "volumetric_energy "
    "drop_inverted may_erode failure_prepass tension_verdict mark_failed failed_has_deviator "
    "failed_deviator failed_disperses failed_mean_stress failed_wave_modulus failed_energy "
    "failed_leave failed_inverted keeps_floored enter_floor floored_pressure floored_disperses "
    "bulk_viscosity contact_before contact_after "
    "contact_step contact_predict contact_settle target_displacement".split()
)


def _implementation(name: str, params: str, rec):
    stages = STAGES.get(rec.instance_class)
    if stages is None or name not in stages:
        raise TypeError(f"{rec.instance_class.__name__} registers no stage {name!r}")
    ns = {"fn": stages[name]}
    exec(f"def impl({params}):\n    return fn({params})\n", ns)  # same signature, inlined
    return ns["impl"]


def _stage(name: str, params: str, doc: str):
    ns = {"_implementation": _implementation}
    exec(
        f"def {name}({params}):\n    raise NotImplementedError('{name} runs in compiled code')\n"
        f"def typer({params}):\n    return _implementation({name!r}, {params!r}, rec)\n",
        ns,
    )
    generic = ns[name]
    generic.__doc__ = doc
    overload(generic, inline="always")(ns["typer"])
    return generic


_S6 = "sxx, syy, szz, sxy, syz, szx"

# --- constitutive: the deviatoric stress of an intact element ---------------------------
deviatoric_stress = _stage(
    "deviatoric_stress",
    f"rec, e, {_S6}, exx, eyy, ezz, dxy, dyz, dzx, rate, dt",
    "Deviator after the step from the rotated old deviator and the deviatoric strain rate "
    "(1/s) at equivalent rate ``rate``; updates the model's state of ``e``.  Returns the six "
    "components, the plastic strain increment and the mean yield stress over the step (Pa).",
)

yield_stress = _stage(
    "yield_stress",
    "rec, e, rate",
    "Current yield stress (Pa) of ``e`` at equivalent strain rate ``rate`` (1/s): the cap of "
    "what failed material can carry.",
)

yield_floor = _stage(
    "yield_floor",
    "rec, e",
    "A lower bound (Pa) of the yield stress of ``e`` at any strain rate: below it a stress "
    "is elastic without reading the rate table.",
)

# --- volumetric: the mean stress ---------------------------------------------------------
volumetric_prepass = _stage(
    "volumetric_prepass",
    "rec, solid, nodes, conn, vol0, active, n_active, status, may_erode",
    "Once per step before the element loop (e.g. nodal volumes).  Returns ``(code, element, "
    "n_inverted, elastic)``: an error code of :mod:`layout` and the element it names, the "
    "elements it found inverted (eroded if ``may_erode``), the volumetric energy it holds (J).",
)
mean_stress = _stage(
    "mean_stress",
    "rec, solid, conn, e, jac",
    "Mean stress (Pa, tension positive) of intact element ``e`` at volume ratio ``jac``.",
)
volumetric_leave = _stage(
    "volumetric_leave",
    "rec, solid, conn, e, vol_now, vol0, jac",
    "Intact ``e`` (reference volume ``vol0``) leaves (fails or erodes) at volume ``vol_now``: "
    "returns ``(released, counted)``, its volumetric energy and the part already counted as "
    "elastic this step (J).",
)
volumetric_energy = _stage(
    "volumetric_energy",
    "rec, solid, vol0, jac",
    "Volumetric energy an intact element holds itself (J; 0 where the prepass counts it).",
)
drop_inverted = _stage(
    "drop_inverted",
    "rec, conn, e, vol0",
    "Intact ``e`` inverted: forget whatever the volumetric model keeps of it.",
)

# --- failure: what tension does, and what a failed element carries ------------------------
may_erode = _stage(
    "may_erode",
    "rec",
    "Whether elements may leave the mesh (distorted or inverted) instead of stopping the run.",
)
failure_prepass = _stage(
    "failure_prepass",
    "rec, solid, nodes, conn, active, n_active, status",
    "Once per step before the element loop (e.g. the failed elements' own nodal volumes); "
    "returns the energy it holds (J, counted as elastic).",
)
tension_verdict = _stage(
    "tension_verdict",
    f"rec, solid, e, dt, {_S6}, sm, jac",
    "After the stress update of intact ``e`` (deviator ``s``, mean stress ``sm`` as the "
    "volumetric model gives it, volume ratio ``jac``): ``layout.ACTIVE`` (stays intact), "
    "``FAILED`` (becomes crushed ice) or ``ERODED``; updates the model's state of ``e``.",
)
mark_failed = _stage(
    "mark_failed",
    "rec, solid, conn, e, vol_now, jac",
    "Element ``e`` failed now at volume ``vol_now`` (ratio ``jac``); returns the energy the "
    "change dissipates (J) beyond what the intact element released.",
)
failed_has_deviator = _stage(
    "failed_has_deviator",
    "rec",
    "Whether failed material keeps a deviatoric stress (then it is rotated and updated).",
)
failed_deviator = _stage(
    "failed_deviator",
    f"rec, solid, e, {_S6}, exx, eyy, ezz, dxy, dyz, dzx, constitutive, rate, sm, dt",
    "Deviator of failed ``e`` after the step from its rotated deviator and the deviatoric "
    "strain rate, at mean stress ``sm``, never above the intact yield of the constitutive "
    "record ``constitutive`` at equivalent rate ``rate`` (1/s; read only where it can "
    "bind).  Returns the six components, the plastic strain increment and the mean flow "
    "stress (Pa).",
)
failed_mean_stress = _stage(
    "failed_mean_stress",
    "rec, solid, conn, e, jac",
    "Mean stress (Pa) failed element ``e`` carries at volume ratio ``jac``.",
)
failed_disperses = _stage(
    "failed_disperses",
    "rec, solid, e, sm, vol_now",
    "Whether failed ``e`` at mean stress ``sm`` and volume ``vol_now`` is loose debris that "
    "no longer needs the mesh (it leaves as particles, recorded as dispersed).",
)
failed_wave_modulus = _stage(
    "failed_wave_modulus", "rec, solid", "Wave modulus (Pa) of failed material, for its step."
)
failed_energy = _stage(
    "failed_energy",
    "rec, solid, e, vol0, jac",
    "Volumetric energy (J) failed ``e`` of reference volume ``vol0`` holds itself at ``jac`` "
    "(0 where the prepass counts it).",
)
failed_leave = _stage(
    "failed_leave",
    "rec, solid, conn, e, vol_now, vol0, jac",
    "Failed ``e`` leaves the mesh at volume ``vol_now``: ``(released, counted)``, the "
    "volumetric energy it held and the part the step already counted as elastic (J).",
)
failed_inverted = _stage(
    "failed_inverted",
    "rec, conn, e",
    "Failed ``e`` inverted: forget whatever the failure model keeps of it.",
)

# --- failed elements at the distortion floor (status ``FLOORED``) --------------------------
keeps_floored = _stage(
    "keeps_floored",
    "rec",
    "Whether a failed element whose step falls below the distortion floor stays in the mesh "
    "as a compression-only plateau (status ``FLOORED``) instead of leaving it (a constant).",
)
enter_floor = _stage(
    "enter_floor",
    "rec, solid, conn, e, vol_now, vol0, jac, sm",
    "Failed ``e`` at mean stress ``sm`` (Pa) reaches the distortion floor and stays as a "
    "plateau: ``(released, counted)`` as :func:`failed_leave`.",
)
floored_pressure = _stage(
    "floored_pressure",
    "rec, conn, e",
    "The pressure (Pa, positive in compression) floored ``e`` resists further compression with.",
)
floored_disperses = _stage(
    "floored_disperses",
    "rec, e, vol_now",
    "Whether floored ``e`` at volume ``vol_now`` has come apart (it leaves as dispersed).",
)

# --- bulk viscosity -------------------------------------------------------------------------
bulk_viscosity = _stage(
    "bulk_viscosity",
    "rec, rho, length, c_wave, tr",
    "``(q, q_speed)``: viscous pressure (Pa) at density ``rho``, length ``length`` (m), wave "
    "speed ``c_wave`` and volumetric strain rate ``tr`` (1/s), and the speed it adds to the "
    "stable-step estimate (m/s).",
)

# --- contact with the rigid plane z = 0 ----------------------------------------------------
contact_before = _stage(
    "contact_before",
    "rec, a, x, v, f, fc, m, live, dt",
    "Node ``a``'s contact force if it is known before the internal forces (penalty): added to "
    "``f``, recorded in ``fc``; returns its normal part, the node's load on the target (N).",
)
contact_after = _stage(
    "contact_after",
    "rec, a, x, v, f, fc, m, live, dt, dt_next, grav",
    "Node ``a``'s contact force if it needs the internal forces and the next step "
    "(kinematic): added to ``f``, recorded in ``fc``; returns its normal part (N).",
)
contact_step = _stage("contact_step", "rec", "Stable-step limit of the contact (s; inf: none).")
contact_predict = _stage(
    "contact_predict",
    "rec, dt, dt_next",
    "Once per step before the contact forces of the nodes (after the internal forces): where "
    "a moving target will be at n+2 if no force acted on it.",
)
contact_settle = _stage(
    "contact_settle",
    "rec, awake, n_awake, f, fc, m, force, dt, dt_next",
    "Once per step after every node's contact force (``force`` their normal sum, N): a "
    "moving target settles them against its own response and advances; returns the "
    "settled normal sum (N).",
)
target_displacement = _stage(
    "target_displacement",
    "rec",
    "The target's displacement under the stone now (m, along the stone's motion; 0 for a "
    "rigid target).",
)
