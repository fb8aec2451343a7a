"""Geometry of one linear tetrahedron, as scalar numba functions (inlined into the loops)."""

from __future__ import annotations

from numba import njit

__all__ = ["FASTMATH", "KERNEL", "tet_gradients", "cayley_rotate"]

# fast math without 'nnan'/'ninf', so that NaN checks stay in the compiled code
FASTMATH = {"nsz", "arcp", "contract", "afn"}
# Options of the compiled time loop and element pass.  They allocate nothing, so numba's
# reference counting (NRT) is off: with it, every record a stage reads inside the element
# loop costs an atomic incref/decref pair per element (measured: 10 % of the loop).
KERNEL = {"fastmath": FASTMATH, "cache": True, "nogil": True, "_nrt": False}


@njit(inline="always", fastmath=FASTMATH)
def tet_gradients(x0, y0, z0, x1, y1, z1, x2, y2, z2, x3, y3, z3):
    """Shape-function gradients of a tet with the given vertex coordinates.

    Returns ``(det, g)``: ``det = 6 V`` and ``g`` a tuple of 12 floats, the gradients
    of N0..N3 each as (d/dx, d/dy, d/dz).  The rows of the inverse edge matrix are
    cross products of edges divided by ``det``.
    """
    e1x, e1y, e1z = x1 - x0, y1 - y0, z1 - z0
    e2x, e2y, e2z = x2 - x0, y2 - y0, z2 - z0
    e3x, e3y, e3z = x3 - x0, y3 - y0, z3 - z0
    # e2 x e3, e3 x e1, e1 x e2
    c1x = e2y * e3z - e2z * e3y
    c1y = e2z * e3x - e2x * e3z
    c1z = e2x * e3y - e2y * e3x
    c2x = e3y * e1z - e3z * e1y
    c2y = e3z * e1x - e3x * e1z
    c2z = e3x * e1y - e3y * e1x
    c3x = e1y * e2z - e1z * e2y
    c3y = e1z * e2x - e1x * e2z
    c3z = e1x * e2y - e1y * e2x
    det = e1x * c1x + e1y * c1y + e1z * c1z
    inv = 1.0 / det if det != 0.0 else 0.0
    g1x, g1y, g1z = c1x * inv, c1y * inv, c1z * inv
    g2x, g2y, g2z = c2x * inv, c2y * inv, c2z * inv
    g3x, g3y, g3z = c3x * inv, c3y * inv, c3z * inv
    g0x, g0y, g0z = -(g1x + g2x + g3x), -(g1y + g2y + g3y), -(g1z + g2z + g3z)
    return det, (g0x, g0y, g0z, g1x, g1y, g1z, g2x, g2y, g2z, g3x, g3y, g3z)


@njit(inline="always", fastmath=FASTMATH)
def cayley_rotate(sxx, syy, szz, sxy, syz, szx, wx, wy, wz):
    """Q s Q^T with Q = (I - W/2)^-1 (I + W/2), W the skew matrix of axial vector w.

    This is the Hughes-Winget incrementally objective rotation: with the spin of
    the mid-step configuration it rotates a stress exactly with a rigid rotation.
    """
    ax, ay, az = 0.5 * wx, 0.5 * wy, 0.5 * wz
    a2 = ax * ax + ay * ay + az * az
    f = 2.0 / (1.0 + a2)
    # Q = I + f (A + A^2), A = skew(a), A^2 = a a^T - |a|^2 I
    q00 = 1.0 + f * (ax * ax - a2)
    q11 = 1.0 + f * (ay * ay - a2)
    q22 = 1.0 + f * (az * az - a2)
    q01 = f * (-az + ax * ay)
    q10 = f * (az + ax * ay)
    q02 = f * (ay + ax * az)
    q20 = f * (-ay + ax * az)
    q12 = f * (-ax + ay * az)
    q21 = f * (ax + ay * az)
    # T = Q s
    t00 = q00 * sxx + q01 * sxy + q02 * szx
    t01 = q00 * sxy + q01 * syy + q02 * syz
    t02 = q00 * szx + q01 * syz + q02 * szz
    t10 = q10 * sxx + q11 * sxy + q12 * szx
    t11 = q10 * sxy + q11 * syy + q12 * syz
    t12 = q10 * szx + q11 * syz + q12 * szz
    t20 = q20 * sxx + q21 * sxy + q22 * szx
    t21 = q20 * sxy + q21 * syy + q22 * syz
    t22 = q20 * szx + q21 * syz + q22 * szz
    # R = T Q^T (symmetric)
    rxx = t00 * q00 + t01 * q01 + t02 * q02
    ryy = t10 * q10 + t11 * q11 + t12 * q12
    rzz = t20 * q20 + t21 * q21 + t22 * q22
    rxy = t00 * q10 + t01 * q11 + t02 * q12
    ryz = t10 * q20 + t11 * q21 + t12 * q22
    rzx = t20 * q00 + t21 * q01 + t22 * q02
    return rxx, ryy, rzz, rxy, ryz, rzx
