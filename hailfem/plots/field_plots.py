"""Plots of field statistics: size histogram, convergence over fields, interference."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hailfem.field.distribution import SizeDistribution
from hailfem.field.interference import InterferenceResult
from hailfem.field.model import Field
from hailfem.field.stats import EnsembleSummary, diameter_histogram
from hailfem.plots import new_figure, save_figure

__all__ = ["plot_diameter_histogram", "plot_convergence", "plot_interference"]


def plot_diameter_histogram(
    fields: Sequence[Field], distribution: SizeDistribution, path: str | os.PathLike
) -> Path:
    """Simulated diameters per m^3 per mm against N(D), like the paper's Fig. 6(d)."""
    edges, density = diameter_histogram(fields)
    fig, ax = new_figure()
    ax.stairs(density, edges, label=f"simulated ({sum(f.n_stones for f in fields)} stones)")
    d = np.linspace(distribution.d_min_mm, max(edges[-1], 30.0), 400)
    vol = sum(f.domain.volume for f in fields)
    drawn = sum(f.n_stones for f in fields) / (distribution.number_density * vol)
    ax.plot(d, distribution.number_per_mm(d), "k-", label="N(D) = N0 D^eta exp(-lambda D)")
    ax.plot(
        d,
        drawn * distribution.number_per_mm(d),
        "k:",
        label=f"N(D) x {drawn:.3f} (stones drawn / n_V V; the ceil law rounds up)",
    )
    ax.set(
        xlabel="diameter g1 (mm)",
        ylabel="stones per m^3 per mm",
        title=f"Hail size distribution, {len(fields)} fields, V = {vol:g} m^3",
    )
    ax.legend()
    return save_figure(fig, path)


def plot_convergence(summary: EnsembleSummary, path: str | os.PathLike) -> Path:
    """Per-field and running means of the interval and g1 against expectations (Fig. 6 b, c)."""
    fig, (a1, a2) = new_figure(1, 2)
    k = np.arange(1, len(summary.fields) + 1)
    run = summary.running_means()
    a1.plot(k, [s.mean_interval * 1e3 for s in summary.fields], "o", label="per field")
    a1.plot(k, run["mean_interval"] * 1e3, "-", label="running pooled mean")
    a1.plot(k, [s.expected_interval * 1e3 for s in summary.fields], "k--", label="E(dt)")
    a1.set(xlabel="field", ylabel="mean impact interval (ms)")
    a1.legend()
    a2.plot(k, [s.mean_g1 * 1e3 for s in summary.fields], "o", label="per field")
    a2.plot(k, run["mean_g1"] * 1e3, "-", label="running pooled mean")
    eg1 = summary.fields[0].expected_g1 if summary.fields else None
    if eg1 is not None:
        a2.axhline(eg1 * 1e3, color="k", ls="--", label="E(g1)")
    a2.set(xlabel="field", ylabel="mean g1 (mm)")
    a2.legend()
    return save_figure(fig, path)


def plot_interference(result: InterferenceResult, path: str | os.PathLike) -> Path:
    """Monte Carlo probability with its CI, the exact spacing law and the linear fit."""
    fig, ax = new_figure()
    v = result.v0
    ax.errorbar(
        v,
        result.probability,
        yerr=[result.probability - result.ci_low, result.ci_high - result.probability],
        fmt="o",
        capsize=3,
        label=f"Monte Carlo ({result.confidence:.0%} CI)",
    )
    vv = np.linspace(0, v.max() * 1.05, 200)
    ax.plot(v, result.exact, "s", mfc="none", label="exact spacing law 1-(1-s/C_H)^N")
    ax.plot(
        vv,
        result.fit_a + result.fit_b * vv,
        "-",
        label=f"fit P = {result.fit_a:.4g} + {result.fit_b:.4g} v0",
    )
    ax.axhline(result.threshold, color="k", ls=":", label=f"threshold {result.threshold:g}")
    ax.set(
        xlabel="impact speed v0 (m/s)",
        ylabel="interference probability",
        title=f"l = {result.length_m:g} m, c0 = {result.wave_speed:g} m/s",
    )
    ax.legend()
    return save_figure(fig, path)
