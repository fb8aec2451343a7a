"""The forecast of what still lands (hailfem/fem/free_flight.py) against rigid-body motion."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import Delaunay

from hailfem.fem.body import FIX_X
from hailfem.fem.free_flight import FlightForecast, arriving_momentum, pieces

RHO = 917.0  # kg/m^3, ice


def _ellipsoid(a: float, b: float, c: float, n: int = 6):
    """Nodes of an ellipsoid (semi-axes a, b, c along x, y, z; m), mirror-symmetric in every
    axis plane so that its axes are principal, Delaunay tets and lumped masses."""
    s = np.linspace(-1.0, 1.0, 2 * n + 1)
    g = np.array(np.meshgrid(s, s, s, indexing="ij")).reshape(3, -1).T
    g = g[np.einsum("ij,ij->i", g, g) <= 1.0 + 1e-12]
    x = g * np.array([a, b, c])
    tets = Delaunay(x).simplices
    e = x[tets]
    vol = (
        np.abs(
            np.einsum("ij,ij->i", e[:, 1] - e[:, 0], np.cross(e[:, 2] - e[:, 0], e[:, 3] - e[:, 0]))
        )
        / 6
    )
    m = np.bincount(tets.ravel(), weights=np.repeat(RHO * vol / 4, 4), minlength=len(x))
    return x, tets, m


def _rigid(x, centre_velocity, spin):
    """Velocities of a rigid motion about the centre of the node set (m/s)."""
    return centre_velocity + np.cross(spin, x - x.mean(axis=0))


def test_pieces_are_joined_through_faces_and_hinge_on_nodes_and_edges():
    conn = np.array(
        [
            [0, 1, 2, 3],
            [1, 2, 3, 4],
            [3, 4, 5, 6],
            [7, 8, 9, 10],
            [10, 11, 12, 13],
            [11, 12, 13, 14],
        ]
    )
    got = sorted(sorted(g.tolist()) for g in pieces(15, conn))
    # 0-1 share a face; 2 shares only the edge 3-4 with 1; 3 shares only the node 10 with 4;
    # 4-5 share a face
    assert got == [[0, 1], [2], [3], [4, 5]]


def test_a_spinning_sphere_that_leaves_lands_nothing():
    """A sphere turning fast as it leaves never brings a node back to the plane; the node
    velocities towards it (the rule the forecast replaced) hold far more than 2 % of m v."""
    r = 6e-3
    x, tets, m = _ellipsoid(r, r, r)
    x[:, 2] += r + 0.2e-3
    v = _rigid(x, np.array([18.0, 0.0, 0.1]), np.array([0.0, 200.0, 0.0]))
    speed = 1.3  # the stone's normal impact speed
    towards = -np.sum(m * np.minimum(v[:, 2], 0.0)) / (m.sum() * speed)
    assert towards > 0.02
    got = arriving_momentum(x, v, m, np.zeros(len(m), int), tets, 0.03, 0.01 * 2 * r)
    assert got == 0.0


def _first_strike(x, v, m, margin, t_max, n=40_000, steady=False):
    """Reference: the first sampled time a node of the rigid motion comes within ``margin``
    of the plane while approaching it, and its normal speed.  The rotation is integrated
    from Euler's equations (``dR/dt = [w] R``, ``w = R I0^-1 R^T L``) to 1e-11; ``steady``
    holds the initial spin instead (wrong for a spin off a principal axis)."""
    from scipy.integrate import solve_ivp
    from scipy.spatial.transform import Rotation

    mass = m.sum()
    xc, vc = (m @ x) / mass, (m @ v) / mass
    r = x - xc
    inertia = np.eye(3) * np.einsum("i,ij,ij->", m, r, r) - np.einsum("i,ij,ik->jk", m, r, r)
    ang_mom = np.einsum("i,ij->j", m, np.cross(r, v - vc))
    inv0 = np.linalg.inv(inertia)
    times = np.linspace(0.0, t_max, n)
    if steady:
        w0 = inv0 @ ang_mom
        rots = Rotation.from_rotvec(times[:, None] * w0).as_matrix()
    else:

        def rate(_, y):
            rot = y.reshape(3, 3)
            w = rot @ inv0 @ rot.T @ ang_mom
            skew = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
            return (skew @ rot).ravel()

        sol = solve_ivp(
            rate,
            (0.0, t_max),
            np.eye(3).ravel(),
            t_eval=times,
            rtol=1e-11,
            atol=1e-12,
            method="DOP853",
        )
        rots = sol.y.T.reshape(-1, 3, 3)
    for t, rot in zip(times, rots, strict=True):
        rr = r @ rot.T
        z = xc[2] + vc[2] * t + rr[:, 2]
        near = z < margin
        if near.any():
            w = rot @ inv0 @ rot.T @ ang_mom
            vn = vc[2] + w[0] * rr[near, 1] - w[1] * rr[near, 0]
            if vn.min() < 0.0:
                return t, vn.min()
    return None


def test_a_long_stone_turning_down_strikes_when_rigid_motion_says():
    """An elongated stone rising slowly while it turns its long axis down strikes again: the
    forecast finds the strike of the rigid motion and counts ``M |v_n|``."""
    a, c = 7e-3, 4.6e-3
    x, tets, m = _ellipsoid(a, 4.6e-3, c)
    x[:, 2] += c + 0.5e-3
    vz, wy = 0.05, 100.0
    v = _rigid(x, np.array([19.0, 0.0, vz]), np.array([0.0, wy, 0.0]))
    margin = 0.01 * 2 * a
    forecast = FlightForecast(margin)
    got = forecast(x, v, m, np.zeros(len(m), int), tets, 0.05)
    ref = _first_strike(x, v, m, margin, 0.02)
    assert ref is not None
    t_ref, vn_ref = ref
    # the forecast samples so that no node moves more than margin / 2 between samples
    assert forecast.last_strike == pytest.approx(t_ref, abs=0.5 * margin / abs(vn_ref))
    assert got == pytest.approx(m.sum() * abs(vn_ref), rel=0.15)
    # beyond the horizon it does not count
    assert forecast(x, v, m, np.zeros(len(m), int), tets, 0.5 * t_ref) == 0.0


def test_a_mirror_model_is_forecast_as_the_whole_stone():
    """A stone cut across its long axis by the mirror plane, rising without a spin but
    bending (its ends move faster than its middle: symmetric, not rigid).  The whole stone
    lands nothing; the half alone would seem to turn its cut face down and strike, so the
    half is reflected before the forecast and lands nothing either."""
    a, c = 7e-3, 4.6e-3
    x, tets, m = _ellipsoid(a, 4.6e-3, c)
    x[:, 2] += c + 0.5e-3
    v = np.zeros_like(x)
    v[:, 1] = 5.0
    v[:, 2] = 0.05 + 1e5 * (x[:, 0] ** 2 - np.average(x[:, 0] ** 2, weights=m))
    margin = 0.01 * 2 * a
    free = np.zeros(len(m), int)
    assert arriving_momentum(x, v, m, free, tets, 0.05, margin) == 0.0
    keep = x[:, 0] >= -1e-12
    on_plane = np.abs(x[:, 0]) < 1e-12
    index = -np.ones(len(x), int)
    index[keep] = np.arange(keep.sum())
    half_tets = index[tets[np.all(keep[tets], axis=1)]]
    m_half = m[keep] * np.where(on_plane[keep], 0.5, 1.0)
    xh, vh = x[keep], v[keep]
    mirror = np.where(on_plane[keep], FIX_X, 0)
    alone = arriving_momentum(xh, vh, m_half, np.zeros(len(xh), int), half_tets, 0.05, margin)
    assert alone > 0.0  # the model the reflection rules out
    assert arriving_momentum(xh, vh, m_half, mirror, half_tets, 0.05, margin) == 0.0


def test_a_loose_node_counts_if_it_lands_within_the_horizon():
    x = np.array([[0.0, 0.0, 1e-3], [0.0, 0.0, 2e-3]])
    v = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
    m = np.array([1e-6, 1e-6])
    none = np.zeros((0, 4), int)
    assert arriving_momentum(x, v, m, np.zeros(2, int), none, 2e-3, 1e-4) == pytest.approx(1e-6)
    assert arriving_momentum(x, v, m, np.zeros(2, int), none, 0.5e-3, 1e-4) == 0.0


def _oblique_run(**settings):
    """The coarse oblique stone of tests/test_oblique.py: its pieces strike the target again
    for a millisecond after the node momentum has fallen below 2 % of m v."""
    import math

    from hailfem.fem.settings import SolverSettings
    from hailfem.stone import simulate_stone, stone_spec

    s = SolverSettings.of(friction=0.1, end_time_factor=6.0, **settings)
    spec = stone_spec(
        0.02,
        0.006,
        math.radians(40),
        20.0,
        10.0,
        tangential_angle=math.radians(60),
        settings=s,
        size_factor=6,
    )
    return simulate_stone(spec).summary


def test_the_forecast_follows_pieces_that_strike_again():
    """Against the same run followed to its time limit: the forecast's end keeps the impulse
    within issue 17's 0.2 %; the node-momentum rule ends before the pieces strike again and
    misses more (the check rules it out)."""
    limit = _oblique_run(quiet_time_factor=1e4)
    forecast = _oblique_run(end_rule="forecast")
    momentum = _oblique_run(end_rule="momentum")
    assert limit.end_reason == "time limit"
    assert forecast.end_reason != "time limit"
    assert abs(forecast.impulse_Ns / limit.impulse_Ns - 1.0) <= 0.002
    assert forecast.simulated_time_ms < 0.9 * limit.simulated_time_ms
    assert abs(momentum.impulse_Ns / limit.impulse_Ns - 1.0) > 0.002


def test_a_tumbling_stone_strikes_when_eulers_equations_say():
    """Three unequal axes and a spin off every principal axis: the spin axis wanders
    (torque-free precession), and the forecast follows it, not the initial spin."""
    a, b, c = 7e-3, 5.5e-3, 4e-3
    x, tets, m = _ellipsoid(a, b, c)
    x[:, 2] += c + 0.5e-3
    v = _rigid(x, np.array([10.0, 0.0, 0.2]), np.array([60.0, 150.0, 90.0]))
    margin = 0.01 * 2 * a
    forecast = FlightForecast(margin)
    got = forecast(x, v, m, np.zeros(len(m), int), tets, 0.05)
    t_ref, vn_ref = _first_strike(x, v, m, margin, 0.03)
    t_steady, _ = _first_strike(x, v, m, margin, 0.03, steady=True)
    tol = 0.5 * margin / abs(vn_ref)
    # the steady spin is a model this test rules out
    assert abs(t_steady - t_ref) > 2 * tol
    assert forecast.last_strike == pytest.approx(t_ref, abs=tol)
    assert got == pytest.approx(m.sum() * abs(vn_ref), rel=0.25)


def test_a_stone_that_leaves_now_is_followed_until_it_turns_down():
    """Within the margin but moving away at first (every node near the plane separates),
    the stone turns its long axis down later: that strike counts."""
    a, c = 7e-3, 4.6e-3
    x, tets, m = _ellipsoid(a, 4.6e-3, c)
    x[:, 2] += c + 0.05e-3
    v = _rigid(x, np.array([19.0, 0.0, 0.4]), np.array([0.0, 300.0, 0.0]))
    margin = 0.01 * 2 * a
    near = x[:, 2] < margin
    assert near.any() and np.all(v[near, 2] > 0.0)
    forecast = FlightForecast(margin)
    got = forecast(x, v, m, np.zeros(len(m), int), tets, 0.05)
    t_ref, vn_ref = _first_strike(x, v, m, margin, 0.05)
    assert t_ref > 1e-3
    assert forecast.last_strike == pytest.approx(t_ref, abs=0.5 * margin / abs(vn_ref))
    assert got > 0.0


@pytest.mark.parametrize(
    "settings, named",
    [({"gravity": 9.81}, "9.81 m/s^2"), ({"contact": "panel"}, "--contact panel")],
)
def test_the_forecast_refuses_a_target_it_does_not_know(settings, named):
    """It flies the pieces without gravity onto the fixed plane z = 0."""
    from hailfem.errors import UsageError
    from hailfem.fem.settings import SolverSettings

    with pytest.raises(UsageError, match=named.replace("^", r"\^")):
        SolverSettings.of(end_rule="forecast", **settings)
    SolverSettings.of(**settings)  # the default rule takes either
