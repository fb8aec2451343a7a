"""Stage 3: many stones (deduplicated, cached, on an executor) stitched into fields.

The names below are imported on first use (PEP 562): a process-pool worker that imports
:mod:`hailfem.run.task` to run one stone then loads the stone's own stack, not the field,
statistics and output modules of the process that hands out the stones.
"""

from __future__ import annotations

from hailfem.lazy import lazy_names

_WHERE = {
    "EXECUTORS": "executors",
    "SerialExecutor": "executors",
    "make_executor": "executors",
    "FieldRunResult": "field_run",
    "run_fields": "field_run",
    "run_stones": "field_run",
    "run_stone_task": "task",
    "claim_output_dir": "output",
    "plot_field_history": "output",
    "write_field_outputs": "output",
    "StoneRecord": "record",
    "record_from_result": "record",
    "field_stone_specs": "specs",
    "ResultStore": "store",
    "code_version": "version",
    "source_version": "version",
}

__all__ = sorted(_WHERE)


__getattr__, __dir__ = lazy_names(__name__, _WHERE, globals())
