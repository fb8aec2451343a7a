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


def test_pieces_are_the_sets_joined_by_intact_elements():
    conn = np.array([[0, 1, 2, 3], [2, 3, 4, 5], [6, 7, 8, 9]])
    n, labels = pieces(11, conn)
    assert n == 2
    assert len(set(labels[:6])) == 1 and len(set(labels[6:10])) == 1
    assert labels[0] != labels[6] and labels[10] == -1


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


def _first_strike(x, m, zc_speed, spin_y, margin, t_max):
    """Reference: the first time a node of the rigid body turning about y (a principal
    axis: steady spin) comes within ``margin`` of the plane while approaching it."""
    xc = (m @ x) / m.sum()
    r = x - xc
    for t in np.linspace(0.0, t_max, 400_001):
        th = spin_y * t
        rz = -np.sin(th) * r[:, 0] + np.cos(th) * r[:, 2]
        rx = np.cos(th) * r[:, 0] + np.sin(th) * r[:, 2]
        z = xc[2] + zc_speed * t + rz
        near = z < margin
        if near.any():
            vn = zc_speed - spin_y * rx[near]  # (w x r)_z with w = (0, w_y, 0)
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
    ref = _first_strike(x, m, vz, wy, margin, 0.02)
    assert ref is not None
    t_ref, vn_ref = ref
    # the forecast samples so that no node moves more than margin / 2 between samples
    assert forecast.last_strike == pytest.approx(t_ref, abs=0.5 * margin / abs(vn_ref))
    assert got == pytest.approx(m.sum() * abs(vn_ref), rel=0.15)
    # beyond the horizon it does not count
    assert forecast(x, v, m, np.zeros(len(m), int), tets, 0.5 * t_ref) == 0.0


def test_a_mirror_model_forecasts_its_share_of_the_whole():
    """The half of a stone turning about the normal of its mirror plane lands half of what
    the whole stone lands (the half is reflected before the forecast)."""
    a, c = 7e-3, 4.6e-3
    x, tets, m = _ellipsoid(4.6e-3, a, c)  # long axis along y: it turns down about x
    x[:, 2] += c + 0.5e-3
    v = _rigid(x, np.array([0.0, 5.0, 0.05]), np.array([100.0, 0.0, 0.0]))
    margin = 0.01 * 2 * a
    whole = arriving_momentum(x, v, m, np.zeros(len(m), int), tets, 0.05, margin)
    assert whole > 0.0
    keep = x[:, 0] >= -1e-12
    on_plane = np.abs(x[:, 0]) < 1e-12
    index = -np.ones(len(x), int)
    index[keep] = np.arange(keep.sum())
    half_tets = index[tets[np.all(keep[tets], axis=1)]]
    m_half = m[keep] * np.where(on_plane[keep], 0.5, 1.0)
    fix = np.where(on_plane[keep], FIX_X, 0)
    v_half = v[keep].copy()
    v_half[on_plane[keep], 0] = 0.0
    half = arriving_momentum(x[keep], v_half, m_half, fix, half_tets, 0.05, margin)
    assert half == pytest.approx(0.5 * whole, rel=0.02)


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
