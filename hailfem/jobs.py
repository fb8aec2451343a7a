"""Jobs: the pipeline end to end as library calls (the CLI only parses and prints).

``field_run_job``: one field through the solver, stitched, written.  ``study_job``: K
seeded fields through the solver, pooled statistics, written.  Both return typed
results; validation scripts and notebooks call the same functions.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from hailfem.atomic import atomic_write_text
from hailfem.options import option, validate_options

if TYPE_CHECKING:  # the solver stack is imported when a job runs, not when the CLI starts
    from hailfem.field.interference import InterferenceOptions
    from hailfem.field.model import Field, FieldParameters
    from hailfem.run.field_run import FieldRunResult
    from hailfem.stats.study import StudyStatistics
    from hailfem.stone.spec import StoneModel

__all__ = [
    "Runner",
    "StudyOptions",
    "StudyResult",
    "StudyRuns",
    "field_run_job",
    "study_job",
    "with_frames",
]


@dataclass(frozen=True)
class StudyOptions:
    """How many seeded fields a study draws and the forces it asks P(F > F0) for."""

    n_fields: int = option(
        10,
        integer=True,
        low=1,
        high=100_000,
        cli="--fields",
        label="fields",
        help="number of fields K",
    )
    seed: int = option(0, integer=True, low=0, cli="--seed", help="random seed")
    thresholds_kN: tuple[float, ...] = option(
        (1.0, 2.0, 3.0, 4.0),
        unit="kN",
        low=0.0,
        low_open=True,
        nargs="+",
        cli="--thresholds",
        label="threshold",
        help="forces F0 of the exceedance probabilities P(F > F0)",
    )

    def __post_init__(self) -> None:
        validate_options(self)


@dataclass(frozen=True)
class Runner:
    """Where stones run and where finished stones are kept.

    ``executor``: ``serial``, ``process`` (local pool of ``workers`` processes, default all
    cores) or ``dask`` (``scheduler`` address, or a local cluster); ``store``: the result
    cache folder (default ``$HAILFEM_CACHE/stones``); ``progress``: a bar (None: on a tty).
    """

    executor: str = "process"
    workers: int | None = None
    scheduler: str | None = None
    store: str | None = None
    progress: bool | None = None

    def executor_context(self):
        """The executor as a context manager (``with runner.executor_context() as ex``)."""
        from hailfem.run.executors import make_executor

        return make_executor(self.executor, self.workers, self.scheduler)

    def result_store(self):
        from hailfem.run.store import ResultStore

        return ResultStore(self.store)

    def run(
        self, fields, model: StoneModel, frames_root: Path | None = None, label=None, when_idle=None
    ):
        """Every stone of ``fields`` (:func:`hailfem.run.field_run.run_fields`); ``when_idle``
        is called at most once, when a worker first has nothing left to take."""
        from hailfem.run.field_run import run_fields

        with self.executor_context() as ex:
            return run_fields(
                fields,
                model,
                ex,
                self.result_store(),
                self.progress,
                frames_root,
                label,
                when_idle=when_idle,
            )


def with_frames(model: StoneModel, interval_s: float) -> StoneModel:
    """The same model writing ParaView frames every ``interval_s`` seconds."""
    s = model.settings.replace_group("output", frame_interval=interval_s)
    return replace(model, settings=s)


def field_run_job(
    field: Field,
    model: StoneModel,
    out: str | Path,
    runner: Runner | None = None,
    frame_interval_s: float | None = None,
    grid_interval_s: float | None = None,
    plot: bool = True,
    per_stone_csv: bool = False,
) -> FieldRunResult:
    """Run every stone of ``field`` and write ``out``: ``summary.json``, ``field.json``,
    the results store ``forces.nc`` + ``stones.csv`` (:mod:`hailfem.run.dataset`),
    ``field_force.png``; ``per_stone_csv`` adds ``stones/stone_XXXX.csv``;
    ``frame_interval_s`` adds the ParaView scene and every stone's deformation series;
    ``grid_interval_s`` a uniform ``field_force.csv``."""
    from hailfem.plots import warm_up_in_background
    from hailfem.run.output import claim_output_dir, write_field_outputs

    out = Path(out)
    runner = runner or Runner()
    claim_output_dir(out, field, model)
    frames_root = None
    if frame_interval_s is not None:
        model = with_frames(model, frame_interval_s)
        frames_root = out / "paraview" / "stones"
    # the plot's matplotlib import (about 1 s) runs on the first core the stones leave idle
    warming: list = []
    when_idle = (lambda: warming.append(warm_up_in_background())) if plot else None
    run = runner.run([field], model, frames_root, when_idle=when_idle)[0]
    for thread in warming:
        thread.join()  # the outputs are written after it, always in the same order
    options = {
        "field": field.name,
        "model": model.key_dict(),
        "frame_interval_s": frame_interval_s,
        "grid_interval_s": grid_interval_s,
    }
    write_field_outputs(run, out, grid_interval_s, plot, per_stone_csv, options)
    if frames_root is not None:
        from hailfem.scene import write_field_scene, write_frames_index

        write_field_scene(field, out / "paraview")
        write_frames_index(
            out / "paraview" / "frames.pvd",
            [
                (i, float(t), frames_root / k / "stone.pvd")
                for i, (t, k) in enumerate(zip(run.arrival, run.keys, strict=True))
            ],
        )
    return run


class StudyRuns(Sequence):
    """A study's field runs, made again when asked for (a study of 100,000 fields does not
    hold them): ``len``, indexing and iteration, ``chunk`` fields at a time (each time from
    the stone cache and the surrogate's plan, the same runs the study had)."""

    def __init__(self, n_fields: int, make: Callable[[int, int], list], chunk: int = 500):
        self._n, self._make, self._chunk = n_fields, make, chunk

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self._n))]
        j = i + self._n if i < 0 else i
        if not 0 <= j < self._n:
            raise IndexError(i)
        return self._make(j, j + 1)[0]

    def __iter__(self) -> Iterator:
        for a in range(0, self._n, self._chunk):
            yield from self._make(a, min(a + self._chunk, self._n))


@dataclass(frozen=True)
class StudyResult:
    """A study's field runs and their pooled statistics; ``surrogate``: what the surrogate
    did (None: every stone ran with FE); ``plate``: the panel stage (None: not run);
    ``counts``: the stone counts of :meth:`stone_counts` (None: counted from ``runs``).
    ``runs`` may be a :class:`StudyRuns`, made again as it is read."""

    seed: int
    model: StoneModel
    runs: Sequence[FieldRunResult]
    statistics: StudyStatistics
    surrogate: dict | None = None
    plate: dict | None = None
    counts: dict | None = None

    def stone_counts(self) -> dict:
        if self.counts is not None:
            return dict(self.counts)
        keys = {k for r in self.runs for k in r.keys}
        if self.surrogate is None:
            return {
                "stones": sum(len(r.keys) for r in self.runs),
                "distinct": len(keys),
                "fe": len(keys),
                "predicted": 0,
            }
        return {
            "stones": sum(len(r.keys) for r in self.runs),
            "distinct": len(keys),
            "fe": self.surrogate["fe_stones"],
            "predicted": self.surrogate["predicted_stones"],
        }

    def uses(self) -> tuple[str, ...]:
        """The validation scopes this study's numbers rest on."""
        from hailfem.report.status import RUN_SCOPES, speed_scopes

        speeds = (self.statistics.loads or {}).get("normal_speed_m_per_s") or {}
        return (
            *RUN_SCOPES,
            "field",
            *speed_scopes(speeds.get("min")),
            *(("surrogate",) if self.surrogate is not None else ()),
            *(("plate",) if self.plate is not None else ()),
        )

    def to_dict(self) -> dict:
        from hailfem.report.status import validation_summary

        return {
            **self.statistics.to_dict(),
            "seed": self.seed,
            "model": self.model.key_dict(),
            "validation": validation_summary(self.model, self.uses()),
            "stone_counts": self.stone_counts(),
            "surrogate": self.surrogate,
            "plate": self.plate,
        }


def plate_stage(runs, panel, options, out: Path, plot: bool = True) -> dict:
    """Every field's stitched loads on ``panel`` (one-way): per-field results in
    ``out/FIELD``, and the study's peak stresses and measured interference pooled."""
    from hailfem.plate import field_plate_response, study_interference
    from hailfem.plate.output import write_plate_outputs

    results = []
    for r in runs:
        res = field_plate_response(r.field, r.history, panel, options)
        write_plate_outputs(res, out / r.field.name, plots=plot, paraview=False)
        atomic_write_text(
            out / r.field.name / "plate_summary.json",
            json.dumps(res.to_dict(), indent=1, default=float) + "\n",
        )
        results.append(res)
    peaks = [res.response.peak_stress for res in results]
    return {
        "panel": panel.to_dict(),
        "per_field_peak_stress": peaks,
        "interference": study_interference(results),
        "note": results[0].notes[0] if results else "",
    }


def study_job(
    params: FieldParameters,
    model: StoneModel,
    out: str | Path,
    study: StudyOptions | None = None,
    runner: Runner | None = None,
    interference: InterferenceOptions | None = None,
    plot: bool = True,
    surrogate=None,
    plate=None,
    per_field_files: bool = False,
    chunk_fields: int = 500,
) -> StudyResult:
    """K seeded fields (field k is the same whatever K is) through the solver; writes
    ``study.json``, the results store ``forces.nc`` + ``stones.csv`` (every stone's and
    field's force history, :mod:`hailfem.run.dataset`), the study's plots and its design
    report to ``out``; ``per_field_files`` adds ``fields/`` (each field's JSON, CSV and
    summary).  ``surrogate`` (:class:`hailfem.surrogate.SurrogateOptions`):
    predict most stones; ``plate`` (``(Panel, PlateOptions)``): every field's loads on an
    elastic panel as a further stage (``out/plate/FIELD``, pooled in ``study.json``).

    The fields go through ``chunk_fields`` at a time (drawn, run or predicted, stitched,
    written to the store, added to the statistics, dropped), so memory does not grow with
    K beyond the few numbers per stone and field the statistics need
    (:mod:`hailfem.stats.streaming`); the results do not depend on ``chunk_fields``."""
    from hailfem.atomic import output_dir
    from hailfem.field import save_field
    from hailfem.field.generate import generate_field
    from hailfem.run.dataset import StoreWriter
    from hailfem.stats.streaming import StudyAccumulator

    out = output_dir(out)  # a bad --out stops before any stone runs
    study = study or StudyOptions()
    runner = runner or Runner()
    if chunk_fields < 1:
        raise ValueError(f"chunk_fields = {chunk_fields}: at least 1 field a chunk")
    n_fields = study.n_fields

    def field_at(k: int) -> Field:
        return generate_field(params, study.seed, k)

    options = {
        "study": study,
        "field_parameters": params,
        "model": model.key_dict(),
        "surrogate": surrogate,
        "interference": interference,
        "plate": None if plate is None else plate[0].to_dict(),
    }
    acc = StudyAccumulator(study.thresholds_kN, interference)
    counts = {"stones": 0, "distinct": 0, "fe": 0, "predicted": 0}
    seen: set[str] = set()  # distinct keys (a study without the surrogate, which is small)

    def take(runs, writer) -> None:
        for r in runs:
            writer.add_run(r)
            acc.add(r)
            counts["stones"] += len(r.keys)
            if surrogate is None:
                seen.update(r.keys)
            if per_field_files:
                save_field(r.field, out / "fields" / f"{r.field.name}.json")
                atomic_write_text(
                    out / "fields" / f"{r.field.name}.summary.json",
                    json.dumps(r.to_dict(), indent=1, default=float) + "\n",
                )

    chunks = [(a, min(a + chunk_fields, n_fields)) for a in range(0, n_fields, chunk_fields)]
    sur_info = None
    if surrogate is None:
        from hailfem.run.field_run import run_fields

        store = runner.result_store()
        with runner.executor_context() as ex, StoreWriter(out, options, "study") as w:
            for a, b in chunks:
                label = None if len(chunks) == 1 else f"fields {a}-{b - 1} of {n_fields}"
                fields = [field_at(k) for k in range(a, b)]
                take(run_fields(fields, model, ex, store, runner.progress, None, label), w)
        counts.update(distinct=len(seen), fe=len(seen))
        again = Runner("serial", store=runner.store, progress=False)

        def make(a: int, b: int) -> list:
            return again.run([field_at(k) for k in range(a, b)], model)
    else:
        from tqdm import tqdm

        from hailfem.surrogate.study import plan_surrogate

        with runner.executor_context() as ex:
            plan = plan_surrogate(
                field_at,
                n_fields,
                model,
                ex,
                runner.result_store(),
                surrogate,
                runner.progress,
                thresholds_N=[f * 1e3 for f in study.thresholds_kN],
            )
        bar = tqdm(
            total=n_fields,
            unit="field",
            desc="fields",
            disable=(not runner.progress) if runner.progress is not None else None,
        )
        with bar, StoreWriter(out, options, "study") as w:
            for a, b in chunks:
                take(plan.field_runs(a, b), w)
                bar.update(b - a)
        plan.wall_time_s = time.perf_counter() - plan.t0
        sur_info = plan.to_dict()
        counts.update(
            distinct=len(plan.stones),
            fe=sur_info["fe_stones"],
            predicted=sur_info["predicted_stones"],
        )
        make = plan.field_runs
    stats = acc.finish()
    runs = StudyRuns(n_fields, make, chunk_fields)
    plate_info = None if plate is None else plate_stage(runs, *plate, out / "plate", plot)
    result = StudyResult(
        seed=study.seed,
        model=model,
        runs=runs,
        statistics=stats,
        surrogate=sur_info,
        plate=plate_info,
        counts=counts,
    )
    atomic_write_text(
        out / "study.json", json.dumps(result.to_dict(), indent=1, default=float) + "\n"
    )
    if plot:
        from hailfem.plots.field_plots import plot_interference
        from hailfem.stats.plots import (
            plot_exceedance,
            plot_peak_distribution,
            plot_study_convergence,
        )

        plot_peak_distribution(stats, out / "peak_distribution.png")
        plot_exceedance(stats, out / "exceedance.png")
        plot_study_convergence(stats, out / "convergence.png")
        plot_interference(stats.interference, out / "interference.png")
        from hailfem.report import write_design_report

        write_design_report(result, params, out)
    return result
