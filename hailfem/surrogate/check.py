"""Check a trained surrogate against FE on stones it was not trained on.

Held-out stones are drawn from fresh fields (another seed) of the same storm; those
inside the surrogate's box are run with FE and predicted, those outside are counted and
refused (a surrogate never extrapolates).  Both components: the peak of the normal force
and, for a surrogate of stones sliding with friction, the friction impulse (its error
``|J_pred - J_FE| / |J_FE|``, the vector in the impact frame).

The floor: held out against single FE runs, no surrogate can be closer than those runs are
to the same stone on another mesh of it (``validation/mesh_scatter``: about 20 % at k = 6
on real-storm stones).  The first ``remesh`` held-out stones therefore also run on a second
mesh (:func:`remeshed`: another mesh for certain, by :func:`mesh_fingerprint`); the scatter of one
run is estimated from the pairs, ``RMS |F_a - F_b| / (sqrt 2 mean)`` (with 10 pairs itself
uncertain by about a quarter), and reported beside the held-out error with the part of that
error it does not explain, ``sqrt(max(rms^2 - scatter^2, 0))``.  Held out by ``largest``
predicted peak, the stones are those the surrogate overestimates more often than not: that
selection is part of their error.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hailfem.field.model import Field
from hailfem.integrity import DamagedEntry, arrays_digest, discard, load_npz
from hailfem.run.field_run import run_stones
from hailfem.run.specs import field_stone_specs
from hailfem.run.store import ResultStore
from hailfem.stone.spec import StoneModel
from hailfem.surrogate.features import features_of
from hailfem.surrogate.model import Surrogate

__all__ = [
    "SurrogateCheck",
    "check_surrogate",
    "load_surrogate",
    "mesh_fingerprint",
    "remeshed",
    "REMESH_DS",
]

# the second mesh of a stone: size factor k (1 + d) for the first d that gives gmsh another
# mesh (a few tenths of a percent can give the very same one).  2 % of element size moves the
# peak by about 0.5 % if it follows the default's slope on the Tippmann ball (k = 20 -> 30:
# -11.7 %, validation/tippmann2013), against one run's 19 % scatter on the real storm at k = 6
REMESH_DS = (0.02, -0.02, 0.04)


def load_surrogate(model: StoneModel, store: ResultStore) -> Surrogate | None:
    """The cached training table of ``model`` (None if no study trained one, or if it is
    damaged: then it is reported once and removed, and the next study trains it again)."""
    from hailfem.surrogate.study import surrogate_path

    path = surrogate_path(model, store)
    try:
        arrays = load_npz(path)
        return Surrogate.from_arrays(arrays)
    except FileNotFoundError:
        return None
    except (DamagedEntry, KeyError, IndexError, TypeError, ValueError) as e:
        discard(
            path,
            "surrogate table",
            f"{e}; run the study with --surrogate again",
        )
        return None


@dataclass(frozen=True)
class SurrogateCheck:
    """Predicted against FE peaks (N) of held-out stones, shape ``(n,)`` each; for a
    surrogate with friction their friction impulses (N s, impact frame), ``(n, 2)``."""

    fe_peak_N: np.ndarray
    predicted_peak_N: np.ndarray
    outside: int
    trained_on: int
    fe_tangential_Ns: np.ndarray | None = None
    predicted_tangential_Ns: np.ndarray | None = None
    remeshed_peak_N: np.ndarray | None = None  # (r,) stones run again on another mesh
    selection: str = "random"  # or "largest predicted peaks"
    remeshed_of: np.ndarray | None = None  # (r,) which held-out stone each of those is
    keys: tuple[str, ...] = ()  # the held-out stones' cache keys
    pool: int = 0  # held-out candidates inside the box, the stones were drawn from

    @property
    def mesh_scatter(self) -> float | None:
        """One FE run's scatter over meshes of the same stone (fraction of its peak), from
        the remeshed pairs; None without any."""
        if self.remeshed_peak_N is None or not len(self.remeshed_peak_N):
            return None
        a, b = self.fe_peak_N[self.remeshed_of], self.remeshed_peak_N
        d = np.abs(a - b) / (np.sqrt(2.0) * 0.5 * (a + b))
        return float(np.sqrt(np.mean(d**2)))

    @property
    def errors(self) -> np.ndarray:
        return self.predicted_peak_N / self.fe_peak_N - 1.0

    @property
    def tangential_errors(self) -> np.ndarray | None:
        """``|J_pred - J_FE| / |J_FE|`` per held-out stone (None without friction)."""
        if self.fe_tangential_Ns is None:
            return None
        d = np.linalg.norm(self.predicted_tangential_Ns - self.fe_tangential_Ns, axis=1)
        return d / np.maximum(np.linalg.norm(self.fe_tangential_Ns, axis=1), 1e-300)

    def to_dict(self) -> dict:
        e = self.errors
        d = {
            "held_out_stones": int(e.size),
            "selection": self.selection,
            "candidates_inside_the_box": self.pool,
            "held_out_keys": list(self.keys),
            "outside_the_box_refused": self.outside,
            "trained_on": self.trained_on,
            "rms_peak_error": float(np.sqrt(np.mean(e**2))) if e.size else None,
            "max_peak_error": float(np.max(np.abs(e))) if e.size else None,
            "fe_peak_kN": (self.fe_peak_N * 1e-3).tolist(),
            "predicted_peak_kN": (self.predicted_peak_N * 1e-3).tolist(),
        }
        scatter = self.mesh_scatter
        if scatter is not None:
            rms = d["rms_peak_error"]
            d.update(
                {
                    "fe_mesh_scatter": scatter,
                    "fe_mesh_scatter_stones": int(len(self.remeshed_peak_N)),
                    "fe_mesh_scatter_definition": "one FE run's scatter over meshes of the "
                    f"same stone: RMS |F_a - F_b| / (sqrt 2 mean) of held-out stones run "
                    f"again on another mesh (size factor k (1 + d), the first d of "
                    f"{REMESH_DS} that changes the mesh)",
                    "rms_peak_error_beyond_mesh_scatter": float(
                        np.sqrt(max(rms**2 - scatter**2, 0.0))
                    ),
                    "remeshed_peak_kN": (self.remeshed_peak_N * 1e-3).tolist(),
                    "remeshed_of": self.remeshed_of.tolist(),
                }
            )
        et = self.tangential_errors
        if et is not None:
            d.update(
                {
                    "rms_tangential_impulse_error": float(np.sqrt(np.mean(et**2)))
                    if et.size
                    else None,
                    "max_tangential_impulse_error": float(np.max(et)) if et.size else None,
                    "tangential_error_definition": "|J_pred - J_FE| / |J_FE| of the friction "
                    "impulse vector",
                    "fe_tangential_impulse_Ns": self.fe_tangential_Ns.tolist(),
                    "predicted_tangential_impulse_Ns": self.predicted_tangential_Ns.tolist(),
                }
            )
        return d


def check_surrogate(
    sur: Surrogate,
    fields: Sequence[Field],
    model: StoneModel,
    executor,
    store: ResultStore,
    n_stones: int,
    seed: int = 0,
    remesh: int = 0,
    largest: bool = False,
) -> SurrogateCheck:
    """FE and predicted peaks of up to ``n_stones`` distinct held-out stones of ``fields``
    (drawn at random, or ``largest``: those with the largest predicted peaks, the tail
    that sets design loads); the first ``remesh`` of them also on a second mesh (the FE's
    own scatter)."""
    specs = {}
    for f in fields:
        for sp in field_stone_specs(f, model):
            if sp.key() not in sur.keys:
                specs.setdefault(sp.key(), sp)
    cand = list(specs.values())
    x = features_of(*_params(cand).T) if cand else np.zeros((0, 6))
    inside = ~sur.box.outside(x) if cand else np.zeros(0, dtype=bool)
    pool = [c for c, ok in zip(cand, inside, strict=True) if ok]
    if largest and pool:
        peaks = np.array([p.peak_N for p in sur.pulses(*_params(pool).T)])
        order = np.argsort(-peaks, kind="stable")
    else:
        order = np.random.default_rng(seed).permutation(len(pool))
    pick = [pool[i] for i in order[:n_stones]]
    empty = np.zeros((0, 2)) if sur.tangential else None
    if not pick:
        return SurrogateCheck(np.zeros(0), np.zeros(0), int((~inside).sum()), sur.n, empty, empty)
    pairs = [(i, remeshed(s)) for i, s in enumerate(pick[:remesh])]
    pairs = [(i, s) for i, s in pairs if s is not None]
    again = [s for _, s in pairs]
    records, _ = run_stones(
        pick + again, executor, store, progress=None, label="held-out FE stones"
    )
    name = model.settings.output.force_filter
    fe = np.array([records[s.key()].peak(name) for s in pick])
    fe_again = np.array([records[s.key()].peak(name) for s in again]) if again else None
    of = np.array([i for i, _ in pairs], dtype=int) if again else None
    pulses = sur.pulses(*_params(pick).T)
    pred = np.array([p.peak_N for p in pulses])
    fe_t = pred_t = None
    if sur.tangential:
        fe_t = np.array(
            [records[s.key()].tangential.sum(axis=0) * records[s.key()].interval for s in pick]
        )
        pred_t = np.array([p.tangential_Ns for p in pulses], dtype=float)
    selection = "largest predicted peaks" if largest else "random"
    return SurrogateCheck(
        fe,
        pred,
        int((~inside).sum()),
        sur.n,
        fe_t,
        pred_t,
        fe_again,
        selection,
        of,
        tuple(s.key() for s in pick),
        len(pool),
    )


def mesh_fingerprint(mesh) -> str:
    """A digest (16 hex) of a :class:`hailfem.mesh.StoneMesh`'s connectivity and node count.

    Size factors a little apart can give gmsh the very same mesh, its nodes equal only to
    1e-11, which no rounding of the coordinates reliably merges.  Two meshes that shared
    their tets but not their nodes would count as one: the safe side for a scatter.  Kept
    out of ``hailfem/mesh``, whose sources key the result store; it changes no mesh and no
    result."""
    return arrays_digest(
        {"tets": mesh.tets.astype(np.int64), "n_nodes": np.array(len(mesh.points))}
    )[:16]


def remeshed(spec):
    """``spec`` on another mesh of the same stone: size factor k (1 + d) for the first d of
    :data:`REMESH_DS` inside the allowed range whose mesh differs; None if none does."""
    from dataclasses import replace

    from hailfem.mesh import mesh_stone

    mesh = spec.model.mesh
    own = mesh_fingerprint(mesh_stone(spec.mesh_spec()))
    for d in REMESH_DS:
        k = mesh.size_factor * (1 + d)
        if not 4.0 <= k <= 200.0:
            continue
        other = replace(spec, model=replace(spec.model, mesh=replace(mesh, size_factor=k)))
        if mesh_fingerprint(mesh_stone(other.mesh_spec())) != own:
            return other
    return None


def _params(specs) -> np.ndarray:
    """``(N, 6)``: g1, g2, tilt, speed and the tangential speed and angle the runs use."""
    return np.array(
        [
            (
                s.g1,
                s.g2,
                s.tilt,
                s.speed,
                s.tangential_speed if s.uses_tangential else 0.0,
                s.effective_tangential_angle,
            )
            for s in specs
        ],
        dtype=float,
    ).reshape(-1, 6)
