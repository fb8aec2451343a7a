"""Run the explicit solver on a body: the compiled loop plus its hooks, into a result."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hailfem.errors import SimulationError
from hailfem.fem import layout as L
from hailfem.fem.body import FIX_X, FIX_Y, Body
from hailfem.fem.loop import advance
from hailfem.fem.material import Material
from hailfem.fem.models.kinematic_contact import resolved_friction
from hailfem.fem.monitors import (
    EndWhenDone,
    EnergyBalance,
    Monitor,
    Run,
    balance_error,
    worst_element,
)
from hailfem.fem.settings import SolverSettings
from hailfem.fem.signals import apply_filter, resample_force
from hailfem.fem.state import SolverState, build_state
from hailfem.fem.summary import ImpactSummary, element_fates, peak

__all__ = ["ImpactResult", "simulate"]


@dataclass(frozen=True)
class ImpactResult:
    """Force on the target and the energy ledger of one impact (whole body, SI).

    time_raw, force_raw: (K,) every time step.  time, force: (M,) bin centres and
    bin means at ``interval``; force_filtered: (M,) through ``filter_name``.  tangential:
    (M, 2) bin means of the friction force on the target along x and y of the whole body
    (a mirror plane x = 0 makes the x part zero, a quarter model both).
    target_displacement: (M,) the target's displacement under the stone at ``time`` (m,
    along the stone's motion; zeros for a rigid target).
    energy_time: (P,), energy: (P, 8) ledger at each output (columns
    :data:`hailfem.fem.layout.ENERGY_NAMES`), of the model (a half or quarter of the body
    when a mirror model ran).  summary: scalars.  state: the final solver state.
    """

    time_raw: np.ndarray
    force_raw: np.ndarray
    interval: float
    time: np.ndarray
    force: np.ndarray
    filter_name: str
    force_filtered: np.ndarray
    energy_time: np.ndarray
    energy: np.ndarray
    summary: ImpactSummary
    state: SolverState = field(repr=False)
    tangential: np.ndarray | None = None
    target_displacement: np.ndarray | None = None


def _fail(code: int, run: Run) -> SimulationError:
    st = run.state
    where = f"step {int(st.clock[L.STEP])}, t = {st.time * 1e3:.4f} ms"
    if code == L.NOT_FINITE:
        node = int(st.info[L.INFO_NODE])
        at = (
            ""
            if node < 0
            else (f"; first bad node {node} at {np.array2string(st.x[node] * 1e3, precision=2)} mm")
        )
        return SimulationError(f"NaN or infinite value at {where}{at}; {worst_element(run)}")
    e = int(st.info[L.INFO_ELEMENT])
    centre = np.array2string(st.x[st.conn[e]].mean(axis=0) * 1e3, precision=2)
    if code == L.INVERTED:
        return SimulationError(
            f"element {e} at {centre} mm inverted at {where} and erosion is "
            f"off (failure 'none'); use a failure model that erodes (erode, fail)"
        )
    return SimulationError(
        f"time step of element {e} at {centre} mm collapsed below "
        f"{run.settings.time_step.min_step_ratio:g} x the initial step at {where}"
    )


def _summarise(
    t_raw,
    f_raw,
    interval,
    t_grid,
    f_grid,
    filter_name,
    f_filtered,
    energy_rows,
    state,
    body,
    speed,
    settings,
    extras,
) -> ImpactSummary:
    mean_name = f"mean{interval * 1e6:g}us"
    peaks, t_peaks = {}, {}
    for name, t, f in (
        ("raw", t_raw, f_raw),
        (mean_name, t_grid, f_grid),
        (filter_name, t_grid, f_filtered),
    ):
        p, tp = peak(t, f)
        peaks[name], t_peaks[name] = p * 1e-3, tp * 1e3
    impulse = float(np.sum(f_grid) * interval)
    momentum = body.full_mass * speed
    above = np.nonzero(f_grid > 0.01 * max(f_grid.max(initial=0.0), 1e-300))[0]
    duration = float(t_grid[above[-1]] - t_grid[above[0]] + interval) if above.size else 0.0
    e = energy_rows[-1][1] if energy_rows else state.energy
    errors = [abs(balance_error(r[1])) for r in energy_rows]
    return ImpactSummary(
        peak_force_kN=peaks,
        time_to_peak_ms=t_peaks,
        impulse_Ns=impulse,
        momentum_Ns=momentum,
        impulse_over_momentum=impulse / momentum if momentum else float("nan"),
        contact_duration_ms=duration * 1e3,
        energies_J={n: float(e[i] / body.mass_fraction) for i, n in enumerate(L.ENERGY_NAMES)},
        element_fates=element_fates(state.status),
        steps=int(state.clock[L.STEP]),
        dt_min_s=float(state.clock[L.DT_SMALLEST]),
        dt_max_s=float(state.clock[L.DT_LARGEST]),
        n_nodes=body.n_nodes,
        n_elements=body.n_elements,
        model_fraction=body.mass_fraction,
        mass_kg=body.full_mass,
        added_mass_fraction=state.added_mass_kg / body.mass,
        simulated_time_ms=state.time * 1e3,
        max_energy_balance_error=float(max(errors, default=0.0)),
        physics=settings.describe(),
        **extras,
    )


def simulate(
    body: Body,
    material: Material,
    settings: SolverSettings,
    velocity: np.ndarray,
    angular_velocity: np.ndarray | None = None,
    time_scale: float | None = None,
    monitors: Sequence[Monitor] = (),
) -> ImpactResult:
    """Impact of ``body`` (moving at ``velocity``, m/s: (3,) or (N, 3)) on the plane Z = 0.

    ``time_scale`` (s) sets the time limit and, times the normal over the total speed, the
    quiet time (default: body height over the normal speed).  ``monitors`` are extra hooks
    (progress, writers); the energy check and the termination rule are always on.
    """
    t_wall = time.perf_counter()
    velocity = np.asarray(velocity, dtype=float)
    mean_v = velocity.reshape(-1, 3).mean(axis=0)
    speed = max(-float(mean_v[2]), 1e-12)
    if time_scale is None:
        time_scale = float(np.ptp(body.points[:, 2])) / speed
    out = settings.output
    state = build_state(body, material, settings, velocity, angular_velocity)
    # the loop returns when its per-step buffers are full: size them for a few intervals
    steps_per_interval = out.output_interval / state.clock[L.DT_NEW]
    cap = int(min(max(8 * steps_per_interval + 64, 256), 1_000_000))
    state.book = state.book._replace(out_t=np.empty(cap), out_f=np.empty((cap, 4)))
    # Start one step's travel above the plane: a node touching it at t = 0 would cross it in
    # the first step (no contact force exists before the first step) and the next step would
    # lift it out again, an elastic bounce of the bottom layer.  Times are shifted back.
    gap = 1.01 * speed * float(state.clock[L.DT_NEW]) if body.points[:, 2].min() <= 0 else 0.0
    state.x[:, 2] += gap
    t_shift = gap / speed
    run = Run(
        state=state,
        body=body,
        settings=settings,
        time_scale=time_scale,
        t_end=settings.run.end_time_factor * time_scale,
        speed=speed,
    )
    # A gap in the load closes at the speed the ice moves, along the target too where
    # friction couples the two: the quiet time is the crossing time at the stone's own
    # speed.  Scaled by the normal speed alone, a grazing stone (0.85 m/s normal, 17.7 m/s
    # along) was followed for 1 ms after a 0.2 ms load (validation/end_of_load).  Without
    # friction the motion along the target changes nothing, the end of the run included.
    friction = resolved_friction(getattr(settings.contact, "friction", None))
    own_speed = max(float(np.linalg.norm(mean_v)), speed) if friction > 0.0 else speed
    quiet = max(
        settings.run.quiet_time_factor * time_scale * speed / own_speed, 10 * out.output_interval
    )
    hooks = [
        EnergyBalance(settings.run.energy_limit),
        EndWhenDone(quiet, settings.run.end_rule, settings.run.arriving_momentum),
        *monitors,
    ]
    interval = out.output_interval
    out_t, out_f = state.book.out_t, state.book.out_f
    for h in hooks:
        h.start(run)
    scale = 1.0 / body.mass_fraction
    contact_tol = 1e-3 * body.full_mass * speed / time_scale
    solver_time = 0.0
    element_cycles = 0.0
    reason = None
    t_next = interval
    args = state.kernel_args()
    try:
        while reason is None:
            n_live = state.n_active
            t0 = time.perf_counter()
            code = advance(*args, t_next)
            solver_time += time.perf_counter() - t0
            w = int(state.info[L.INFO_WRITTEN])
            element_cycles += w * 0.5 * (n_live + state.n_active)
            if w:
                tf = (out_t[:w].copy(), out_f[:w, 0] * scale)
                run.force_chunks.append(tf)
                run.tangential_chunks.append(out_f[:w, 1:3].copy())
                run.target_chunks.append(out_f[:w, 3].copy())
                run.last_force = float(np.max(np.abs(tf[1])))
                if run.first_contact is None and run.last_force > contact_tol:
                    run.first_contact = float(tf[0][0])
            if code == L.BUFFER_FULL:
                continue
            if code != L.OK:
                raise _fail(code, run)
            run.energy_rows.append((state.time, state.energy.copy()))
            for h in hooks:
                reason = h.check(run) or reason
            t_next += interval
    finally:
        state.sync_positions()
        for h in hooks:
            h.finish(run)
    if run.force_chunks:
        t_raw = np.concatenate([c[0] for c in run.force_chunks]) - t_shift
        f_raw = np.concatenate([c[1] for c in run.force_chunks])
        ft_raw = np.concatenate(run.tangential_chunks)
        w_raw = np.concatenate(run.target_chunks)
        keep = t_raw > 0.0  # the first step crosses the gap: no force there
        t_raw, f_raw, ft_raw, w_raw = t_raw[keep], f_raw[keep], ft_raw[keep], w_raw[keep]
    else:
        t_raw = f_raw = w_raw = np.zeros(0)
        ft_raw = np.zeros((0, 2))
    t_grid, f_grid = resample_force(t_raw, f_raw, interval)
    tangential = np.zeros((len(t_grid), 2))
    # the kernel records the contact force on the stone; the target feels its opposite.
    # A mirror plane x = 0 (fixed x velocity) cancels the x friction of the two halves
    # and doubles the y friction (scale); a quarter model's net friction is zero
    mirrored = int(np.bitwise_or.reduce(body.fix)) if len(body.fix) else 0
    for j, mirror in enumerate((FIX_X, FIX_Y)):
        if not mirrored & mirror:
            tangential[:, j] = resample_force(
                t_raw, -ft_raw[:, j] * scale, interval, t_grid[-1] + 0.5 * interval
            )[1][: len(t_grid)]
    # a displacement is a state, not a rate: sampled at the bin centres, not averaged
    target_w = np.interp(t_grid, t_raw, w_raw) if len(t_raw) else np.zeros(len(t_grid))
    contact_model = settings.model("contact")
    target = contact_model.summary(state.physics.contact) if contact_model.summary else {}
    energy_time = np.array([r[0] for r in run.energy_rows]) - t_shift
    energy = np.array([r[1][: L.N_LEDGER] for r in run.energy_rows]).reshape(-1, L.N_LEDGER)
    f_filtered = apply_filter(f_grid, interval, out.force_filter)
    tangential_extras = {
        "tangential_impulse_Ns": tuple(float(x) for x in tangential.sum(axis=0) * interval),
        "peak_tangential_force_kN": float(np.hypot(*tangential.T).max(initial=0.0) * 1e-3),
    }
    summary = _summarise(
        t_raw,
        f_raw,
        interval,
        t_grid,
        f_grid,
        out.force_filter,
        f_filtered,
        run.energy_rows,
        state,
        body,
        speed,
        settings,
        {
            "end_reason": reason,
            "solver_time_s": solver_time,
            "wall_time_s": time.perf_counter() - t_wall,
            "element_cycles": element_cycles,
            "ns_per_element_cycle": solver_time / max(element_cycles, 1.0) * 1e9,
            **tangential_extras,
            "target": target,
        },
    )
    return ImpactResult(
        time_raw=t_raw,
        force_raw=f_raw,
        interval=interval,
        time=t_grid,
        force=f_grid,
        filter_name=out.force_filter,
        force_filtered=f_filtered,
        energy_time=energy_time,
        energy=energy,
        summary=summary,
        state=state,
        tangential=tangential,
        target_displacement=target_w,
    )
