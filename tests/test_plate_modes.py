"""The plate model: frequencies against exact and independent references, boundary
conditions, and the element's position independence."""

import numpy as np
import pytest
from skfem import BilinearForm, CellBasis, ElementTriArgyris, MeshTri
from skfem.helpers import dd, ddot

from hailfem.errors import UsageError
from hailfem.plate import Panel, PlateMaterial, assemble_plate, compute_modes, load_panel
from hailfem.plate.element import LocalArgyris
from hailfem.plate.modes import cut_off_for_modes, weyl_count
from hailfem.plate.navier import navier_frequencies
from hailfem.plate.presets import preset_names, quasi_isotropic_constants
from hailfem.plate.ritz import clamped_ritz

GLASS = PlateMaterial("glass", 70e9, 0.2, 2500.0)


def frequencies(panel, cells, n):
    model = assemble_plate(panel, max(panel.length_m, panel.width_m) / cells)
    return compute_modes(model, cut_off_for_modes(panel, 3 * n)).frequencies_hz[:n]


def test_simply_supported_frequencies_are_analytic():
    panel = Panel(0.6, 0.4, 0.003, GLASS, "SSSS")
    f = frequencies(panel, 8, 10)
    np.testing.assert_allclose(f, navier_frequencies(panel, 10), rtol=2e-4)


def test_clamped_frequencies_match_the_ritz_series():
    panel = Panel(0.5, 0.4, 0.003, GLASS, "CCCC")
    ritz, _ = clamped_ritz(panel, 16)
    np.testing.assert_allclose(frequencies(panel, 8, 8), ritz[:8], rtol=1e-3)
    # mixed edges sit between the all-simply-supported and all-clamped plates
    mixed = frequencies(Panel(0.5, 0.4, 0.003, GLASS, "CSCS"), 8, 1)[0]
    ss = frequencies(Panel(0.5, 0.4, 0.003, GLASS, "SSSS"), 8, 1)[0]
    assert ss < mixed < ritz[0]


def test_a_cantilever_has_no_rigid_mode_and_free_edges_soften():
    f_cfff = frequencies(Panel(0.5, 0.2, 0.003, GLASS, "CFFF"), 6, 3)
    f_cfcf = frequencies(Panel(0.5, 0.2, 0.003, GLASS, "CFCF"), 6, 3)
    assert f_cfff[0] > 0.1  # Hz: restrained
    assert np.all(f_cfff < f_cfcf)


def test_mode_count_follows_weyl():
    panel = Panel(0.8, 0.6, 0.003, GLASS, "SSSS")
    fc = cut_off_for_modes(panel, 120)
    model = assemble_plate(panel, 2 * np.pi / panel.wavenumber(2 * np.pi * fc) / 2)
    n = compute_modes(model, fc).count
    exact = int(np.sum(navier_frequencies(panel, 400) <= fc))
    assert n == exact
    assert abs(n / weyl_count(panel, 2 * np.pi * fc) - 1) < 0.15


def test_local_argyris_is_independent_of_where_the_mesh_sits():
    def stiffness(element, shift):
        mesh = MeshTri.init_tensor(np.linspace(0, 0.1, 9) + shift, np.linspace(0, 0.1, 9) + shift)
        return BilinearForm(lambda u, v, w: ddot(dd(u), dd(v))).assemble(
            CellBasis(mesh, element, intorder=6)
        )

    k0 = stiffness(LocalArgyris(), 0.0).toarray()
    drift_local = np.abs(stiffness(LocalArgyris(), 20.0).toarray() - k0).max() / np.abs(k0).max()
    try:
        drift_stock = (
            np.abs(stiffness(ElementTriArgyris(), 20.0).toarray() - k0).max() / np.abs(k0).max()
        )
    except np.linalg.LinAlgError:  # its global Vandermonde matrix is singular in floating point
        drift_stock = np.inf  # (seen on one CPU; on others it only loses digits)
    assert drift_local < 1e-9
    assert drift_stock > 100 * drift_local  # why hailfem ships its own basis


@pytest.mark.parametrize("edges", ["SFFF", "FFFF", "FSFF"])
def test_panels_that_can_move_are_refused(edges):
    with pytest.raises(UsageError, match="rigid body"):
        Panel(1.0, 1.0, 0.003, GLASS, edges)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"thickness_m": 0.0}, "thickness"),
        ({"thickness_m": -1e-3}, "thickness"),
        ({"length_m": 0.0}, "length"),
        ({"edges": "SSXS"}, "edge condition"),
        ({"edges": "SSS"}, "edge condition"),
        ({"thickness_m": 0.2}, "Kirchhoff"),
    ],
)
def test_bad_panels_name_the_value(kwargs, word):
    args = {"length_m": 1.0, "width_m": 1.0, "thickness_m": 0.003, "material": GLASS, **kwargs}
    with pytest.raises(UsageError, match=word):
        Panel(**args)


def test_edge_words_and_presets():
    assert Panel(1, 1, 0.003, GLASS, "clamped").edges == "CCCC"
    assert Panel(1, 1, 0.003, GLASS, "free,simply-supported,free,ss").edges == "FSFS"
    for name in preset_names():
        p = load_panel(name)
        assert p.material.source and p.thickness_m > 0
    # the quasi-isotropic equivalent of an isotropic "ply" is that material itself
    e, nu = quasi_isotropic_constants(70e9, 70e9, 70e9 / (2 * 1.25), 0.25)
    assert e == pytest.approx(70e9, rel=1e-12) and nu == pytest.approx(0.25, rel=1e-12)
