"""The paper's S0 field (six stones, 8.8-15.5 mm, 100 m/s, k = 20) end to end on this machine.

Three timings of ``hailfem field run`` in a fresh process with the default options (process
pool over all cores): cold (empty mesh and stone caches), meshes cached (empty stone
store, as for a new set of solver options), and everything cached.  Design target: under
30 s cold on 2 cores.

    python validation/field_S0_speed/run.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def timed(cmd, env) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def main(argv=None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = {**os.environ, "HAILFEM_CACHE": str(tmp / "cache")}
        base = [sys.executable, "-m", "hailfem", "field", "run", "--no-progress"]
        cold = timed(base + ["--out", str(tmp / "a")], env)
        meshes = timed(base + ["--out", str(tmp / "b"), "--store", str(tmp / "other")], env)
        cached = timed(base + ["--out", str(tmp / "c")], env)
        summary = json.loads((tmp / "a" / "summary.json").read_text())
    res = {
        "cold_s": cold,
        "meshes_cached_s": meshes,
        "all_cached_s": cached,
        "cores": os.cpu_count(),
        "stones": summary["n_stones"],
        "elements": [s["n_elements"] for s in summary["stones"]],
        "symmetry": [s["symmetry"] for s in summary["stones"]],
        "peak_force_kN": summary["peak_force_kN"][summary["filter"]],
        "filter": summary["filter"],
        "target_s": 30.0,
    }
    (HERE / "results.json").write_text(json.dumps(res, indent=1) + "\n")
    print(
        f"S0 end to end on {os.cpu_count()} cores: cold {cold:.1f} s, meshes cached "
        f"{meshes:.1f} s, all cached {cached:.1f} s (target 30 s)"
    )
    return res


if __name__ == "__main__":
    main()
