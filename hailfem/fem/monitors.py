"""Hooks on the time loop: checks, termination, progress and writers run between calls.

Each monitor gets the :class:`Run` once per output interval (``check``) and may end
the run (return a reason string) or stop it with a :class:`SimulationError`.  The
loop itself has no ``if`` for any of them.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from hailfem.errors import SimulationError
from hailfem.fem import layout as L
from hailfem.fem.body import Body
from hailfem.fem.free_flight import FlightForecast
from hailfem.fem.settings import SolverSettings
from hailfem.fem.state import SolverState
from hailfem.mesh.quality import tet_min_altitudes

__all__ = [
    "Run",
    "Monitor",
    "EnergyBalance",
    "EndWhenDone",
    "ProgressBar",
    "balance_error",
    "worst_element",
]


@dataclass
class Run:
    """What monitors see: the state and the histories collected so far."""

    state: SolverState
    body: Body
    settings: SolverSettings
    time_scale: float  # g1 / v0 (s): the stone's crossing time
    t_end: float
    speed: float  # normal impact speed (m/s)
    force_chunks: list = field(default_factory=list)  # (t, F) arrays per call
    tangential_chunks: list = field(default_factory=list)  # (steps, 2) friction force per call
    target_chunks: list = field(default_factory=list)  # (steps,) target displacement per call
    energy_rows: list = field(default_factory=list)  # (t, energies) per output
    last_force: float = 0.0  # largest |F| over the last interval (N)
    first_contact: float | None = None


def balance_error(energy: np.ndarray) -> float:
    """Ledger residual (KE + elastic + dissipated + contact + eroded - W - E0) relative to the
    largest energy in play (the initial energy, or the external work for a body at rest)."""
    total = energy[L.E_KINETIC : L.E_ERODED + 1].sum() - energy[L.E_EXTERNAL]
    scale = max(
        energy[L.E_INITIAL],
        abs(energy[L.E_EXTERNAL]),
        float(np.abs(energy[L.E_KINETIC : L.E_ERODED + 1]).max()),
        1e-300,
    )
    return float((total - energy[L.E_INITIAL]) / scale)


def worst_element(run: Run) -> str:
    """The live element with the smallest altitude, as text for error messages."""
    st = run.state
    live = st.active[: st.n_active]
    if live.size == 0:
        return "no live elements"
    alt = tet_min_altitudes(st.x, st.conn[live])
    k = int(np.argmin(alt))
    e = int(live[k])
    c = st.x[st.conn[e]].mean(axis=0) * 1e3
    return (
        f"worst element {e} (altitude {alt[k] * 1e3:.3g} mm, centre "
        f"({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f}) mm)"
    )


class Monitor:
    """Base hook; override what you need."""

    def start(self, run: Run) -> None:  # noqa: B027 - optional hook
        pass

    def check(self, run: Run) -> str | None:
        return None

    def finish(self, run: Run) -> None:  # noqa: B027 - optional hook
        pass


class EnergyBalance(Monitor):
    """Stop when the energy ledger no longer balances within ``limit``."""

    def __init__(self, limit: float):
        self.limit = limit
        self.worst = 0.0

    def check(self, run: Run) -> str | None:
        err = balance_error(run.state.energy)
        self.worst = max(self.worst, abs(err))
        if abs(err) > self.limit:
            st = run.state
            raise SimulationError(
                f"energy balance error {err:+.1%} exceeds {self.limit:.0%} at step "
                f"{int(st.clock[L.STEP])}, t = {st.time * 1e3:.4f} ms; {worst_element(run)}"
            )
        return None


class EndWhenDone(Monitor):
    """End once the force has been zero for a while and the load is done.

    ``rule`` says when the load is done:

    * ``"momentum"`` (the default): the downward momentum of all nodes above the plane is
      below 2 % of the stone's initial momentum (vibrations of a stone that rebounds, or
      a few drifting particles, do not hold a finished run);
    * ``"forecast"``: what will still land before the time limit, predicted from the state
      (:func:`hailfem.fem.free_flight.arriving_momentum`: pieces of intact ice fly as rigid
      bodies, turning as they go, loose nodes fly straight), is below ``arriving`` times
      the stone's ``m v``.  Node momentum says nothing about that: a stone that spins as
      it leaves moves half its nodes towards the plane and never returns, and a cracked
      one turns a piece down onto the plane again while most nodes move away
      (``validation/end_of_load``).  A forecast that sees a strike coming is not repeated
      before that strike is due (nor within the quiet time).

    A hard limit ``t_end`` applies regardless.
    """

    def __init__(self, quiet_time: float, rule: str = "momentum", arriving: float = 1e-3):
        self.quiet_time = quiet_time
        self.rule = rule
        self.arriving = arriving
        self.zero_since: float | None = None
        self.next_forecast = -np.inf
        self.forecast: FlightForecast | None = None

    def start(self, run: Run) -> None:
        # a strike is a piece passing within 1 % of the stone's size of the plane: far
        # above the pieces' elastic vibration (micrometres), and conservative
        extent = float(np.max(np.ptp(run.body.points, axis=0)))
        self.forecast = FlightForecast(0.01 * extent)

    def check(self, run: Run) -> str | None:
        st = run.state
        t = st.time
        if t >= run.t_end:
            return "time limit"
        if run.first_contact is None:
            return None
        # negligible next to the mean impact force m v0 / (g1 / v0); above resting weight
        tol = 1e-3 * run.body.full_mass * run.speed / run.time_scale
        if abs(run.last_force) > tol:
            self.zero_since = None
            return None
        if self.zero_since is None:
            self.zero_since = t
        if t - self.zero_since < self.quiet_time:
            return None
        if self.rule == "forecast":
            return self._forecast_done(run)
        # what still falls: downward momentum of everything above the plane
        above = st.x[:, 2] > 0.0
        falling = float(np.sum(st.m[above] * np.minimum(st.v[above, 2], 0.0)))
        if falling < -0.02 * float(st.m.sum()) * run.speed:
            return None
        return "force zero and nothing moving towards the plane"

    def _forecast_done(self, run: Run) -> str | None:
        st = run.state
        t = st.time
        if t < self.next_forecast:
            return None
        nd, el = st.nodes, st.elements
        x = nd.x.copy()
        asleep = nd.sleep_t >= 0.0  # free particles the loop no longer steps
        x[asleep] += (t - nd.sleep_t[asleep])[:, None] * nd.v[asleep]
        live = el.active[: st.n_active]
        intact = live[el.status[live] == L.ACTIVE]
        arriving = self.forecast(x, nd.v, nd.m, nd.fix, el.conn[intact], run.t_end - t)
        if arriving < self.arriving * float(nd.m.sum()) * run.speed:
            return "force zero and nothing more lands on the plane"
        self.next_forecast = t + max(self.forecast.last_strike or 0.0, self.quiet_time)
        return None


class ProgressBar(Monitor):
    """A tqdm bar over simulated time (ETA from the wall clock)."""

    def __init__(self, label: str = "stone", enabled: bool | None = None):
        self.label = label
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None

    def start(self, run: Run) -> None:
        if self.enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=round(run.t_end * 1e6, 1),
                unit="us",
                desc=self.label,
                leave=False,
                dynamic_ncols=True,
            )

    def check(self, run: Run) -> str | None:
        if self.bar is not None:
            self.bar.n = round(min(run.state.time, run.t_end) * 1e6, 1)
            self.bar.set_postfix(
                steps=int(run.state.clock[L.STEP]), live=run.state.n_active, refresh=False
            )
            self.bar.refresh()
        return None

    def finish(self, run: Run) -> None:
        if self.bar is not None:
            self.bar.close()
