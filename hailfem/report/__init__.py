"""Reports an engineer can file: the design report of a study, and the validation status
every summary carries."""

from hailfem.report.design import write_design_report
from hailfem.report.status import missed_targets_line, validation_status, validation_summary

__all__ = [
    "missed_targets_line",
    "validation_status",
    "validation_summary",
    "write_design_report",
]
