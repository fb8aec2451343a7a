"""Command-line options for the stone mesh and every solver setting, with units."""

from __future__ import annotations

import argparse

from hailfem.cli.args import number
from hailfem.fem.material import Material
from hailfem.fem.settings import CONTACT_MODES, FAILURE_MODES, VOLUMETRIC_MODES, SolverSettings

__all__ = ["add_solver_options", "settings_from_args", "material_from_args", "mesh_kwargs"]

_D = SolverSettings()


def add_solver_options(p: argparse.ArgumentParser) -> None:
    """Mesh, material and solver options (defaults from :class:`SolverSettings`)."""
    m = p.add_argument_group("mesh")
    m.add_argument(
        "--size-factor",
        "-k",
        type=number(4, 200),
        default=20.0,
        help="element size = g1 / k (default 20, the paper's)",
    )
    m.add_argument(
        "--pole-refinement",
        type=number(0.02, 1.0),
        default=None,
        metavar="RATIO",
        help="element size at the impact pole as a fraction of g1/k (default: uniform mesh)",
    )
    m.add_argument(
        "--pole-radius",
        type=number(0, 0.5, low_open=True),
        default=0.15,
        help="radius of the refined zone as a fraction of g1 (default 0.15)",
    )
    m.add_argument(
        "--symmetry",
        choices=("auto", "full", "half", "quarter"),
        default="auto",
        help="model: auto = quarter for spheres and upright stones, half otherwise",
    )
    s = p.add_argument_group("material and solver")
    s.add_argument(
        "--material",
        default="tippmann2013",
        help="material preset or JSON file (default tippmann2013: the paper's ice)",
    )
    s.add_argument(
        "--failure",
        choices=FAILURE_MODES,
        default=_D.failure,
        help=f"tensile failure treatment (default {_D.failure})",
    )
    s.add_argument(
        "--failure-delay",
        type=number(0, 1000, unit="us"),
        default=_D.failure_delay * 1e6,
        help="microseconds the tension must persist before failure "
        f"(default {_D.failure_delay * 1e6:g})",
    )
    s.add_argument(
        "--distortion-erosion",
        type=number(0, 0.9),
        default=_D.distortion_erosion,
        help="erode elements whose stable step falls below this fraction of the "
        f"initial step (default {_D.distortion_erosion:g})",
    )
    s.add_argument(
        "--safety-factor",
        type=number(0, 2, low_open=True),
        default=_D.safety_factor,
        help=f"time step / stable step (default {_D.safety_factor:g})",
    )
    s.add_argument(
        "--contact",
        choices=CONTACT_MODES,
        default=_D.contact,
        help=f"node-to-plane contact (default {_D.contact})",
    )
    s.add_argument(
        "--penalty-scale",
        type=number(0, 1, low_open=True),
        default=_D.penalty_scale,
        help=f"penalty stiffness k = scale * m / dt0^2 per node (default {_D.penalty_scale:g})",
    )
    s.add_argument(
        "--contact-damping",
        type=number(0, 2),
        default=_D.contact_damping,
        help=f"fraction of critical contact damping (default {_D.contact_damping:g})",
    )
    s.add_argument(
        "--friction",
        type=number(0, 2),
        default=_D.friction,
        help=f"Coulomb friction coefficient (default {_D.friction:g})",
    )
    s.add_argument(
        "--bulk-viscosity",
        type=number(0, 10),
        nargs=2,
        metavar=("QUAD", "LIN"),
        default=[_D.bulk_viscosity_quadratic, _D.bulk_viscosity_linear],
        help="quadratic and linear bulk viscosity coefficients (default 1.5 0.06)",
    )
    s.add_argument(
        "--volumetric",
        choices=VOLUMETRIC_MODES,
        default=_D.volumetric,
        help="pressure from averaged nodal volumes (locking-free) or per element",
    )
    s.add_argument(
        "--output-interval",
        type=number(0.001, 1000, unit="us"),
        default=_D.output_interval * 1e6,
        help=f"resampled force interval in microseconds (default {_D.output_interval * 1e6:g})",
    )
    s.add_argument(
        "--filter",
        default=_D.force_filter,
        help=f"force filter: raw, meanNus, butterK-FkHz, cfcN (default {_D.force_filter})",
    )
    s.add_argument(
        "--end-time-factor",
        type=number(0, 1e4, low_open=True),
        default=_D.end_time_factor,
        help=f"time limit as a multiple of g1/v0 (default {_D.end_time_factor:g})",
    )
    s.add_argument(
        "--quiet-time-factor",
        type=number(0, 10),
        default=_D.quiet_time_factor,
        help=f"end after zero force for this multiple of g1/v0 (default {_D.quiet_time_factor:g})",
    )
    s.add_argument(
        "--energy-limit",
        type=number(0, 10, low_open=True),
        default=_D.energy_limit,
        help=f"largest energy balance error as a fraction of the initial energy (default "
        f"{_D.energy_limit:g})",
    )
    s.add_argument(
        "--gravity",
        type=number(0, 1000, unit="m/s^2"),
        default=_D.gravity,
        help=f"gravity in m/s^2 (default {_D.gravity:g})",
    )


def settings_from_args(
    a: argparse.Namespace, frame_interval: float | None = None
) -> SolverSettings:
    """The :class:`SolverSettings` the options describe."""
    return SolverSettings(
        failure=a.failure,
        failure_delay=a.failure_delay * 1e-6,
        distortion_erosion=a.distortion_erosion,
        safety_factor=a.safety_factor,
        contact=a.contact,
        penalty_scale=a.penalty_scale,
        contact_damping=a.contact_damping,
        friction=a.friction,
        bulk_viscosity_quadratic=a.bulk_viscosity[0],
        bulk_viscosity_linear=a.bulk_viscosity[1],
        volumetric=a.volumetric,
        output_interval=a.output_interval * 1e-6,
        force_filter=a.filter,
        end_time_factor=a.end_time_factor,
        quiet_time_factor=a.quiet_time_factor,
        energy_limit=a.energy_limit,
        gravity=a.gravity,
        frame_interval=frame_interval,
    )


def material_from_args(a: argparse.Namespace) -> Material:
    return Material.load(a.material)


def mesh_kwargs(a: argparse.Namespace) -> dict:
    return {
        "size_factor": a.size_factor,
        "pole_size_ratio": a.pole_refinement,
        "pole_radius": a.pole_radius,
        "symmetry": a.symmetry,
    }
