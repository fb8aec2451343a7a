"""Entry point: ``main(argv=None)`` parses, dispatches and maps errors to exit codes.

Exit codes (each failure is one line on stderr, no traceback):

- 0 success (also when the reader of the output went away: ``hailfem field show | head``)
- 2 bad input: a value out of range, an unreadable or malformed file, an ``--out`` that
  names a file or a folder that cannot be created
- 3 a simulation stopped as unstable (the message says where)
- 4 a file could not be written (full disk, no permission, read-only file system): the
  message names the path; finished stones are kept in the cache and a rerun resumes
- 130 interrupted (Ctrl-C); finished stones are kept and a rerun resumes

Our warnings (:class:`hailfem.errors.HailfemWarning`, e.g. a damaged cache entry that is
computed again) are one line each, ``hailfem: warning: ...``.
"""

from __future__ import annotations

import contextlib
import os
import sys
import warnings
from collections.abc import Iterator, Sequence

from hailfem import __version__
from hailfem.cli import compile as compile_cmd
from hailfem.cli import field as field_cmd
from hailfem.cli import fragility as fragility_cmd
from hailfem.cli import plate as plate_cmd
from hailfem.cli import standard as standard_cmd
from hailfem.cli import stone as stone_cmd
from hailfem.cli import study as study_cmd
from hailfem.cli import surrogate as surrogate_cmd
from hailfem.cli import validate as validate_cmd
from hailfem.cli.args import OneLineParser
from hailfem.cli.config import add_config_options, expand_config, write_config
from hailfem.errors import OutputError, SimulationError, UsageError, one_line_format

__all__ = ["build_parser", "main"]

COMMANDS = [
    field_cmd,
    stone_cmd,
    study_cmd,
    surrogate_cmd,
    validate_cmd,
    plate_cmd,
    fragility_cmd,
    standard_cmd,
    compile_cmd,
]


def build_parser() -> OneLineParser:
    """The full ``hailfem`` parser."""
    p = OneLineParser(
        prog="hailfem",
        description="Random hail fields and explicit FE impacts of hailstones on a rigid target. "
        "Units on the command line: mm for stone sizes, m for domains, m/s, degrees, ms and kN "
        "in reports; SI inside.",
    )
    p.add_argument("--version", action="version", version=f"hailfem {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for mod in COMMANDS:
        mod.register(sub)
    add_config_options(p)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    try:
        argv = expand_config(parser, argv)  # --config FILE.toml: its options, then the user's
    except UsageError as e:
        print(f"hailfem: error: {e}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    try:
        with _one_line_warnings():
            code = int(args.func(args) or 0)
            if code == 0:
                write_config(parser, argv, args)  # the resolved config.toml beside the results
        sys.stdout.flush()  # a closed pipe shows here, not as an error at exit
        return code
    except BrokenPipeError:
        _silence_stdout()
        return 0
    except OutputError as e:
        print(f"hailfem: error: {e} (finished stones are kept; rerun to resume)", file=sys.stderr)
        return 4
    except UsageError as e:
        print(f"hailfem: error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"hailfem: simulation stopped: {e}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("hailfem: interrupted; finished stones are kept and a rerun resumes", file=sys.stderr)
        return 130


@contextlib.contextmanager
def _one_line_warnings() -> Iterator[None]:
    """Our warnings as one line, ``hailfem: warning: MESSAGE`` (others as Python prints them)."""
    original = warnings.formatwarning
    warnings.formatwarning = one_line_format(original)
    try:
        yield
    finally:
        warnings.formatwarning = original


def _silence_stdout() -> None:
    """The reader of stdout went away: point stdout at /dev/null so that nothing more (the
    flush at exit included) fails, the usual recipe for ``| head``."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # no real file descriptor (captured)
        pass
