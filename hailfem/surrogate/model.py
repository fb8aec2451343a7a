"""A surrogate of the stone's pulse, interpolated between FE runs.

Training data: FE stones (coordinates :mod:`features`, pulses :mod:`pulse`).  What is
interpolated is dimensionless: ``ln(F_p / rho v^2 g1^2)``, ``ln(T_p v / g1)``,
``ln(T v / g1)``, ``I / m v`` and the pulse's shape.  The interpolant is scipy's
``RBFInterpolator`` (thin-plate spline with a linear polynomial, light smoothing for the
FE's mesh noise) on the box scaled to the unit cube; ``method="gp"`` uses scikit-learn's
Gaussian process instead, for comparison (``validation/surrogate_study`` measures both).
Held-out error: each training stone left out in turn (leave-one-out), the relative error of
its predicted peak.  Asked outside its box it refuses (:class:`OutsideTraining`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from hailfem.errors import UsageError
from hailfem.surrogate.features import Box, features_of, scales_of
from hailfem.surrogate.pulse import N_SHAPE, Pulse

__all__ = ["Surrogate", "OutsideTraining", "METHODS", "fit"]

METHODS = ("rbf", "gp")
N_SCALARS = 4  # ln F*, ln Tp*, ln T*, I*


class OutsideTraining(UsageError):
    """A stone outside the surrogate's training box."""


def _targets(pulses: list[Pulse], g1, speed, density) -> np.ndarray:
    s = scales_of(g1, speed, density)
    y = np.empty((len(pulses), N_SCALARS + N_SHAPE))
    for i, p in enumerate(pulses):
        y[i, 0] = np.log(p.peak_N / s["force"][i])
        y[i, 1] = np.log(max(p.time_to_peak_s, 1e-12) / s["time"][i])
        y[i, 2] = np.log(max(p.duration_s, 1e-12) / s["time"][i])
        y[i, 3] = p.impulse_Ns / s["impulse"][i]
        y[i, N_SCALARS:] = p.shape
    return y


def _interpolant(method: str, u: np.ndarray, y: np.ndarray, smoothing: float):
    if method == "rbf":
        from scipy.interpolate import RBFInterpolator

        return RBFInterpolator(u, y, kernel="thin_plate_spline", degree=1, smoothing=smoothing)
    try:
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    except ImportError:
        raise UsageError("method 'gp' needs scikit-learn: pip install scikit-learn") from None
    kernel = ConstantKernel() * RBF(length_scale=np.full(u.shape[1], 0.3)) + WhiteKernel(
        1e-4, noise_level_bounds=(1e-12, 1.0)
    )
    mean = y.mean(axis=0)
    gp = GaussianProcessRegressor(
        kernel=kernel, normalize_y=True, n_restarts_optimizer=2, random_state=0
    )
    # the optimiser's line search often stops early on noise-free FE data; what counts is
    # the fitted model's measured held-out error, which loo_peak_errors reports
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gp.fit(u, y - mean)
    # scikit-learn returns (N,) for a single target: keep (N, m) like the RBF
    return lambda q: np.asarray(gp.predict(q)).reshape(len(q), -1) + mean


@dataclass
class Surrogate:
    """Pulses of stones inside ``box``, from ``x`` (n, 4) FE coordinates and ``y`` (n, m)
    dimensionless targets; ``density`` (kg/m^3) of the ice the targets were scaled by."""

    box: Box
    x: np.ndarray
    y: np.ndarray
    density: float
    method: str = "rbf"
    smoothing: float = 1e-3
    keys: tuple[str, ...] = ()
    _f: object = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise UsageError(f"surrogate method {self.method!r} is unknown: use one of {METHODS}")
        need = int(self.box.active.sum()) + 2
        if len(self.x) < need:
            raise UsageError(
                f"a surrogate over {int(self.box.active.sum())} coordinates needs at least "
                f"{need} FE stones, got {len(self.x)}"
            )
        self._f = _interpolant(self.method, self.box.unit(self.x), self.y, self.smoothing)

    @property
    def n(self) -> int:
        return len(self.x)

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Dimensionless targets at coordinates ``x`` (N, 4) inside the box, (N, m)."""
        x = np.atleast_2d(x)
        bad = self.box.outside(x)
        if np.any(bad):
            i = int(np.nonzero(bad)[0][0])
            raise OutsideTraining(
                f"stone at ln g1 = {x[i, 0]:.3f}, g2/g1 = {x[i, 1]:.3f}, tilt = "
                f"{np.degrees(x[i, 2]):.1f} deg, v = {np.exp(x[i, 3]):.4g} m/s lies outside "
                "the surrogate's training box: run it with FE or retrain over a larger range"
            )
        return np.asarray(self._f(self.box.unit(x)))

    def pulses(self, g1, g2, tilt, speed) -> list[Pulse]:
        """Predicted pulses of stones (m, m, rad, m/s; (N,) arrays)."""
        g1 = np.atleast_1d(np.asarray(g1, dtype=float))
        speed = np.broadcast_to(np.asarray(speed, dtype=float), g1.shape)
        y = self.predict(features_of(g1, g2, tilt, speed))
        s = scales_of(g1, speed, self.density)
        out = []
        for i in range(len(g1)):
            out.append(
                Pulse(
                    peak_N=float(np.exp(y[i, 0]) * s["force"][i]),
                    time_to_peak_s=float(np.exp(y[i, 1]) * s["time"][i]),
                    duration_s=float(np.exp(y[i, 2]) * s["time"][i]),
                    impulse_Ns=float(y[i, 3] * s["impulse"][i]),
                    shape=np.clip(y[i, N_SCALARS:], 0.0, None),
                )
            )
        return out

    def loo_peak_errors(self) -> np.ndarray:
        """Leave-one-out relative error of the peak at every training stone, shape ``(n,)``."""
        err = np.empty(self.n)
        u = self.box.unit(self.x)
        for i in range(self.n):
            keep = np.arange(self.n) != i
            f = _interpolant(self.method, u[keep], self.y[keep][:, :1], self.smoothing)
            err[i] = np.exp(float(np.asarray(f(u[i : i + 1]))[0, 0]) - self.y[i, 0]) - 1.0
        return err

    def to_arrays(self) -> dict:
        return {
            "low": np.asarray(self.box.low),
            "high": np.asarray(self.box.high),
            "x": self.x,
            "y": self.y,
            "density": np.array([self.density]),
            "smoothing": np.array([self.smoothing]),
            "method": np.array([self.method]),
            "keys": np.array(self.keys, dtype=str),
        }

    @classmethod
    def from_arrays(cls, a: dict) -> Surrogate:
        return cls(
            box=Box(tuple(a["low"].tolist()), tuple(a["high"].tolist())),
            x=a["x"],
            y=a["y"],
            density=float(a["density"][0]),
            method=str(a["method"][0]),
            smoothing=float(a["smoothing"][0]),
            keys=tuple(a["keys"].tolist()),
        )


def fit(
    box: Box,
    coords: np.ndarray,
    pulses: list[Pulse],
    density: float,
    method: str = "rbf",
    smoothing: float = 1e-3,
    keys: tuple[str, ...] = (),
) -> Surrogate:
    """A :class:`Surrogate` from FE stones at ``coords`` (n, 4) with their ``pulses``."""
    g1, speed = np.exp(coords[:, 0]), np.exp(coords[:, 3])
    return Surrogate(
        box, coords, _targets(pulses, g1, speed, density), density, method, smoothing, keys
    )
