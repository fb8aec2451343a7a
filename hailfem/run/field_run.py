"""Stage 3: run every stone of many fields (deduplicated, cached, in parallel) and stitch.

Stones are keyed by what their force depends on (:meth:`StoneSpec.key`); stones with
equal keys run once, and a key already in the :class:`ResultStore` is not run again.
Finished stones are stored one by one as they complete, so an interrupted run resumes
where it stopped.  ParaView frames travel back with the stone's record and are written
by the caller, so they land in the caller's folder whatever machine ran the stone.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hailfem.atomic import atomic_write_bytes
from hailfem.field.model import Field
from hailfem.field.stats import summarise_field
from hailfem.locking import KeyLock
from hailfem.run.record import StoneRecord
from hailfem.run.schedule import longest_first
from hailfem.run.specs import field_stone_specs
from hailfem.run.store import ResultStore
from hailfem.run.task import run_stone_task
from hailfem.run.version import code_version
from hailfem.stitch import FieldHistory, stitch
from hailfem.stone.spec import StoneModel, StoneSpec

__all__ = ["FieldRunResult", "run_stones", "run_fields", "run_stone_task"]

_POLL_S = 0.2  # s between two looks at stones another run is computing


def run_stones(
    specs: Sequence[StoneSpec],
    executor: Executor,
    store: ResultStore,
    progress: bool | None = None,
    frames_root: Path | None = None,
    label: str = "stones",
    waited: list[str] | None = None,
    capacity: int | None = None,
    when_idle: Callable[[], None] | None = None,
) -> tuple[dict[str, StoneRecord], list[str]]:
    """Every distinct key of ``specs`` once: ``(records by key, keys run now)``.

    Missing keys go to ``executor`` (the most work first, :mod:`hailfem.run.schedule`), at
    most ``capacity`` at a time (default: the executor's workers); each record is stored as
    it arrives.  A key is run only while this run holds its lock
    (:meth:`ResultStore.lock`), so runs sharing a store compute each key once: a key
    another run is computing is skipped for the others, then taken from the store when that
    run has stored it (its key appended to ``waited``), or
    run here if that run stopped without it.  ``frames_root`` makes each key's ParaView
    frames land in ``frames_root/KEY`` (keys whose frames are missing are run again).
    ``when_idle`` is called at most once, the first time a worker has nothing left to take
    (work the caller will need next can use that core: the last stones run on fewer
    workers); never when every stone is handed out as the last one ends.
    """
    from hailfem.run.executors import executor_capacity

    unique: dict[str, StoneSpec] = {}
    for sp in specs:
        unique.setdefault(sp.key(), sp)

    def needs_frames(k: str) -> bool:
        return frames_root is not None and not (frames_root / k / "stone.pvd").exists()

    records: dict[str, StoneRecord] = {}
    todo: dict[str, StoneSpec] = {}
    for k, sp in unique.items():
        rec = None if needs_frames(k) else store.load(k)  # damaged: warned, removed, None
        if rec is None:
            todo[k] = sp
        else:
            records[k] = rec
    ran: list[str] = []
    waited = [] if waited is None else waited
    if todo:
        from tqdm import tqdm

        bar = tqdm(
            total=len(todo),
            unit="stone",
            desc=label,
            disable=(not progress) if progress is not None else None,
        )
        guard = threading.Lock()
        held: dict[str, KeyLock] = {}

        def keep(result: tuple[StoneRecord, dict | None]) -> None:
            rec, files = result
            with guard:
                if rec.key in records:
                    return
                if files is not None:
                    # frames first: a stored record whose frames are missing runs again
                    for name, data in files.items():
                        atomic_write_bytes(frames_root / rec.key / name, data, "ParaView frame")
                store.put(rec)
                records[rec.key] = rec
                lock = held.pop(rec.key, None)
                if lock is not None:
                    lock.release()  # after the put: a run waiting for it finds it stored
                bar.update(1)

        def store_record(fut) -> None:
            # runs as each stone finishes (at once for the serial executor, on the pool's
            # thread otherwise), so an interrupted run keeps every finished stone; a failed
            # put is raised again by the main loop's keep()
            if not fut.cancelled() and fut.exception() is None:
                with contextlib.suppress(Exception):
                    keep(fut.result())

        def reuse(k: str, rec: StoneRecord) -> None:
            with guard:
                records[k] = rec
                waited.append(k)
                bar.update(1)

        limit = capacity or executor_capacity(executor)
        queue = longest_first(todo)
        futures: dict = {}
        try:
            while queue or futures:
                for k in list(queue):
                    if len(futures) >= limit:
                        break
                    lock = store.lock(k)
                    if not lock.acquire():
                        continue  # another run is computing it: take others first
                    queue.remove(k)
                    rec = None if needs_frames(k) else store.load(k)
                    if rec is not None:  # another run finished it since we looked
                        lock.release()
                        reuse(k, rec)
                        continue
                    with guard:
                        held[k] = lock
                    ran.append(k)
                    fut = executor.submit(run_stone_task, todo[k], frames_root is not None)
                    fut.add_done_callback(store_record)
                    futures[fut] = k
                if when_idle is not None and not queue and len(futures) < limit:
                    when_idle()
                    when_idle = None
                if not futures:
                    if queue:  # every key left is being computed by another run
                        time.sleep(_POLL_S)
                    continue
                done, _ = wait(
                    futures, timeout=_POLL_S if queue else None, return_when=FIRST_COMPLETED
                )
                for fut in done:
                    del futures[fut]
                    keep(fut.result())  # raises the first failure; callbacks may lag
        finally:
            with guard:
                for lock in held.values():
                    lock.release()
                held.clear()
            bar.close()
    return {k: records[k] for k in unique}, ran


@dataclass(frozen=True)
class FieldRunResult:
    """A field's stones, their records and its stitched force history.

    ``keys[i]`` is stone ``i``'s key and ``records`` maps keys to records (equal stones
    share one); ``ran_now`` lists the keys this run simulated; ``from_other_runs`` the keys
    another run sharing the cache computed while this one waited for them; ``wall_time_s``
    is the wall time of the run that produced it (all fields of a study together).
    """

    field: Field
    specs: tuple[StoneSpec, ...]
    keys: tuple[str, ...]
    records: dict[str, StoneRecord]
    history: FieldHistory
    ran_now: tuple[str, ...]
    wall_time_s: float
    from_other_runs: tuple[str, ...] = ()

    @property
    def arrival(self) -> np.ndarray:
        """First contact of each stone (s), shape ``(N,)``."""
        return np.array([s.start for s in self.history.segments])

    @property
    def signal(self) -> str:
        """The filter of the force history (the default design signal)."""
        return self.history.filter_name

    def stone_records(self) -> list[StoneRecord]:
        """One record per stone, in the field's order."""
        return [self.records[k] for k in self.keys]

    def peaks(self, signal: str | None = None) -> np.ndarray:
        """Peak force (N) of every stone for ``signal`` (default: the history's filter)."""
        name = signal or self.signal
        return np.array([r.peak(name) for r in self.stone_records()])

    def to_dict(self) -> dict:
        """The field's summary: per-stone results, peak statistics, intervals, work skipped."""
        f = self.field
        filt = self.signal
        stones = []
        arrival = self.arrival
        segments = self.history.segments
        for i, (spec, k) in enumerate(zip(self.specs, self.keys, strict=True)):
            rec = self.records[k]
            s = rec.impact
            tang = segments[i].tangential
            stones.append(
                {
                    "index": i,
                    **spec.geometry(),
                    "arrival_ms": float(arrival[i] * 1e3),
                    "tangential_impulse_target_Ns": [0.0, 0.0]
                    if tang is None
                    else (tang.sum(axis=0) * rec.interval).tolist(),
                    "key": k,
                    "peak_force_kN": s.peak_force_kN,
                    "time_to_peak_ms": s.time_to_peak_ms,
                    "impulse_Ns": s.impulse_Ns,
                    "impulse_over_momentum": s.impulse_over_momentum,
                    "contact_duration_ms": s.contact_duration_ms,
                    "n_elements": s.n_elements,
                    "element_fates": s.element_fates,
                    "max_energy_balance_error": s.max_energy_balance_error,
                    "ran_now": k in self.ran_now,
                    "source": "surrogate" if rec.stone.get("predicted") else "fe",
                }
            )
        fs = summarise_field(f)
        # signals every stone has (a predicted stone has only the filtered one)
        names = [
            n
            for n in (stones[0]["peak_force_kN"] if stones else {})
            if all(n in s["peak_force_kN"] for s in stones)
        ]
        peaks = {name: _stats([s["peak_force_kN"][name] for s in stones]) for name in names}
        unique = list(dict.fromkeys(self.keys))
        fractions = [self.records[k].impact.model_fraction for k in unique]
        cycles_now = sum(self.records[k].impact.element_cycles for k in self.ran_now)
        interval = self.records[self.keys[0]].interval if self.keys else 1e-6
        _, total = self.history.on_grid(interval, filtered=True)
        _, e1 = self.history.on_grid(interval, component="e1")
        _, e2 = self.history.on_grid(interval, component="e2")
        return {
            "field": f.name,
            "n_stones": f.n_stones,
            "domain_m": [f.domain.length, f.domain.width, f.domain.height],
            "scene": scene_dict(f),
            "filter": filt,
            "peak_force_kN": peaks,
            "peak_force_definition": "per stone, the largest force of each named signal; "
            f"{filt} is the default design value",
            "field_history_peak_kN": float(total.max(initial=0.0) * 1e-3),
            "impulse_Ns": self.history.impulse(),
            "tangential_impulse_target_Ns": self.history.tangential_impulse().tolist(),
            "field_history_peak_tangential_kN": float(np.hypot(e1, e2).max(initial=0.0) * 1e-3),
            "tangential_definition": "friction force on the target along its frame's e1 and "
            "e2 (e1: the global X projected on the target), unfiltered bin means",
            "intervals_ms": [float(x) for x in fs.intervals * 1e3],
            "mean_interval_ms": fs.mean_interval * 1e3,
            "expected_interval_ms": fs.expected_interval * 1e3,
            "overlapping_impacts": self.history.overlapping_pairs(),
            "physics": self.records[self.keys[0]].impact.physics if self.keys else None,
            "validation": _validation(self.specs),
            "work": {
                "stones": f.n_stones,
                "unique_stone_keys": len(unique),
                "identical_stones_skipped": f.n_stones - len(unique),
                "keys_run_now": len(self.ran_now),
                "keys_from_cache": len(unique) - len(self.ran_now),
                "keys_from_other_runs": len(self.from_other_runs),
                "mean_model_fraction": float(np.mean(fractions)) if fractions else None,
                "element_cycles_run_now": cycles_now,
                "note": "half/quarter models run a model fraction of the full stone's elements",
            },
            "wall_time_s": self.wall_time_s,
            "code_version": code_version(),
            "stones": stones,
        }


def _validation(specs: Sequence[StoneSpec]) -> dict:
    from hailfem.report.status import RUN_SCOPES, speed_scopes, validation_summary

    slowest = min((s.speed for s in specs), default=None)
    return validation_summary(
        specs[0].model if specs else StoneModel(), (*RUN_SCOPES, "field", *speed_scopes(slowest))
    )


def scene_dict(f: Field) -> dict:
    """What the field's stones arrive from: fall-speed law, wind, target (JSON-ready)."""
    p = f.parameters
    d = {
        "target_normal": f.target.unit_normal.tolist(),
        "target_tilt_deg": f.target.tilt_deg,
        "stones_missing_the_target": f.n_missed,
    }
    if f.n_stones:
        d["normal_speed_m_per_s"] = _stats(f.normal_speed)
        d["tangential_speed_m_per_s"] = _stats(np.hypot(*f.tangential_velocity.T))
    if p is not None and p.fall_speed != "constant" and f.n_stones:
        from hailfem.field.fall_speed import fall_speed_law

        law = fall_speed_law(p.fall_speed)
        d["stones_outside_law_validity"] = law.out_of_range(law.diameter(f.g1, f.g2))
    if p is not None:
        d.update(
            fall_speed=p.fall_speed,
            altitude_m=p.altitude,
            wind={k: getattr(p.wind, k) for k in p.wind.__dataclass_fields__},
        )
    return d


def _stats(values: Sequence[float]) -> dict:
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {"max": None, "min": None, "mean": None}
    return {"max": float(v.max()), "min": float(v.min()), "mean": float(v.mean())}


def run_fields(
    fields: Sequence[Field],
    model: StoneModel,
    executor: Executor,
    store: ResultStore,
    progress: bool | None = None,
    frames_root: Path | None = None,
    label: str | None = None,
    when_idle: Callable[[], None] | None = None,
) -> list[FieldRunResult]:
    """Every stone of every field with the shared ``model``, each distinct key once, then
    each field's history stitched (:func:`hailfem.stitch.stitch`); ``when_idle`` as for
    :func:`run_stones`."""
    t0 = time.perf_counter()
    per_field = [(fld, field_stone_specs(fld, model)) for fld in fields]
    all_specs = [sp for _, specs in per_field for sp in specs]
    desc = label or (f"field {fields[0].name}" if len(fields) == 1 else f"{len(fields)} fields")
    waited: list[str] = []
    records, ran_now = run_stones(
        all_specs, executor, store, progress, frames_root, desc, waited=waited, when_idle=when_idle
    )
    wall = time.perf_counter() - t0
    results = []
    for fld, specs in per_field:
        keys = tuple(sp.key() for sp in specs)
        results.append(
            FieldRunResult(
                field=fld,
                specs=tuple(specs),
                keys=keys,
                records={k: records[k] for k in keys},
                history=stitch(
                    fld,
                    [records[k] for k in keys],
                    filter_name=model.settings.output.force_filter,
                ),
                ran_now=tuple(k for k in dict.fromkeys(keys) if k in ran_now),
                wall_time_s=wall,
                from_other_runs=tuple(k for k in dict.fromkeys(keys) if k in waited),
            )
        )
    return results
