"""``hailfem compile`` compiles what the default physics runs."""

import json
import os
import subprocess
import sys

# in a fresh process: the time loop's compiled signatures (one per combination of model
# records; the element pass is compiled into it) after `hailfem compile`, then after a
# default stone of another shape, speed and mesh
PROBE = """
import json
from hailfem.cli import main
from hailfem.fem.loop import advance
from hailfem.stone import simulate_stone, stone_spec
assert main(["compile"]) == 0
after = len(advance.signatures)
simulate_stone(stone_spec(0.012, speed=60.0, size_factor=5))
again = len(advance.signatures)
print(json.dumps([after, again]))
"""


def test_compile_covers_the_default_physics(tmp_path):
    """A default stone run after ``hailfem compile`` finds its kernels compiled (loaded
    from numba's cache or compiled by the command): no new signature.  A compile step with
    other physics (another failure model, contact or volumetric model) fails this."""
    out = subprocess.run(
        [sys.executable, "-c", PROBE],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "HAILFEM_CACHE": str(tmp_path)},
    ).stdout
    after, again = json.loads(out.strip().splitlines()[-1])
    assert after == 1
    assert again == after
