"""Command lines: run, learn, view, preview, tree, results (each a module with main(argv) and a console script cli())."""

from nao_bt.cli.common import EXIT_BAD_INPUT, run_main

__all__ = ["EXIT_BAD_INPUT", "run_main"]
