"""Rate-dependent von Mises plasticity for the compiled element loop."""

from __future__ import annotations

import math

from numba import njit

from hailfem.fem.tet import FASTMATH

__all__ = ["table_ratio", "radial_return"]


@njit(inline="always", fastmath=FASTMATH)
def table_ratio(rate, log_rates, ratios):
    """Yield multiplier at equivalent strain rate ``rate`` (1/s).

    Linear in log10(rate) between table points and clamped outside (``ratios``
    empty: 1).
    """
    n = log_rates.size
    if n == 0:
        return 1.0
    if rate <= 0.0:
        return ratios[0]
    lr = math.log10(rate)
    if lr <= log_rates[0]:
        return ratios[0]
    if lr >= log_rates[n - 1]:
        return ratios[n - 1]
    k = 1
    while log_rates[k] < lr:
        k += 1
    w = (lr - log_rates[k - 1]) / (log_rates[k] - log_rates[k - 1])
    return ratios[k - 1] + w * (ratios[k] - ratios[k - 1])


@njit(inline="always", fastmath=FASTMATH)
def radial_return(sxx, syy, szz, sxy, syz, szx, yield_now, shear, hardening):
    """Project a trial deviator onto the von Mises surface.

    Returns the deviator, the plastic strain increment and the yield stress after
    hardening.  ``yield_now`` includes rate scaling and past hardening.
    """
    j2x2 = sxx * sxx + syy * syy + szz * szz + 2.0 * (sxy * sxy + syz * syz + szx * szx)
    seq = math.sqrt(1.5 * j2x2)
    if seq <= yield_now:
        return sxx, syy, szz, sxy, syz, szx, 0.0, yield_now
    deps = (seq - yield_now) / (3.0 * shear + hardening)
    y_new = yield_now + hardening * deps
    f = y_new / seq
    return sxx * f, syy * f, szz * f, sxy * f, syz * f, szx * f, deps, y_new
