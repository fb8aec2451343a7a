"""What each part of the element pass costs: ns per element-cycle with one part removed.

Each ablation is a copy of this checkout's ``hailfem`` with one textual change (asserted to
apply), run like ``run.py`` runs this code: the 50.8 mm sphere at 60.6 m/s, k = 20, full
model, no failure, one thread, best of ``--repeats`` runs in one process after a warm-up,
the copies alternating over ``--rounds``.  The ablated runs are wrong physics: only their
cost means anything.  A diagnosis for issue 17 item 3 (what a lean loop could drop), not a
check.

    python validation/solver_speed/ablation.py [--repeats 3] [--rounds 2]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]

BLOCK = "hailfem/fem/block.py"  # the element pass's state-independent arithmetic
NODAL = "hailfem/fem/models/nodal_pressure.py"

# name -> (file, the text replaced, its replacement): each removes one part of the pass
ABLATIONS = {
    "velocity gradient at the end of the step (no mid-step gradients)": (
        BLOCK,
        "        det_mid, gm = tet_gradients(\n"
        + "".join(
            f"            {c}{n} - half * {u}{n},\n"
            for n in range(4)
            for c, u in (("x", "u"), ("y", "v"), ("z", "w"))
        )
        + "        )\n",
        "        det_mid, gm = det_end, g\n",
    ),
    "no Hughes-Winget rotation of the deviator": (
        BLOCK,
        "        rxx, ryy, rzz, rxy, ryz, rzx = cayley_rotate(",
        "        rxx, ryy, rzz, rxy, ryz, rzx = _keep(",
    ),
    # the element loop's body goes; the nodes then carry no volume, so their pressure (a log
    # per node) is skipped as well
    "no nodal-pressure prepass (its element loop and nodal pressures)": (
        NODAL,
        "        a, b, c, d = conn[e, 0], conn[e, 1], conn[e, 2], conn[e, 3]\n"
        "        det = _det6(x, a, b, c, d)\n",
        "        continue\n"
        "        a, b, c, d = conn[e, 0], conn[e, 1], conn[e, 2], conn[e, 3]\n"
        "        det = _det6(x, a, b, c, d)\n",
    ),
}
# the helpers some ablations call instead (appended to the file they change)
KEEP = """

@njit(inline="always")
def _keep(sxx, syy, szz, sxy, syz, szx, wx, wy, wz):
    return sxx, syy, szz, sxy, syz, szx
"""

_BENCH = r"""
import sys
from hailfem.fem import SolverSettings
import hailfem.stone as st
n = int(sys.argv[1])
mk = lambda k: st.stone_spec(0.0508, speed=60.6, size_factor=k, symmetry="full",
                             settings=SolverSettings.of(failure="none"))
st.simulate_stone(mk(6))
print(min(st.simulate_stone(mk(20)).summary.ns_per_element_cycle for _ in range(n)))
"""


def make_copy(where: Path, change: tuple[str, str, str] | None) -> Path:
    from hailfem.validation import copy_code

    copy_code(ROOT, where)
    if change:
        path, old, new = change
        f = where / path
        text = f.read_text()
        assert text.count(old) == 1, f"ablation does not apply to {path}: {old[:40]!r}"
        text = text.replace(old, new)
        if "_keep(" in new:
            text += KEEP
        f.write_text(text)
    return where


def bench(copy: Path, repeats: int, cache: Path) -> float:
    env = {
        **os.environ,
        "PYTHONPATH": str(copy),
        "NUMBA_NUM_THREADS": "1",
        "HAILFEM_CACHE": str(cache),
    }
    out = subprocess.run(
        [sys.executable, "-c", _BENCH, str(repeats)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        cwd=copy,  # python -c puts the working directory first on the path
    )
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args(argv)
    from hailfem.validation import cpu_name, markdown_table, write_results

    variants = {"this code": None, **ABLATIONS}
    runs: dict[str, list[float]] = {n: [] for n in variants}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        copies = {n: make_copy(tmp / f"v{i}", c) for i, (n, c) in enumerate(variants.items())}
        for _ in range(a.rounds):
            for n, copy in copies.items():
                runs[n].append(bench(copy, a.repeats, tmp / "cache"))
                print(f"{n}: {runs[n][-1]:.1f} ns", flush=True)
    full = min(runs["this code"])
    rows = [[n, min(v), min(v) - full, (min(v) - full) / full] for n, v in runs.items()]
    res = {"cpu": cpu_name(), "repeats": a.repeats, "rounds": a.rounds, "runs_ns": runs}
    text = (
        "# What each part of the element pass costs (full 50.8 mm sphere, k = 20, no failure)\n\n"
        f"`python validation/solver_speed/ablation.py --repeats {a.repeats} --rounds "
        f"{a.rounds}` on {res['cpu']}; best of all runs, ns per element-cycle. The ablated runs "
        "compute wrong physics; only their cost is meant.\n\n"
        + markdown_table(["variant", "ns per element-cycle", "change ns", "change"], rows)
        + "\n"
    )
    write_results(HERE, res, text, stem="ablation")
    print(text)
    return res


if __name__ == "__main__":
    main()
