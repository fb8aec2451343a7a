"""The kinematics of a block of elements in one vectorised pass.

Much of the element pass (:mod:`forces`) is arithmetic that does not depend on an
element's state, only on its nodes, its stress and (for the wave speed) its
status: its shape-function gradients at the end of the step and at mid-step, the velocity
gradient and rate of deformation, the Hughes-Winget rotation of its stress, its smallest
altitude, its bulk viscosity and its stable step; and, once its stress is known, its nodal
forces.  Here that arithmetic runs for ``BLOCK`` elements at once: their nodes and
stresses are gathered into one scratch array, then one loop without branches (selects
only) computes every element's values, which the compiler turns into SIMD instructions
across elements.  The scratch holds one row of ``BLOCK`` values per quantity at offsets
fixed at compile time, so every load and store of the loop lies at a constant distance
from the others and the compiler can prove the loop free of dependences; it stays in L1
(``N_ROWS * BLOCK`` doubles, 19 KB).  What it gains is measured beside adc9e0f in
``validation/solver_speed`` (``report.md``), what each part still costs in its
``ablation.md``.

Each element's operations are the ones the scalar pass did, in the same order, so the
results are the same to the bit where the compiler does not fuse a multiply and an add
differently (validation/code_equivalence: identical with FMA contraction off).
"""

from __future__ import annotations

import math

from numba import njit

from hailfem.fem.layout import ACTIVE
from hailfem.fem.models.stages import bulk_viscosity
from hailfem.fem.tet import KERNEL, cayley_rotate, tet_gradients

__all__ = ["BLOCK", "N_ROWS", "block_forces", "block_kinematics", "scratch_size"]

BLOCK = 32  # elements per block: N_ROWS rows of 32 doubles (19 KB) stay in a 32 KB L1 cache

# rows of the scratch array (each BLOCK long): inputs ...
R_X = 0  # 12 rows: x, y, z of nodes 0..3 at the end of the step (m)
R_V = 12  # 12 rows: their velocities at mid-step (m/s)
R_S = 24  # 6 rows: deviatoric stress at the start of the step (Pa)
R_VOL0 = 63  # reference volume (m^3)
R_RHO0 = 64  # reference density (kg/m^3)
R_MODULUS = 65  # wave modulus of its status at the start of the step (Pa)
# ... and outputs
R_DET = 30  # 6 V at the end of the step (m^3)
R_G = 31  # 12 rows: grad N_0..N_3 at the end of the step, each (d/dx, d/dy, d/dz) (1/m)
R_VOL_MID = 43  # volume at mid-step (m^3)
R_D = 44  # 6 rows: deviatoric rate of deformation xx, yy, zz, then xy, yz, zx (1/s)
R_TRACE = 50  # trace of the rate of deformation (1/s)
R_RATE = 51  # equivalent deviatoric strain rate sqrt(2/3 e:e) (1/s)
R_S_ROT = 52  # 6 rows: the stress rotated by the mid-step spin (Pa)
R_LENGTH = 58  # smallest altitude (m)
R_VOL_END = 59  # volume at the end of the step (m^3)
R_JAC = 60  # its ratio to the reference volume
# with the wave modulus of its status at the start of the step:
R_Q_VISC = 61  # bulk viscosity pressure (Pa)
R_DT = 62  # the element's stable step (s), without the safety factor
# written by the element pass, read by block_forces:
R_SIGMA = 66  # 6 rows: the Cauchy stress at the end of the step (Pa)
R_LOADS = 72  # 1.0 where the element stays in the mesh and loads its nodes, else 0.0
R_F = 0  # 12 rows (over the positions, read by then): V sigma grad N_a of nodes 0..3 (N)
N_ROWS = 73


def scratch_size() -> int:
    """Doubles of the scratch array :func:`block_kinematics` works in."""
    return N_ROWS * BLOCK


# numpy's error model: a division by zero gives inf instead of a branch that raises, which
# would keep the loop from vectorising (degenerate elements' values are never read)
@njit(**KERNEL, error_model="numpy")
def block_kinematics(
    x, v, conn, s, vol0, rho0, status, active, start, m, dt, m_dil, failed_m, viscosity, K
):
    """Fill ``K`` (N_ROWS * BLOCK,) with the kinematics of elements ``active[start:start+m]``
    (``m <= BLOCK``) for a step ``dt`` (s): positions ``x`` (N, 3) at the end of the step,
    mid-step velocities ``v`` (N, 3), stresses ``s`` (E, 6), reference volumes ``vol0``
    (E,) m^3 and densities ``rho0`` (E,) kg/m^3; the bulk viscosity (``viscosity`` the
    viscosity model's record) and the stable step with the wave modulus of the element's
    ``status`` (E,): ``m_dil`` intact, ``failed_m`` failed (Pa).  Inverted or degenerate
    elements get values the caller does not read (their ``R_DET`` is <= 0)."""
    half = 0.5 * dt
    for j in range(m):
        e = active[start + j]
        for k in range(4):
            a = conn[e, k]
            K[(R_X + 3 * k) * BLOCK + j] = x[a, 0]
            K[(R_X + 3 * k + 1) * BLOCK + j] = x[a, 1]
            K[(R_X + 3 * k + 2) * BLOCK + j] = x[a, 2]
            K[(R_V + 3 * k) * BLOCK + j] = v[a, 0]
            K[(R_V + 3 * k + 1) * BLOCK + j] = v[a, 1]
            K[(R_V + 3 * k + 2) * BLOCK + j] = v[a, 2]
        for c in range(6):
            K[(R_S + c) * BLOCK + j] = s[e, c]
        K[R_VOL0 * BLOCK + j] = vol0[e]
        K[R_RHO0 * BLOCK + j] = rho0[e]
        K[R_MODULUS * BLOCK + j] = m_dil if status[e] == ACTIVE else failed_m
    for j in range(m):
        x0, y0, z0 = K[(R_X + 0) * BLOCK + j], K[(R_X + 1) * BLOCK + j], K[(R_X + 2) * BLOCK + j]
        x1, y1, z1 = K[(R_X + 3) * BLOCK + j], K[(R_X + 4) * BLOCK + j], K[(R_X + 5) * BLOCK + j]
        x2, y2, z2 = K[(R_X + 6) * BLOCK + j], K[(R_X + 7) * BLOCK + j], K[(R_X + 8) * BLOCK + j]
        x3, y3, z3 = K[(R_X + 9) * BLOCK + j], K[(R_X + 10) * BLOCK + j], K[(R_X + 11) * BLOCK + j]
        u0, v0, w0 = K[(R_V + 0) * BLOCK + j], K[(R_V + 1) * BLOCK + j], K[(R_V + 2) * BLOCK + j]
        u1, v1, w1 = K[(R_V + 3) * BLOCK + j], K[(R_V + 4) * BLOCK + j], K[(R_V + 5) * BLOCK + j]
        u2, v2, w2 = K[(R_V + 6) * BLOCK + j], K[(R_V + 7) * BLOCK + j], K[(R_V + 8) * BLOCK + j]
        u3, v3, w3 = K[(R_V + 9) * BLOCK + j], K[(R_V + 10) * BLOCK + j], K[(R_V + 11) * BLOCK + j]
        det_end, g = tet_gradients(x0, y0, z0, x1, y1, z1, x2, y2, z2, x3, y3, z3)
        det_mid, gm = tet_gradients(
            x0 - half * u0,
            y0 - half * v0,
            z0 - half * w0,
            x1 - half * u1,
            y1 - half * v1,
            z1 - half * w1,
            x2 - half * u2,
            y2 - half * v2,
            z2 - half * w2,
            x3 - half * u3,
            y3 - half * v3,
            z3 - half * w3,
        )
        # velocity gradient L_ij = sum_a v_a,i dN_a/dx_j at mid-step
        l00 = u0 * gm[0] + u1 * gm[3] + u2 * gm[6] + u3 * gm[9]
        l01 = u0 * gm[1] + u1 * gm[4] + u2 * gm[7] + u3 * gm[10]
        l02 = u0 * gm[2] + u1 * gm[5] + u2 * gm[8] + u3 * gm[11]
        l10 = v0 * gm[0] + v1 * gm[3] + v2 * gm[6] + v3 * gm[9]
        l11 = v0 * gm[1] + v1 * gm[4] + v2 * gm[7] + v3 * gm[10]
        l12 = v0 * gm[2] + v1 * gm[5] + v2 * gm[8] + v3 * gm[11]
        l20 = w0 * gm[0] + w1 * gm[3] + w2 * gm[6] + w3 * gm[9]
        l21 = w0 * gm[1] + w1 * gm[4] + w2 * gm[7] + w3 * gm[10]
        l22 = w0 * gm[2] + w1 * gm[5] + w2 * gm[8] + w3 * gm[11]
        dxx, dyy, dzz = l00, l11, l22
        dxy, dyz, dzx = 0.5 * (l01 + l10), 0.5 * (l12 + l21), 0.5 * (l20 + l02)
        tr = dxx + dyy + dzz
        t3 = tr / 3.0
        exx, eyy, ezz = dxx - t3, dyy - t3, dzz - t3
        rate_e = math.sqrt(
            2.0
            / 3.0
            * (exx * exx + eyy * eyy + ezz * ezz + 2.0 * (dxy * dxy + dyz * dyz + dzx * dzx))
        )
        rxx, ryy, rzz, rxy, ryz, rzx = cayley_rotate(
            K[(R_S + 0) * BLOCK + j],
            K[(R_S + 1) * BLOCK + j],
            K[(R_S + 2) * BLOCK + j],
            K[(R_S + 3) * BLOCK + j],
            K[(R_S + 4) * BLOCK + j],
            K[(R_S + 5) * BLOCK + j],
            dt * (l21 - l12) * 0.5,
            dt * (l02 - l20) * 0.5,
            dt * (l10 - l01) * 0.5,
        )
        K[R_DET * BLOCK + j] = det_end
        K[(R_G + 0) * BLOCK + j] = g[0]
        K[(R_G + 1) * BLOCK + j] = g[1]
        K[(R_G + 2) * BLOCK + j] = g[2]
        K[(R_G + 3) * BLOCK + j] = g[3]
        K[(R_G + 4) * BLOCK + j] = g[4]
        K[(R_G + 5) * BLOCK + j] = g[5]
        K[(R_G + 6) * BLOCK + j] = g[6]
        K[(R_G + 7) * BLOCK + j] = g[7]
        K[(R_G + 8) * BLOCK + j] = g[8]
        K[(R_G + 9) * BLOCK + j] = g[9]
        K[(R_G + 10) * BLOCK + j] = g[10]
        K[(R_G + 11) * BLOCK + j] = g[11]
        K[R_VOL_MID * BLOCK + j] = det_mid / 6.0
        K[R_D * BLOCK + j] = exx
        K[(R_D + 1) * BLOCK + j] = eyy
        K[(R_D + 2) * BLOCK + j] = ezz
        K[(R_D + 3) * BLOCK + j] = dxy
        K[(R_D + 4) * BLOCK + j] = dyz
        K[(R_D + 5) * BLOCK + j] = dzx
        K[R_TRACE * BLOCK + j] = tr
        K[R_RATE * BLOCK + j] = rate_e
        K[R_S_ROT * BLOCK + j] = rxx
        K[(R_S_ROT + 1) * BLOCK + j] = ryy
        K[(R_S_ROT + 2) * BLOCK + j] = rzz
        K[(R_S_ROT + 3) * BLOCK + j] = rxy
        K[(R_S_ROT + 4) * BLOCK + j] = ryz
        K[(R_S_ROT + 5) * BLOCK + j] = rzx
        # 1 / the largest |grad N_a|: the smallest altitude (the comparisons as selects)
        n0 = g[0] ** 2 + g[1] ** 2 + g[2] ** 2
        n1 = g[3] ** 2 + g[4] ** 2 + g[5] ** 2
        n2 = g[6] ** 2 + g[7] ** 2 + g[8] ** 2
        n3 = g[9] ** 2 + g[10] ** 2 + g[11] ** 2
        big = n0 if n0 > 0.0 else 0.0
        big = n1 if n1 > big else big
        big = n2 if n2 > big else big
        big = n3 if n3 > big else big
        length = 1.0 / math.sqrt(big)
        K[R_LENGTH * BLOCK + j] = length
        vol_end = det_end / 6.0
        jac_e = det_end / (6.0 * K[R_VOL0 * BLOCK + j])
        K[R_VOL_END * BLOCK + j] = vol_end
        K[R_JAC * BLOCK + j] = jac_e
        rho_e = K[R_RHO0 * BLOCK + j] / jac_e
        c_wave = math.sqrt(K[R_MODULUS * BLOCK + j] / rho_e)
        q_visc, q_speed = bulk_viscosity(viscosity, rho_e, length, c_wave, tr)
        K[R_Q_VISC * BLOCK + j] = q_visc
        K[R_DT * BLOCK + j] = length / (q_speed + math.sqrt(q_speed * q_speed + c_wave * c_wave))


@njit(**KERNEL)
def block_forces(m, K):
    """The nodal forces ``V sigma grad N_a`` (rows ``R_F``) of the block's first ``m``
    elements from their stress (``R_SIGMA``), volume and gradients, in one vectorised loop
    (the caller subtracts them from its nodes' forces where ``R_LOADS`` is set)."""
    for j in range(m):
        vol = K[R_VOL_END * BLOCK + j]
        bxx = K[R_SIGMA * BLOCK + j]
        byy = K[(R_SIGMA + 1) * BLOCK + j]
        bzz = K[(R_SIGMA + 2) * BLOCK + j]
        sxy = K[(R_SIGMA + 3) * BLOCK + j]
        syz = K[(R_SIGMA + 4) * BLOCK + j]
        szx = K[(R_SIGMA + 5) * BLOCK + j]
        # the four nodes written out: an inner loop keeps the compiler from vectorising
        gx, gy, gz = K[(R_G + 0) * BLOCK + j], K[(R_G + 1) * BLOCK + j], K[(R_G + 2) * BLOCK + j]
        K[(R_F + 0) * BLOCK + j] = vol * (bxx * gx + sxy * gy + szx * gz)
        K[(R_F + 1) * BLOCK + j] = vol * (sxy * gx + byy * gy + syz * gz)
        K[(R_F + 2) * BLOCK + j] = vol * (szx * gx + syz * gy + bzz * gz)
        gx, gy, gz = K[(R_G + 3) * BLOCK + j], K[(R_G + 4) * BLOCK + j], K[(R_G + 5) * BLOCK + j]
        K[(R_F + 3) * BLOCK + j] = vol * (bxx * gx + sxy * gy + szx * gz)
        K[(R_F + 4) * BLOCK + j] = vol * (sxy * gx + byy * gy + syz * gz)
        K[(R_F + 5) * BLOCK + j] = vol * (szx * gx + syz * gy + bzz * gz)
        gx, gy, gz = K[(R_G + 6) * BLOCK + j], K[(R_G + 7) * BLOCK + j], K[(R_G + 8) * BLOCK + j]
        K[(R_F + 6) * BLOCK + j] = vol * (bxx * gx + sxy * gy + szx * gz)
        K[(R_F + 7) * BLOCK + j] = vol * (sxy * gx + byy * gy + syz * gz)
        K[(R_F + 8) * BLOCK + j] = vol * (szx * gx + syz * gy + bzz * gz)
        gx, gy, gz = K[(R_G + 9) * BLOCK + j], K[(R_G + 10) * BLOCK + j], K[(R_G + 11) * BLOCK + j]
        K[(R_F + 9) * BLOCK + j] = vol * (bxx * gx + sxy * gy + szx * gz)
        K[(R_F + 10) * BLOCK + j] = vol * (sxy * gx + byy * gy + syz * gz)
        K[(R_F + 11) * BLOCK + j] = vol * (szx * gx + syz * gy + bzz * gz)
