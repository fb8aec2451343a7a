"""Where the compiled time loop spends its time: samples per compiled function.

``perf record`` (software clock, no hardware counters needed) samples a process that runs
stones one after another on one thread with warm kernels; the samples taken while each
stone's solver runs are attributed to the functions of the fused time loop's object code
(numba's cached ``loop.advance`` object: the time loop, the element pass, the block
kinematics and forces, inlined stages included) by the symbol table of that object, or to
the shared library they fell in (``libm``: the logarithms the stages call).  Its default
stones are the paper's S0 field with the default options, the work field runs are made
of.  A diagnosis for issue 17 (what the next speed-up should aim at), not a check.

Needs Linux ``perf`` and binutils' ``nm``.

    python validation/solver_speed/profile.py [--stones 0,1,2,3,4,5] [--frequency 2000]
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

from hailfem.validation import write_results

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
FEM_CACHE = ROOT / "hailfem" / "fem" / "__pycache__"

# runs in the sampled process: each S0 stone twice (the first loads the kernels), the solver
# window of the second on the monotonic clock perf stamps its samples with
_CHILD = r"""
import json, sys, time
from hailfem.field.io import paper_field_s0
from hailfem.run.specs import field_stone_specs
from hailfem.stone.spec import StoneModel
from hailfem.stone.simulate import simulate_stone
import hailfem.fem.loop as loop
specs = field_stone_specs(paper_field_s0(), StoneModel())
out = []
for i in json.loads(sys.argv[1]):
    simulate_stone(specs[i])
    r = simulate_stone(specs[i])
    t1 = time.monotonic()
    s = r.summary
    # the solver's own time is the end of the window; mesh reading and set-up come first
    out.append({"stone": i, "end": t1, "element_cycles": s.element_cycles,
                "solver_time_s": s.solver_time_s})
cres = next(iter(loop.advance.overloads.values()))
base = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
print(json.dumps({"stones": out, "advance": base}))
"""


def _demangle(sym: str) -> str:
    """``hailfem.fem.block.block_kinematics`` from numba's mangled symbol."""
    m = re.match(r"(?:cfunc\.)?_ZN(7cpython)?", sym)
    rest, parts = sym[m.end() :] if m else sym, []
    while rest and rest[0].isdigit():
        n = int(re.match(r"\d+", rest).group())
        k = len(str(n))
        parts.append(rest[k : k + n])
        rest = rest[k + n :]
    name = ".".join(parts) or sym[:40]
    return ("wrapper " if (m and m.group(1)) or sym.startswith("cfunc.") else "") + name


def _functions() -> list[tuple[int, int, str]]:
    """``(offset, size, name)`` of the functions in the cached object of ``loop.advance``."""
    files = sorted(FEM_CACHE.glob("loop.advance-*.nbc"), key=lambda p: p.stat().st_mtime)
    if not files:
        sys.exit("no cached loop.advance kernel in hailfem/fem/__pycache__: run a stone first")
    data = files[-1].read_bytes()
    start = data.find(b"\x7fELF")
    with tempfile.NamedTemporaryFile(suffix=".o") as obj:
        obj.write(data[start:])
        obj.flush()
        nm = subprocess.run(["nm", "-S", obj.name], capture_output=True, text=True, check=True)
    out = []
    for line in nm.stdout.splitlines():
        f = line.split()
        if len(f) == 4 and f[2] in "TtWw":
            out.append((int(f[0], 16), int(f[1], 16), _demangle(f[3])))
    return sorted(out)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stones", default="0,1,2,3,4,5", help="S0 stone indices (comma list)")
    ap.add_argument("--frequency", type=int, default=2000, help="samples per second")
    a = ap.parse_args(argv)
    for tool in ("perf", "nm"):
        if shutil.which(tool) is None:
            sys.exit(f"{tool} is not installed: this profile needs Linux perf and binutils")
    stones = [int(s) for s in a.stones.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        child = subprocess.run(
            [
                "perf",
                "record",
                "-q",
                "-k",
                "CLOCK_MONOTONIC",
                "-e",
                "cpu-clock",
                "-F",
                str(a.frequency),
                "-o",
                str(data),
                sys.executable,
                "-c",
                _CHILD,
                json.dumps(stones),
            ],
            capture_output=True,
            text=True,
            check=True,
            cwd=ROOT,
            env={**__import__("os").environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
        )
        info = json.loads(child.stdout.strip().splitlines()[-1])
        script = subprocess.run(
            ["perf", "script", "-i", str(data), "-F", "tid,time,ip,dso"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    functions = _functions()
    base = info["advance"]
    end = max(o + s for o, s, _ in functions)
    windows = [(s["end"] - s["solver_time_s"], s["end"]) for s in info["stones"]]
    counts: Counter = Counter()
    for line in script.splitlines():
        f = line.split()
        if len(f) < 4:
            continue
        t = float(f[1].rstrip(":"))
        if not any(t0 <= t <= t1 for t0, t1 in windows):
            continue
        ip = int(f[2], 16) - base
        if 0 <= ip < end:
            name = next(
                (n for o, s, n in functions if o <= ip < o + s), "loop object, between functions"
            )
        else:
            dso = f[3].strip("()")
            name = (
                Path(dso).name
                if dso.startswith("/") and ".so" in dso
                else f"other ({Path(dso).name})"
            )
        counts[name] += 1
    total = sum(counts.values())
    cycles = sum(s["element_cycles"] for s in info["stones"])
    solver = sum(s["solver_time_s"] for s in info["stones"])
    rows = [
        {
            "where": k,
            "samples": v,
            "share": v / total,
            "ns_per_element_cycle": v / total * solver / cycles * 1e9,
        }
        for k, v in counts.most_common()
    ]
    res = {
        "stones": info["stones"],
        "samples": total,
        "rows": rows,
        "solver_time_s": solver,
        "element_cycles": cycles,
    }
    lines = [
        "# Where the solver's time goes (the paper's S0 stones, crushed-ice default, one thread)",
        "",
        f"`python validation/solver_speed/profile.py --stones {a.stones} "
        f"--frequency {a.frequency}`: "
        f"{total} samples of the solver windows ({solver:.2f} s, {cycles:.3g} element-cycles, "
        f"{solver / cycles * 1e9:.1f} ns per element-cycle overall).",
        "",
        "| where | samples | share | ns per element-cycle |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {r['where']} | {r['samples']} | {r['share']:.1%} | {r['ns_per_element_cycle']:.1f} |"
        for r in rows
        if r["share"] >= 0.002
    ]
    write_results(HERE, res, "\n".join(lines) + "\n", stem="profile")
    print("\n".join(lines))
    return res


if __name__ == "__main__":
    main()
