"""Argument types that reject bad values with the allowed range in one line."""

from __future__ import annotations

import argparse
from collections.abc import Callable

from hailfem.errors import UsageError, check_range

__all__ = ["number", "integer", "OneLineParser"]


def number(
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> Callable[[str], float]:
    """An argparse ``type`` for a float in a range."""

    def parse(text: str) -> float:
        try:
            return check_range(
                "value", text, low, high, low_open=low_open, high_open=high_open, unit=unit
            )
        except UsageError as e:
            raise argparse.ArgumentTypeError(str(e).removeprefix("value = ")) from None

    parse.__name__ = "number"
    return parse


def integer(low: int | None = None, high: int | None = None) -> Callable[[str], int]:
    """An argparse ``type`` for an integer in a range."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        try:
            check_range("value", v, low, high)
        except UsageError as e:
            raise argparse.ArgumentTypeError(str(e).removeprefix("value = ")) from None
        return v

    parse.__name__ = "integer"
    return parse


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are a single line and exit status 2."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")
