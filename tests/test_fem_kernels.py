"""Element kernels: gradients against scikit-fem, objectivity, rate table, return map."""

import numpy as np
import pytest
from numba import njit

from hailfem.fem import Material, SolverSettings, build_state, make_body, yield_ratio
from hailfem.fem.forces import internal_forces
from hailfem.fem.models.von_mises import (
    VonMisesRecord,
    deviatoric_stress,
    radial_return,
    table_ratio,
)
from hailfem.fem.tet import cayley_rotate, tet_gradients
from hailfem.mesh.shapes import box_mesh


@njit
def _grads(p, t):
    out = np.empty((t.shape[0], 4, 3))
    det = np.empty(t.shape[0])
    for e in range(t.shape[0]):
        a, b, c, d = t[e]
        det[e], g = tet_gradients(
            p[a, 0],
            p[a, 1],
            p[a, 2],
            p[b, 0],
            p[b, 1],
            p[b, 2],
            p[c, 0],
            p[c, 1],
            p[c, 2],
            p[d, 0],
            p[d, 1],
            p[d, 2],
        )
        for k in range(4):
            for j in range(3):
                out[e, k, j] = g[3 * k + j]
    return det, out


def test_gradients_and_volumes_match_scikit_fem(rng):
    from skfem import Basis, ElementTetP1, MeshTet

    p, t = box_mesh(1.0, 2.0, 0.5, 2, 3, 2)
    p = p + 0.05 * rng.standard_normal(p.shape)  # distorted, still valid
    mesh = MeshTet(p.T, t.T)
    basis = Basis(mesh, ElementTetP1(), intorder=1)
    det, g = _grads(np.ascontiguousarray(p), np.ascontiguousarray(t.astype(np.int32)))
    np.testing.assert_allclose(np.abs(det) / 6, basis.dx[:, 0], rtol=1e-12)
    for k in range(4):
        np.testing.assert_allclose(
            g[:, k, :], basis.basis[k][0].grad[:, :, 0].T, rtol=1e-9, atol=1e-12
        )


@njit
def _rotate(s, w):
    return cayley_rotate(s[0], s[1], s[2], s[3], s[4], s[5], w[0], w[1], w[2])


def _sym(v):
    return np.array([[v[0], v[3], v[5]], [v[3], v[1], v[4]], [v[5], v[4], v[2]]])


def test_cayley_rotation_is_orthogonal_and_objective(rng):
    s = rng.standard_normal(6)
    w = 0.3 * rng.standard_normal(3)
    r = np.array(_rotate(s, w))
    a = 0.5 * w
    big_a = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    q = np.linalg.solve(np.eye(3) - big_a, np.eye(3) + big_a)
    np.testing.assert_allclose(q @ q.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(_sym(r), q @ _sym(s) @ q.T, atol=1e-13)
    np.testing.assert_allclose(np.linalg.eigvalsh(_sym(r)), np.linalg.eigvalsh(_sym(s)), atol=1e-12)


@njit
def _ratio(rates, lr, q):
    return np.array([table_ratio(r, lr, q) for r in rates])


def test_rate_table_interpolates_in_log10_and_clamps():
    ice = Material.preset()
    lr, q = ice.table_arrays()
    rates = np.array([1e-3, 0.1, 0.3, 1.0, 7.0, 2e2, 1e6, 1e9])
    got = _ratio(rates, lr, q)
    np.testing.assert_allclose(got, np.interp(np.log10(rates), lr, q), rtol=1e-14)
    np.testing.assert_allclose(got, yield_ratio(ice, rates), rtol=1e-14)
    assert got[0] == q[0] and got[-1] == q[-1]  # clamped
    # halfway in log10 between two table rates is the mean of their ratios
    mid = np.sqrt(ice.rate_table_strain_rate[2] * ice.rate_table_strain_rate[3])
    assert _ratio(np.array([mid]), lr, q)[0] == pytest.approx(0.5 * (q[2] + q[3]), rel=1e-14)


@njit
def _ret(s, y, g, h):
    return radial_return(s[0], s[1], s[2], s[3], s[4], s[5], y, g, h)


@pytest.mark.parametrize("hardening", [0.0, 1e8])
def test_radial_return_lands_on_yield_surface(rng, hardening):
    g, y = 3.5e9, 5e6
    s = rng.standard_normal(6)
    s[:3] -= s[:3].mean()
    s *= 3 * y / np.sqrt(1.5 * (np.sum(s[:3] ** 2) + 2 * np.sum(s[3:] ** 2)))
    out = _ret(s, y, g, hardening)
    new, deps, y_new = np.array(out[:6]), out[6], out[7]
    seq = np.sqrt(1.5 * (np.sum(new[:3] ** 2) + 2 * np.sum(new[3:] ** 2)))
    assert seq == pytest.approx(y_new, rel=1e-12)
    assert deps == pytest.approx((3 * y - y) / (3 * g + hardening), rel=1e-12)
    assert y_new == pytest.approx(y + hardening * deps)
    np.testing.assert_allclose(new / np.linalg.norm(new), s / np.linalg.norm(s), atol=1e-12)
    elastic = _ret(s * 0.2, y, g, hardening)
    assert elastic[6] == 0.0 and np.allclose(elastic[:6], s * 0.2)


@njit
def _stage(rec, s, d, rate, dt):
    return deviatoric_stress(
        rec, 0, s[0], s[1], s[2], s[3], s[4], s[5], d[0], d[1], d[2], d[3], d[4], d[5], rate, dt
    )


@njit
def _full_path(rec, s, d, rate, dt):
    k2 = 2.0 * rec.shear * dt
    t = s + k2 * d
    y = rec.yield0 * table_ratio(rate, rec.log_rates, rec.ratios) + rec.hardening * rec.eps_p[0]
    return radial_return(t[0], t[1], t[2], t[3], t[4], t[5], y, rec.shear, rec.hardening)


@pytest.mark.parametrize("hardening", [0.0, 1e8, -1e7])
def test_yield_floor_shortcut_equals_the_full_return(rng, hardening):
    """The stage skips the rate table below the yield at the table's smallest ratio: its
    stress and plastic strain equal those of the full path (table, then return) exactly,
    on both sides of that floor and at every rate of the table."""
    ice = Material.preset()
    lr, q = ice.table_arrays()
    y0 = ice.yield_stress
    for trial in range(400):
        rec = VonMisesRecord(
            ice.shear_modulus,
            y0,
            hardening,
            lr,
            q,
            np.array([rng.uniform(0, 0.05)]),
            y0 * q.min(),
        )
        s = rng.standard_normal(6)
        s[:3] -= s[:3].mean()
        # trial stresses from a tenth to three times the floor
        s *= (
            rng.uniform(0.1, 3.0)
            * y0
            * q.min()
            / np.sqrt(1.5 * (s[:3] @ s[:3] + 2 * s[3:] @ s[3:]))
        )
        d = np.zeros(6)
        rate = 10.0 ** rng.uniform(lr[0] - 1, lr[-1] + 1)
        want = _full_path(rec, s, d, rate, 1e-8)
        eps_before = rec.eps_p[0]
        got = _stage(rec, s, d, rate, 1e-8)  # updates the plastic strain
        assert got[:7] == want[:7], trial
        assert rec.eps_p[0] == eps_before + want[6]


def _block_state(material, settings=None):
    p, t = box_mesh(0.01, 0.01, 0.01, 2, 2, 2)
    body = make_body(p + [0, 0, 0.02], t, material.density)
    return body, build_state(body, material, settings or SolverSettings.of(), np.zeros(3))


def _forces(st, x, v, dt):
    nodes = st.nodes._replace(x=x, v=v, f=np.zeros_like(x))
    out = internal_forces(nodes, st.elements, st.solid, st.control, st.physics, dt, True)
    return nodes.f, out


def _rotation(axis, angle):
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@pytest.mark.parametrize("volumetric", ["nodal", "element"])
def test_rigid_motion_makes_no_internal_force(volumetric):
    """Translation plus a 90 degree rotation in 200 steps: no stress, no force."""
    mat = Material.preset().elastic()
    body, st = _block_state(mat, SolverSettings.of(volumetric=volumetric))
    x0 = body.points.copy()
    centre = x0.mean(axis=0)
    dt, n = 1e-7, 200
    x_prev = x0.copy()
    scale = mat.youngs_modulus * 1e-4 * 0.01**2  # force of a 1e-4 strain on a face
    for i in range(1, n + 1):
        r = _rotation(np.array([1.0, 2.0, 0.5]), np.pi / 2 * i / n)
        x = (x0 - centre) @ r.T + centre + np.array([1e-3, -2e-3, 5e-4]) * i / n
        v = (x - x_prev) / dt
        f, out = _forces(st, x, v, dt)
        x_prev = x
        assert np.abs(f).max() < 1e-9 * scale
    # round-off only: stresses below 1e-14 of the modulus
    assert np.abs(st.s).max() < 1e-14 * mat.youngs_modulus
    assert np.abs(st.sm).max() < 1e-14 * mat.youngs_modulus


def test_prestress_rotates_with_the_body():
    """A stress carried through a rigid rotation keeps its invariants (objectivity)."""
    mat = Material.preset().elastic()
    body, st = _block_state(mat)
    st.s[:] = np.array([2e6, -1e6, -1e6, 5e5, 0.0, 3e5])
    before = np.linalg.eigvalsh(_sym(st.s[0]))
    x0 = body.points.copy()
    c = x0.mean(axis=0)
    dt, n, x_prev = 1e-7, 100, x0.copy()
    for i in range(1, n + 1):
        x = (x0 - c) @ _rotation(np.array([0.0, 0.0, 1.0]), np.pi / 2 * i / n).T + c
        _forces(st, x, (x - x_prev) / dt, dt)
        x_prev = x
    np.testing.assert_allclose(np.linalg.eigvalsh(_sym(st.s[0])), before, rtol=1e-9)
    # 90 degrees about z swaps xx and yy
    assert st.s[0, 0] == pytest.approx(-1e6, rel=1e-9) and st.s[0, 1] == pytest.approx(2e6)


@pytest.mark.parametrize("failure", ["crush", "erode"])
def test_forces_do_not_depend_on_where_the_ledger_is_read(failure):
    """The elastic energy is summed only on the step that ends an output interval: with
    intervals of 1 and 3 us every step's force is the same to the bit (the runs end at
    different checks, so up to the shorter one), and so is the energy ledger at the times
    both read it."""
    from hailfem.stone import simulate_stone, stone_spec

    runs = []
    for interval in (1e-6, 3e-6):
        s = SolverSettings.of(failure=failure, output_interval=interval, end_time_factor=0.5)
        runs.append(simulate_stone(stone_spec(0.02, 0.004, 0.5, 60.0, size_factor=6, settings=s)))
    a, b = (r.impact for r in runs)
    n = min(len(a.force_raw), len(b.force_raw))
    assert n > 500
    assert np.array_equal(a.time_raw[:n], b.time_raw[:n])
    assert np.array_equal(a.force_raw[:n], b.force_raw[:n])
    both = np.intersect1d(a.energy_time, b.energy_time)
    assert both.size >= 3
    ea = a.energy[np.searchsorted(a.energy_time, both)]
    eb = b.energy[np.searchsorted(b.energy_time, both)]
    assert np.array_equal(ea, eb)


def test_block_kinematics_match_the_scalar_kernels_and_scikit_fem(rng):
    """Every row of the vectorised block pass against the scalar functions it replaced,
    element by element, on a full block and on a partial one (the last of a pass); the
    volumes and gradients also against scikit-fem."""
    from skfem import Basis, ElementTetP1, MeshTet

    from hailfem.fem import block as B
    from hailfem.fem.models.bulk_viscosity import BulkViscosityRecord
    from hailfem.fem.models.bulk_viscosity import bulk_viscosity as q_of

    p, t = box_mesh(0.02, 0.03, 0.01, 4, 3, 2)
    p = np.ascontiguousarray(p + 4e-4 * rng.standard_normal(p.shape))
    t = t.copy()
    flip = _grads(p, t.astype(np.int32))[0] < 0
    t[flip, 2], t[flip, 3] = t[flip, 3], t[flip, 2].copy()  # positive volumes, as in a body
    det0 = _grads(p, t.astype(np.int32))[0]
    assert (det0 > 0).all()
    conn = np.ascontiguousarray(t.astype(np.uint32))
    n_el = conn.shape[0]
    v = 30.0 * rng.standard_normal(p.shape)
    s = 1e6 * rng.standard_normal((n_el, 6))
    vol0 = det0 / 6 * (1 + 0.1 * rng.random(n_el))
    rho0 = 917.0 * (1 + 0.05 * rng.random(n_el))
    status = (rng.random(n_el) < 0.3).astype(np.int8)  # some failed, with their own modulus
    active = rng.permutation(n_el).astype(np.uint32)
    dt, m_dil, failed_m = 2e-8, 1.3e10, 4e9
    visc = BulkViscosityRecord(1.5, 0.06)
    mesh = MeshTet(p.T, t.T)
    dx = Basis(mesh, ElementTetP1(), intorder=1).dx[:, 0]
    for start, m in ((0, B.BLOCK), (B.BLOCK, 7)):
        k = np.full(B.scratch_size(), np.nan)
        B.block_kinematics(
            p, v, conn, s, vol0, rho0, status, active, start, m, dt, m_dil, failed_m, visc, k
        )
        rows = k.reshape(B.N_ROWS, B.BLOCK)[:, :m]
        for j in range(m):
            e = active[start + j]
            xe, ve = p[conn[e]], v[conn[e]]
            det, g = tet_gradients(*xe.ravel())
            det_mid, gm = tet_gradients(*(xe - 0.5 * dt * ve).ravel())
            lv = ve.T @ np.array(gm).reshape(4, 3)  # L_ij = sum_a v_a,i dN_a/dx_j
            d = 0.5 * (lv + lv.T)
            dev = d - np.trace(d) / 3 * np.eye(3)
            w = dt * 0.5 * np.array([lv[2, 1] - lv[1, 2], lv[0, 2] - lv[2, 0], lv[1, 0] - lv[0, 1]])
            length = 1 / np.sqrt((np.array(g).reshape(4, 3) ** 2).sum(axis=1).max())
            jac = det / (6 * vol0[e])
            rho = rho0[e] / jac
            c = np.sqrt((m_dil if status[e] == 0 else failed_m) / rho)
            q, q_speed = q_of(visc, rho, length, c, np.trace(d))
            want = {
                B.R_DET: [det],
                B.R_G: g,
                B.R_VOL_MID: [det_mid / 6],
                B.R_D: [dev[0, 0], dev[1, 1], dev[2, 2], d[0, 1], d[1, 2], d[2, 0]],
                B.R_TRACE: [np.trace(d)],
                B.R_RATE: [np.sqrt(2 / 3 * (dev * dev).sum())],
                B.R_S_ROT: _rotate(s[e], w),
                B.R_LENGTH: [length],
                B.R_VOL_END: [det / 6],
                B.R_JAC: [jac],
                B.R_Q_VISC: [q],
                B.R_DT: [length / (q_speed + np.sqrt(q_speed**2 + c**2))],
            }
            for row, values in want.items():
                got = rows[row : row + len(values), j]
                assert np.isfinite(values).all()
                np.testing.assert_allclose(
                    got, values, rtol=1e-9, atol=1e-12 * np.abs(values).max()
                )
            assert abs(rows[B.R_DET, j]) / 6 == pytest.approx(dx[e], rel=1e-12)


def test_block_forces_are_volume_times_stress_times_gradients(rng):
    """Rows R_F of block_forces against V sigma grad N_a written out, on a partial block."""
    from hailfem.fem import block as B

    m = 11
    k = rng.standard_normal(B.scratch_size())
    B.block_forces(m, k)
    rows = k.reshape(B.N_ROWS, B.BLOCK)
    for j in range(m):
        sx, sy, sz, sxy, syz, szx = rows[B.R_SIGMA : B.R_SIGMA + 6, j]
        sigma = np.array([[sx, sxy, szx], [sxy, sy, syz], [szx, syz, sz]])
        g = rows[B.R_G : B.R_G + 12, j].reshape(4, 3)
        want = rows[B.R_VOL_END, j] * (g @ sigma)  # row a: V sigma grad N_a (sigma symmetric)
        np.testing.assert_allclose(rows[B.R_F : B.R_F + 12, j], want.ravel(), rtol=1e-12)
