"""Stage 2b: the explicit Lagrangian FE impact solver (numba kernels over plain arrays)."""

from hailfem.fem.body import FIX_X, FIX_Y, FIX_Z, Body, lumped_mass_skfem, make_body
from hailfem.fem.frames import FrameWriter, frame_mesh, write_pvd
from hailfem.fem.material import Material, yield_ratio
from hailfem.fem.monitors import EndWhenDone, EnergyBalance, Monitor, ProgressBar, Run
from hailfem.fem.settings import CONTACT_MODES, FAILURE_MODES, VOLUMETRIC_MODES, SolverSettings
from hailfem.fem.signals import apply_filter, cumulative_impulse, parse_filter, resample_force
from hailfem.fem.solve import ImpactResult, impact_summary, simulate
from hailfem.fem.state import SolverState, build_state, reference_time_step

__all__ = [
    "CONTACT_MODES",
    "FAILURE_MODES",
    "FIX_X",
    "FIX_Y",
    "FIX_Z",
    "VOLUMETRIC_MODES",
    "Body",
    "EndWhenDone",
    "EnergyBalance",
    "FrameWriter",
    "ImpactResult",
    "Material",
    "Monitor",
    "ProgressBar",
    "Run",
    "SolverSettings",
    "SolverState",
    "apply_filter",
    "build_state",
    "cumulative_impulse",
    "frame_mesh",
    "impact_summary",
    "lumped_mass_skfem",
    "make_body",
    "parse_filter",
    "reference_time_step",
    "resample_force",
    "simulate",
    "write_pvd",
    "yield_ratio",
]
