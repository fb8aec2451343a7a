"""Fig. 8 of the paper: time to generate a field, grid method vs add-one-and-check.

Domains keep the paper's 1:1:10 aspect (2 x 2 x 20 m at 80 m^3) and grow to 10^6 m^3
(about 65,600 stones).  Each time is the best of several repeats; the grid method is
timed end to end (count, sizes, shapes, cubes, attitudes), the conventional method
only for placing the same stones.  Writes results.json, table.md and speed.png here.

    python validation/field_generation_speed/run.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from hailfem.field import Domain, FieldParameters, generate_field, sequential_centres

HERE = Path(__file__).resolve().parent


def best_time(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def run(volumes, conventional_limit: float, repeats: int) -> list[dict]:
    rows = []
    for v in volumes:
        side = (v / 10.0) ** (1 / 3)
        p = FieldParameters(Domain(side, side, 10 * side))
        f = generate_field(p, seed=1)
        t_grid = best_time(lambda p=p: generate_field(p, seed=1), repeats)
        t_conv = None
        if v <= conventional_limit:
            rng = np.random.default_rng(1)
            t_conv = best_time(
                lambda f=f, p=p, rng=rng: sequential_centres(
                    rng, f.n_stones, p.domain.extent, float(f.g1.max())
                ),
                1 if v > 1e4 else repeats,
            )
        rows.append(
            {
                "volume_m3": v,
                "stones": f.n_stones,
                "grid_s": t_grid,
                "conventional_s": t_conv,
                "grid_stones_per_s": f.n_stones / t_grid,
            }
        )
        conv = "-" if t_conv is None else f"{t_conv:.4g}"
        print(
            f"V = {v:>9.4g} m^3  N = {f.n_stones:>7d}  grid {t_grid:.4g} s  "
            f"conventional {conv} s  ({f.n_stones / t_grid:.3g} stones/s)"
        )
    return rows


def plot(rows: list[dict], path: Path) -> None:
    from hailfem.plots import new_figure, save_figure

    fig, ax = new_figure()
    n = np.array([r["stones"] for r in rows])
    ax.loglog(n, [r["grid_s"] for r in rows], "o-", label="grid of cubes (hailfem)")
    conv = [(r["stones"], r["conventional_s"]) for r in rows if r["conventional_s"]]
    if conv:
        c = np.array(conv)
        ax.loglog(c[:, 0], c[:, 1], "s-", label="add one and check overlaps")
    ref = n / 1e6
    ax.loglog(n, ref, "k:", label="1 microsecond per stone")
    ax.set(
        xlabel="stones in the field",
        ylabel="generation time (s)",
        title="Field generation time (paper Fig. 8), 1 core",
    )
    ax.legend()
    save_figure(fig, path)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small volumes only (for CI)")
    a = ap.parse_args(argv)
    volumes = [80, 800, 8e3] if a.quick else [80, 800, 8e3, 8e4, 2.5e5, 1e6]
    rows = run(volumes, conventional_limit=1e6, repeats=3 if a.quick else 5)
    out = {"rows": rows, "machine": "see README (2 cores, 1 used)", "largest": rows[-1]}
    if not a.quick:
        (HERE / "results.json").write_text(json.dumps(out, indent=1) + "\n")
        plot(rows, HERE / "speed.png")
        lines = [
            "| volume (m^3) | stones | grid (s) | conventional (s) | grid stones/s |",
            "|---:|---:|---:|---:|---:|",
        ]
        for r in rows:
            conv = "-" if r["conventional_s"] is None else f"{r['conventional_s']:.3g}"
            lines.append(
                f"| {r['volume_m3']:.3g} | {r['stones']} | {r['grid_s']:.3g} | "
                f"{conv} | {r['grid_stones_per_s']:.3g} |"
            )
        (HERE / "table.md").write_text("\n".join(lines) + "\n")
    return out


if __name__ == "__main__":
    main()
