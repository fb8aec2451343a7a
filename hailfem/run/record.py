"""A finished stone in compact form: what the field stage needs, nothing more."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass

import numpy as np

from hailfem.stone.simulate import StoneResult

__all__ = ["StoneRecord", "record_from_result"]


@dataclass(frozen=True)
class StoneRecord:
    """Force history of one stone key (SI): bin means ``force`` (M,) and ``filtered`` (M,)
    through ``filter_name`` at ``interval`` s, bins starting at first contact (t = 0);
    ``summary`` as :func:`hailfem.fem.solve.impact_summary` plus the stone's spec."""

    key: str
    interval: float
    force: np.ndarray
    filtered: np.ndarray
    filter_name: str
    summary: dict

    def to_bytes(self) -> bytes:
        buf = io.BytesIO()
        np.savez_compressed(
            buf,
            force=self.force,
            filtered=self.filtered,
            meta=np.frombuffer(
                json.dumps(
                    {
                        "key": self.key,
                        "interval": self.interval,
                        "filter_name": self.filter_name,
                        "summary": self.summary,
                    },
                    default=float,
                ).encode(),
                dtype=np.uint8,
            ),
        )
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> StoneRecord:
        with np.load(io.BytesIO(data)) as z:
            meta = json.loads(z["meta"].tobytes().decode())
            return cls(
                key=meta["key"],
                interval=float(meta["interval"]),
                force=z["force"].copy(),
                filtered=z["filtered"].copy(),
                filter_name=meta["filter_name"],
                summary=meta["summary"],
            )


def record_from_result(key: str, result: StoneResult) -> StoneRecord:
    imp = result.impact
    summary = json.loads(json.dumps(result.summary, default=float))
    return StoneRecord(
        key=key,
        interval=imp.interval,
        force=imp.force.copy(),
        filtered=imp.force_filtered.copy(),
        filter_name=imp.filter_name,
        summary=summary,
    )
