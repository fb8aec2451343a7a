"""Small bodies and runners shared by the solver tests (meshes stay small)."""

from __future__ import annotations

import numpy as np

from hailfem.fem.body import make_body
from hailfem.fem.material import Material
from hailfem.fem.monitors import Monitor
from hailfem.mesh.shapes import box_mesh

ELASTIC_1D = Material("elastic-nu0", youngs_modulus=10e9, poisson_ratio=0.0, density=1000.0)


def bar_body(length=0.04, side=0.004, n_side=2, n_len=20, material=ELASTIC_1D):
    """A bar standing on the plane along z (bottom at z = 0)."""
    p, t = box_mesh(side, side, length, n_side, n_side, n_len)
    return make_body(p, t, material.density)


class Recorder(Monitor):
    """Records a function of the run at every output interval."""

    def __init__(self, fn):
        self.fn = fn
        self.times, self.values = [], []

    def check(self, run):
        self.times.append(run.state.time)
        self.values.append(np.array(self.fn(run), dtype=float))
        return None
