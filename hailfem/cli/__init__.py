"""The ``hailfem`` command line: a thin argparse layer, one function per sub-command."""

from hailfem.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
