"""Where the compiled time loop spends its time: samples per compiled function.

``perf record`` (software clock, no hardware counters needed) samples a process that runs
stones one after another on one thread with warm kernels; the samples taken inside the calls
of the compiled loop (each call timed: the solver's own time) are attributed to the
functions of the fused time loop's object code (numba's cached ``loop.advance`` object, the
one whose symbol the process ran: the time loop, the element pass, the block kinematics and
forces, inlined stages included) by that object's symbol table, or to the shared library
they fell in (``libm``: the log, log10, acos and cos the stages call).  Its default
stones are the paper's S0 field with the default options, the work field runs are made
of.  A diagnosis for issue 17 (what the next speed-up should aim at), not a check.

Needs Linux ``perf`` and binutils' ``nm``.

    python validation/solver_speed/profile.py [--stones 0,1,2,3,4,5] [--frequency 2000]
"""

from __future__ import annotations

import argparse
import bisect
import json
import os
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

# runs in the sampled process: each S0 stone twice (the first loads the kernels); every call
# of the compiled loop in the second is a window, on the monotonic clock perf stamps with
_CHILD = r"""
import json, sys, time
from hailfem.field.io import paper_field_s0
from hailfem.run.specs import field_stone_specs
from hailfem.stone.spec import StoneModel
from hailfem.stone.simulate import simulate_stone
import hailfem.fem.loop as loop
import hailfem.fem.solve as solve
specs = field_stone_specs(paper_field_s0(), StoneModel())
windows = []
def timed(*args):
    t0 = time.monotonic()
    code = loop.advance(*args)
    windows.append((t0, time.monotonic()))
    return code
out = []
for i in json.loads(sys.argv[1]):
    simulate_stone(specs[i])
    solve.advance, start = timed, len(windows)
    r = simulate_stone(specs[i])
    solve.advance = loop.advance
    s = r.summary
    out.append({"stone": i, "windows": windows[start:], "element_cycles": s.element_cycles,
                "solver_time_s": s.solver_time_s})
cres = next(iter(loop.advance.overloads.values()))
name = cres.fndesc.llvm_func_name
base = cres.library.get_pointer_to_function(name)
print(json.dumps({"stones": out, "advance": base, "symbol": name}))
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


def _functions(symbol: str) -> list[tuple[int, int, str]]:
    """``(offset from the time loop, size, name)`` of the functions in numba's cached object
    of ``loop.advance`` whose time-loop symbol is ``symbol`` (the one the sampled process
    ran: the cache keeps objects of earlier sources beside it)."""
    for path in sorted(FEM_CACHE.glob("loop.advance-*.nbc")):
        data = path.read_bytes()
        with tempfile.NamedTemporaryFile(suffix=".o") as obj:
            obj.write(data[data.find(b"\x7fELF") :])
            obj.flush()
            nm = subprocess.run(["nm", "-S", obj.name], capture_output=True, text=True)
        symbols = [line.split() for line in nm.stdout.splitlines()]
        symbols = [f for f in symbols if len(f) == 4 and f[2] in "TtWw"]
        loop_at = [int(f[0], 16) for f in symbols if f[3] == symbol]
        if loop_at:
            # one code section in these objects: symbol values are offsets in it
            return sorted(
                (int(f[0], 16) - loop_at[0], int(f[1], 16), _demangle(f[3])) for f in symbols
            )
    sys.exit("the time loop that ran is not in hailfem/fem/__pycache__: run a stone first")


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
            env={**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
        )
        info = json.loads(child.stdout.strip().splitlines()[-1])
        script = subprocess.run(
            ["perf", "script", "-i", str(data), "-F", "tid,time,ip,dso"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    functions = _functions(info["symbol"])
    base = info["advance"]
    start, end = min(o for o, _, _ in functions), max(o + s for o, s, _ in functions)
    windows = sorted(tuple(w) for s in info["stones"] for w in s["windows"])
    starts = [w[0] for w in windows]
    counts: Counter = Counter()
    for line in script.splitlines():
        f = line.split()
        if len(f) < 4:
            continue
        t = float(f[1].rstrip(":"))
        k = bisect.bisect_right(starts, t) - 1
        if k < 0 or t > windows[k][1]:
            continue
        ip = int(f[2], 16) - base
        if start <= ip < end:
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
        # each stone's calls of the loop, counted (their times are only the samples' filter)
        "stones": [
            {**{k: v for k, v in s.items() if k != "windows"}, "calls": len(s["windows"])}
            for s in info["stones"]
        ],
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
        f"{total} samples inside the compiled loop's calls ({solver:.2f} s, "
        f"{cycles:.3g} element-cycles, "
        f"{solver / cycles * 1e9:.1f} ns per element-cycle overall).  The shares are the "
        "measurement: the absolute times move with the state of a shared machine (compare "
        "them with validation/solver_speed's, run side by side).",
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
