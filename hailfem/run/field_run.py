"""Stage 3: run every stone of a field (deduplicated, cached, in parallel) and stitch.

Stones are keyed by what their force depends on (:meth:`StoneSpec.key`); stones with
equal keys run once, and a key already in the :class:`ResultStore` is not run again.
Finished stones are stored one by one as they complete, so an interrupted run
resumes where it stopped.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hailfem.field.model import Field
from hailfem.field.stats import summarise_field
from hailfem.run.record import StoneRecord, record_from_result
from hailfem.run.specs import field_stone_specs
from hailfem.run.store import ResultStore
from hailfem.run.version import code_version
from hailfem.stitch import FieldHistory, Segment
from hailfem.stone.spec import StoneSpec

__all__ = ["FieldRun", "run_field", "run_fields", "run_stone_task", "field_run_summary"]


def run_stone_task(spec: StoneSpec, frames_dir: str | None = None) -> StoneRecord:
    """Simulate one stone (in a worker); optionally write its ParaView frames."""
    from hailfem.fem.frames import FrameWriter
    from hailfem.stone.simulate import simulate_stone

    monitors = []
    if frames_dir is not None:
        monitors.append(FrameWriter(frames_dir, spec.settings.frame_interval or 1e-5))
    return record_from_result(spec.key(), simulate_stone(spec, monitors))


@dataclass
class FieldRun:
    """A field's stones, their records and its stitched force history."""

    field: Field
    specs: list[StoneSpec]
    keys: list[str]
    records: dict[str, StoneRecord]
    arrival: np.ndarray
    history: FieldHistory
    ran_now: list[str] = field(default_factory=list)
    wall_time: float = 0.0


def run_fields(
    fields: Sequence[Field],
    template: StoneSpec,
    executor: Executor,
    store: ResultStore,
    progress: bool | None = None,
    frames_root: Path | None = None,
    label: str | None = None,
) -> list[FieldRun]:
    """Every stone of every field with ``template``'s options, each distinct key once.

    All missing keys go to ``executor`` together (biggest stones first); each record is
    stored as it arrives.  ``frames_root`` makes each key write ParaView frames to
    ``frames_root/KEY`` (keys whose frames are missing are run again).
    """
    t0 = time.perf_counter()
    per_field = []
    unique: dict[str, StoneSpec] = {}
    for fld in fields:
        specs = field_stone_specs(fld, template)
        keys = [sp.key() for sp in specs]
        per_field.append((fld, specs, keys))
        unique.update(zip(keys, specs, strict=True))
    todo = {}
    for k, sp in unique.items():
        needs_frames = frames_root is not None and not (frames_root / k / "stone.pvd").exists()
        if needs_frames or not store.has(k):
            todo[k] = sp
    records: dict[str, StoneRecord] = {}
    if todo:
        from tqdm import tqdm

        desc = label or (f"field {fields[0].name}" if len(fields) == 1 else f"{len(fields)} fields")
        bar = tqdm(
            total=len(todo),
            unit="stone",
            desc=desc,
            disable=(not progress) if progress is not None else None,
        )
        lock = threading.Lock()

        def keep(rec: StoneRecord) -> None:
            with lock:
                if rec.key not in records:
                    store.put(rec)
                    records[rec.key] = rec
                    bar.update(1)

        def store_record(fut) -> None:
            # runs as each stone finishes (at once for the serial executor, on the pool's
            # thread otherwise), so an interrupted run keeps every finished stone
            if not fut.cancelled() and fut.exception() is None:
                keep(fut.result())

        futures = []
        try:
            for k, sp in sorted(todo.items(), key=lambda kv: -kv[1].g1):  # big ones first
                fut = executor.submit(
                    run_stone_task, sp, None if frames_root is None else str(frames_root / k)
                )
                fut.add_done_callback(store_record)
                futures.append(fut)
            for fut in as_completed(futures):
                keep(fut.result())  # raises the first failure; callbacks may lag as_completed
        finally:
            bar.close()
    wall = time.perf_counter() - t0
    runs = []
    for fld, specs, keys in per_field:
        for k in keys:
            if k not in records:
                records[k] = store.get(k)
        arrival = fld.contact_time
        segments = tuple(
            Segment(
                stone=i,
                start=float(arrival[i]),
                interval=records[k].interval,
                force=records[k].force,
                filtered=records[k].filtered,
            )
            for i, k in enumerate(keys)
        )
        filter_name = records[keys[0]].filter_name if keys else template.settings.force_filter
        runs.append(
            FieldRun(
                field=fld,
                specs=specs,
                keys=keys,
                records={k: records[k] for k in keys},
                arrival=arrival,
                history=FieldHistory(segments, filter_name),
                ran_now=[k for k in dict.fromkeys(keys) if k in todo],
                wall_time=wall,
            )
        )
    return runs


def run_field(
    fld: Field,
    template: StoneSpec,
    executor: Executor,
    store: ResultStore,
    progress: bool | None = None,
    frames_root: Path | None = None,
) -> FieldRun:
    """:func:`run_fields` for one field."""
    return run_fields([fld], template, executor, store, progress, frames_root)[0]


def _stats(values: Sequence[float]) -> dict:
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {"max": None, "min": None, "mean": None}
    return {"max": float(v.max()), "min": float(v.min()), "mean": float(v.mean())}


def field_run_summary(run: FieldRun) -> dict:
    """The field's summary: per-stone results, peak statistics, intervals, work skipped."""
    f = run.field
    filt = run.history.filter_name
    stones = []
    for i, (spec, k) in enumerate(zip(run.specs, run.keys, strict=True)):
        s = run.records[k].summary
        stones.append(
            {
                "index": i,
                "g1_mm": spec.g1 * 1e3,
                "g2_mm": spec.g2 * 1e3,
                "tilt_deg": float(np.degrees(spec.tilt)),
                "speed_m_per_s": spec.speed,
                "arrival_ms": float(run.arrival[i] * 1e3),
                "key": k,
                "peak_force_kN": s["peak_force_kN"],
                "time_to_peak_ms": s["time_to_peak_ms"],
                "impulse_Ns": s["impulse_Ns"],
                "impulse_over_momentum": s["impulse_over_momentum"],
                "contact_duration_ms": s["contact_duration_ms"],
                "symmetry": s["symmetry"],
                "n_elements": s["n_elements"],
                "eroded_fraction": s["eroded_fraction"],
                "max_energy_balance_error": s["max_energy_balance_error"],
                "ran_now": k in run.ran_now,
            }
        )
    fs = summarise_field(f)
    peaks = {
        name: _stats([s["peak_force_kN"][name] for s in stones])
        for name in (stones[0]["peak_force_kN"] if stones else {})
    }
    unique = len(set(run.keys))
    fractions = [run.records[k].summary["model_fraction"] for k in set(run.keys)]
    cycles_now = sum(run.records[k].summary["element_cycles"] for k in run.ran_now)
    t, total = (
        run.history.on_grid(run.records[run.keys[0]].interval, filtered=True)
        if run.keys
        else (np.zeros(1), np.zeros(1))
    )
    return {
        "field": f.name,
        "n_stones": f.n_stones,
        "domain_m": [f.domain.length, f.domain.width, f.domain.height],
        "filter": filt,
        "peak_force_kN": peaks,
        "peak_force_definition": "per stone, the largest force of each named signal; "
        f"{filt} is the default design value",
        "field_history_peak_kN": float(total.max() * 1e-3),
        "impulse_Ns": run.history.impulse(),
        "intervals_ms": [float(x) for x in fs.intervals * 1e3],
        "mean_interval_ms": fs.mean_interval * 1e3,
        "expected_interval_ms": fs.expected_interval * 1e3,
        "overlapping_impacts": run.history.overlapping_pairs(),
        "work": {
            "stones": f.n_stones,
            "unique_stone_keys": unique,
            "identical_stones_skipped": f.n_stones - unique,
            "keys_run_now": len(run.ran_now),
            "keys_from_cache": unique - len(run.ran_now),
            "mean_model_fraction": float(np.mean(fractions)) if fractions else None,
            "element_cycles_run_now": cycles_now,
            "note": "half/quarter models run a model fraction of the full stone's elements",
        },
        "wall_time_s": run.wall_time,
        "code_version": code_version(),
        "stones": stones,
    }
