"""The order stones run in (hailfem.run.schedule): largest estimated work first."""

import pytest

from hailfem.field.io import paper_field_s0
from hailfem.mesh.cache import mesh_stone
from hailfem.run.schedule import estimated_tet_steps, longest_first
from hailfem.run.specs import field_stone_specs
from hailfem.stone import MeshOptions, StoneModel, StoneSpec

# Graham's greedy list scheduling is within 4/3 of the best makespan when the work is
# known; the estimate must keep the paper's S0 within a tenth of the lower bound on two
# workers (measured at k = 10: 1.047), where ordering by diameter gives 1.16
MAKESPAN_BOUND = 1.10


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HAILFEM_CACHE", str(tmp_path / "cache"))


def greedy_makespan(work: list[float], order: list[int], workers: int = 2) -> float:
    """When the last of ``workers`` ends, each taking the next job of ``order`` when free."""
    load = [0.0] * workers
    for i in order:
        load[load.index(min(load))] += work[i]
    return max(load)


def test_s0_by_estimate_balances_two_workers_and_by_diameter_does_not():
    # every S0 stone runs at 100 m/s to the same time limit in g1/v at the same k: the same
    # number of steps, so the work is the meshed tet count
    specs = field_stone_specs(paper_field_s0(), StoneModel(mesh=MeshOptions(size_factor=10)))
    work = [float(len(mesh_stone(s.mesh_spec()).tets)) for s in specs]
    bound = max(sum(work) / 2, max(work))
    keys = {str(i): s for i, s in enumerate(specs)}
    by_estimate = [int(k) for k in longest_first(keys)]
    by_diameter = sorted(range(len(specs)), key=lambda i: -specs[i].g1)
    assert greedy_makespan(work, by_estimate) / bound <= MAKESPAN_BOUND
    assert greedy_makespan(work, by_diameter) / bound > MAKESPAN_BOUND


def test_estimate_scales_as_the_model_and_the_run():
    def sphere(g1=0.02, speed=50.0, **mesh):
        return StoneSpec(g1, 0.0, 0.0, speed, model=StoneModel(mesh=MeshOptions(**mesh)))

    w = estimated_tet_steps(sphere(symmetry="quarter"))
    # the half and the full model hold two and four times the quarter model's tets
    assert estimated_tet_steps(sphere(symmetry="half")) == pytest.approx(2 * w)
    assert estimated_tet_steps(sphere(symmetry="full")) == pytest.approx(4 * w)
    # twice the speed: half the run in the same step
    assert estimated_tet_steps(sphere(speed=100.0, symmetry="quarter")) == pytest.approx(w / 2)
    # at a fixed k the work does not depend on the size (steps and tets are scale-free)
    assert estimated_tet_steps(sphere(g1=0.04, symmetry="quarter")) == pytest.approx(w)
    # a flatter stone: fewer tets in proportion to its minor axis
    flat = StoneSpec(0.02, 0.01, 0.3, 50.0)
    assert estimated_tet_steps(flat) == pytest.approx(2 * w * 0.5)  # half model, minor/2
    # k^4: k^3 tets, k times the steps
    fine = sphere(size_factor=40, symmetry="quarter")
    assert estimated_tet_steps(fine) == pytest.approx(16 * w)


def test_when_idle_runs_once_when_a_worker_has_nothing_left(tmp_path):
    """Three stones on two slots: the first two run side by side, the third alone, and the
    hook fires once, when the third is handed out and a slot stays empty; on one slot
    (every stone handed out as the last ends) it never fires."""
    from field_helpers import tiny_field

    from hailfem.run import ResultStore, SerialExecutor
    from hailfem.run.field_run import run_stones

    specs = field_stone_specs(
        tiny_field(n=3, seed=4, name="three"), StoneModel(mesh=MeshOptions(size_factor=5))
    )
    for slots, want in ((2, 1), (1, 0)):
        calls: list[int] = []
        store = ResultStore(tmp_path / f"store{slots}")
        _, ran = run_stones(
            specs,
            SerialExecutor(),
            store,
            progress=False,
            capacity=slots,
            when_idle=lambda calls=calls: calls.append(1),
        )
        assert len(ran) == 3 and len(calls) == want
