"""A stone's results on disk: force CSVs, summary JSON and a force plot."""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np

from hailfem.atomic import atomic_write_text
from hailfem.fem.layout import ENERGY_NAMES
from hailfem.stone.simulate import StoneResult

__all__ = ["write_stone_outputs", "force_csv", "plot_stone_force"]


def force_csv(result: StoneResult) -> str:
    """Resampled force: t (ms), bin-mean force and filtered force (kN)."""
    imp = result.impact
    buf = io.StringIO()
    buf.write(
        f"# hailfem stone {result.spec.key()}: bin means over {imp.interval * 1e6:g} us "
        f"(impulse exact) and the same through {imp.filter_name}\n"
    )
    buf.write(f"t_ms,F_kN,F_{imp.filter_name}_kN\n")
    np.savetxt(
        buf,
        np.c_[imp.time * 1e3, imp.force * 1e-3, imp.force_filtered * 1e-3],
        delimiter=",",
        fmt="%.9g",
    )
    return buf.getvalue()


def panel_deflection_csv(result: StoneResult) -> str:
    """A coupled run's panel deflection under the stone: t (ms), w (mm, into the panel)."""
    imp = result.impact
    buf = io.StringIO()
    buf.write(
        f"# hailfem stone {result.spec.key()}: the panel's deflection under the stone "
        "(two-way coupled contact 'panel'), sampled at the force's bin centres\n"
    )
    buf.write("t_ms,w_mm\n")
    np.savetxt(buf, np.c_[imp.time * 1e3, imp.target_displacement * 1e3], delimiter=",", fmt="%.9g")
    return buf.getvalue()


def _raw_csv(result: StoneResult) -> str:
    imp = result.impact
    buf = io.StringIO()
    buf.write("# force on the target at every time step (raw, unfiltered)\nt_ms,F_kN\n")
    np.savetxt(buf, np.c_[imp.time_raw * 1e3, imp.force_raw * 1e-3], delimiter=",", fmt="%.9g")
    return buf.getvalue()


def _energy_csv(result: StoneResult) -> str:
    imp = result.impact
    buf = io.StringIO()
    buf.write("t_ms," + ",".join(f"{n}_J" for n in ENERGY_NAMES) + "\n")
    frac = result.summary.model_fraction
    np.savetxt(buf, np.c_[imp.energy_time * 1e3, imp.energy / frac], delimiter=",", fmt="%.9g")
    return buf.getvalue()


def plot_stone_force(result: StoneResult, path: str | os.PathLike) -> Path:
    """Raw, bin-mean and filtered force against time."""
    from hailfem.plots import new_figure, save_figure

    imp, s = result.impact, result.describe()
    fig, ax = new_figure()
    ax.plot(
        imp.time_raw * 1e3, imp.force_raw * 1e-3, color="0.75", lw=0.6, label="raw (every step)"
    )
    ax.plot(imp.time * 1e3, imp.force * 1e-3, lw=1.0, label=f"mean over {imp.interval * 1e6:g} us")
    ax.plot(imp.time * 1e3, imp.force_filtered * 1e-3, lw=1.8, label=imp.filter_name)
    peak = s["peak_force_kN"][imp.filter_name]
    ax.set(
        xlabel="time (ms)",
        ylabel="force on target (kN)",
        title=f"g1 {s['g1_mm']:.3g} mm, g2 {s['g2_mm']:.3g} mm, tilt {s['tilt_deg']:.3g} deg, "
        f"{s['speed_m_per_s']:.4g} m/s, {s['physics']['failure']['model']}\npeak {peak:.3g} kN "
        f"({imp.filter_name}), impulse {s['impulse_over_momentum']:.3f} m v",
    )
    hi = max(float(imp.force_filtered.max(initial=0)), float(imp.force.max(initial=0))) * 1e-3
    ax.set_ylim(min(0.0, float(imp.force.min(initial=0)) * 1e-3), 1.6 * hi if hi > 0 else 1)
    ax.legend()
    return save_figure(fig, path)


def write_stone_outputs(
    result: StoneResult, out: str | os.PathLike, plot: bool = True, csv: bool = True
) -> list[Path]:
    """Write force.csv, force_raw.csv, energy.csv (if ``csv``), summary.json (and
    force.png), and a coupled run's panel_deflection.csv; the CLI writes the same
    histories to ``forces.nc`` (:func:`hailfem.run.dataset.write_stone_store`)."""
    out = Path(out)
    files = (
        {
            "force.csv": force_csv(result),
            "force_raw.csv": _raw_csv(result),
            "energy.csv": _energy_csv(result),
        }
        if csv
        else {}
    )
    if result.impact.target_displacement is not None and result.impact.summary.target:
        files["panel_deflection.csv"] = panel_deflection_csv(result)
    from hailfem.report.status import stone_uses, validation_summary

    summary = {
        **result.describe(),
        "model": result.spec.model.to_dict(),
        "validation": validation_summary(result.spec.model, stone_uses(result.spec)),
    }
    files["summary.json"] = json.dumps(summary, indent=1, default=float) + "\n"
    paths = []
    for name, text in files.items():
        paths.append(atomic_write_text(out / name, text))
    if plot:
        paths.append(plot_stone_force(result, out / "force.png"))
    return paths
