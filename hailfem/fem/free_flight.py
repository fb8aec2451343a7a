"""What still reaches the target: the stone's pieces in free flight, predicted as rigid bodies.

Once no force acts, each piece of intact ice (intact elements joined through shared faces:
a piece joined to another by a node or an edge only hinges on it) flies as a rigid body:
its centre moves at constant velocity and it turns with constant angular momentum
(torque-free, Euler's equations).  Whether it strikes the plane again is
a question of geometry, not of the momentum its nodes have now: a stone that spins as it
leaves moves half its nodes towards the plane without ever returning, and a stone that
rebounds slowly can turn its long axis down and strike again.  Nodes joined by no intact
element (crushed ice that carries no tension, eroded particles) fly straight.

:func:`arriving_momentum` sums what will still land: ``M |v_n|`` of each piece at its
first predicted strike (``v_n`` the fastest approach among its nodes within the margin
there) and ``m |v_z|`` of each loose node that lands within the horizon.  The target is
the fixed plane z = 0 without gravity (the settings refuse the forecast otherwise).  A
mirror model is completed by reflection before the prediction, so a piece cut by a mirror
plane turns as the whole piece does.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from hailfem.fem.body import FIX_X, FIX_Y

__all__ = ["FlightForecast", "arriving_momentum", "pieces"]


def pieces(n_nodes: int, intact_conn: np.ndarray) -> list[np.ndarray]:
    """The pieces of intact ice: sets of intact elements joined through shared faces.

    ``intact_conn`` (E, 4): the intact elements' nodes.  Returns one array of element
    indices (rows of ``intact_conn``) per piece.  Elements that share only a node or an edge
    hinge on it (a joint without bending stiffness): they are different pieces, and their
    shared nodes belong to both.
    """
    n_el = len(intact_conn)
    if n_el == 0:
        return []
    faces = np.sort(intact_conn[:, _FACES].reshape(-1, 3), axis=1).astype(np.int64)
    key = (faces[:, 0] * n_nodes + faces[:, 1]) * n_nodes + faces[:, 2]
    owner = np.repeat(np.arange(n_el), 4)
    order = np.argsort(key, kind="stable")
    twin = np.nonzero(key[order][1:] == key[order][:-1])[0]
    a, b = owner[order][twin], owner[order][twin + 1]
    graph = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), (n_el, n_el))
    n, label = connected_components(graph, directed=False)
    by_label = np.argsort(label, kind="stable")
    return np.split(by_label, np.searchsorted(label[by_label], np.arange(1, n)))


# the four faces of a tet, as columns of its connectivity
_FACES = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])


def _mirrored(x: np.ndarray, v: np.ndarray, m: np.ndarray, mirrors: int):
    """The whole body from a mirror model: copies reflected in x = 0 and/or y = 0."""
    xs, vs, ms = [x], [v], [m]
    for flag, axis in ((FIX_X, 0), (FIX_Y, 1)):
        if mirrors & flag:
            for i in range(len(xs)):
                xr, vr = xs[i].copy(), vs[i].copy()
                xr[:, axis] *= -1.0
                vr[:, axis] *= -1.0
                xs.append(xr)
                vs.append(vr)
                ms.append(ms[i])
    return np.concatenate(xs), np.concatenate(vs), np.concatenate(ms)


def _rotation(w: np.ndarray) -> np.ndarray:
    """Rotation matrix of rotation vector ``w`` (rad), Rodrigues' formula."""
    angle = float(np.linalg.norm(w))
    if angle < 1e-300:
        return np.eye(3)
    k = w / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx @ kx


# a sample turns the piece by at most this (rad), so that the spin, held over the step, stays
# close to the torque-free motion of an asymmetric piece; and a forecast gives up (counting a
# strike: the run goes on) after this many samples
_MAX_TURN = 0.05
_MAX_SAMPLES = 100_000


def _strike(x, v, m, margin: float, horizon: float):
    """First strike of one rigid piece within ``horizon`` (s): ``(t, v_n)`` or ``None``.

    The piece is clear for good once its centre is higher than its farthest node is from
    the centre plus ``margin``.  Before that it is followed at sampled times: a step ends
    before the lowest node could close its gap to the margin, and within the margin no node
    moves more than ``margin / 2`` towards the plane between samples.  A strike is a node
    within the margin moving towards the plane; ``v_n`` is the most negative normal speed of
    those nodes at that sample (an unresolvable motion counts as a strike at ``-inf``).
    """
    mass = m.sum()
    xc = (m @ x) / mass
    vc = (m @ v) / mass
    r = x - xc
    inertia = np.eye(3) * np.einsum("i,ij,ij->", m, r, r) - np.einsum("i,ij,ik->jk", m, r, r)
    ang_mom = np.einsum("i,ij->j", m, np.cross(r, v - vc))
    try:
        inv_inertia = np.linalg.inv(inertia)
    except np.linalg.LinAlgError:
        inv_inertia = np.linalg.pinv(inertia)
    reach = float(np.sqrt(np.max(np.einsum("ij,ij->i", r, r))))
    if vc[2] > 0.0:
        horizon = min(horizon, (reach + margin - xc[2]) / vc[2])
    if horizon <= 0.0:
        return None
    rot = np.eye(3)
    t = 0.0
    for _ in range(_MAX_SAMPLES):
        w = rot @ inv_inertia @ rot.T @ ang_mom
        rr = r @ rot.T
        z = xc[2] + vc[2] * t + rr[:, 2]
        z_low = float(z.min())
        if not np.isfinite(z_low) or not np.all(np.isfinite(w)):
            return t, -np.inf
        near = z < margin
        if near.any():
            # (w x r)_z of the nodes near the plane: a strike only where they approach it
            v_n = vc[2] + w[0] * rr[near, 1] - w[1] * rr[near, 0]
            if v_n.min() < 0.0:
                return t, float(v_n.min())
        if t >= horizon:
            return None
        spin = float(np.linalg.norm(w))
        speed = abs(vc[2]) + spin * reach
        # no node can reach the plane before its lowest one has closed its gap
        dt = max(0.5 * margin, z_low - margin) / max(speed, 1e-300)
        dt = min(dt, _MAX_TURN / max(spin, 1e-300), horizon - t)
        rot = _rotation(w * dt) @ rot
        t += dt
    return t, -speed


class FlightForecast:
    """The momentum that will still land on the plane, from the state of a quiet run.

    ``margin`` (m): a piece whose lowest node comes within it of the plane counts as a
    strike (the pieces' elastic vibration is far below it).
    """

    def __init__(self, margin: float):
        self.margin = float(margin)
        self.last_strike: float | None = None  # time from now of the earliest strike (s)

    def __call__(self, x, v, m, fix, intact_conn, horizon: float) -> float:
        return arriving_momentum(x, v, m, fix, intact_conn, horizon, self.margin, self)


def arriving_momentum(
    x: np.ndarray,
    v: np.ndarray,
    m: np.ndarray,
    fix: np.ndarray,
    intact_conn: np.ndarray,
    horizon: float,
    margin: float,
    forecast: FlightForecast | None = None,
) -> float:
    """Momentum (N s, of the model: a mirror model's share) that still lands within
    ``horizon`` (s).

    ``x``, ``v`` (N, 3) m, m/s; ``m`` (N,) kg; ``fix`` (N,) the nodes' fixed directions
    (a mirror model's plane nodes: :data:`FIX_X`, :data:`FIX_Y`); ``intact_conn`` (E, 4) the
    intact elements.  A piece is reflected in the mirror planes it lies on.
    """
    groups = pieces(len(m), intact_conn)
    node_sets = [np.unique(intact_conn[g]) for g in groups]
    # a node shared by pieces (a hinge) counts a share of its mass in each
    owners = np.zeros(len(m))
    for nodes in node_sets:
        owners[nodes] += 1.0
    above = x[:, 2] > 0.0
    # a loose node lands when it has crossed its height, if that is within the horizon
    falling = (owners == 0.0) & above & (v[:, 2] < 0.0)
    falling[falling] = x[falling, 2] <= -v[falling, 2] * horizon
    total = float(np.sum(m[falling] * -v[falling, 2]))
    earliest = None
    for g, nodes in zip(groups, node_sets, strict=True):
        # reflected in a mirror plane the piece has a face on (three nodes of one element)
        mirrors = 0
        for flag in (FIX_X, FIX_Y):
            if np.any(np.sum((fix[intact_conn[g]] & flag) != 0, axis=1) >= 3):
                mirrors |= flag
        hit = _strike(*_mirrored(x[nodes], v[nodes], m[nodes], mirrors), margin, horizon)
        if hit is not None:
            t_hit, v_n = hit
            total += float(np.sum(m[nodes] / owners[nodes])) * max(-v_n, 0.0)
            earliest = t_hit if earliest is None else min(earliest, t_hit)
    if forecast is not None:
        forecast.last_strike = earliest
    return total
