"""Shared command-line plumbing: bad input prints one clear line and exits 2, never a traceback."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Sequence

from nao_bt.errors import NaoBtError

EXIT_BAD_INPUT = 2


def run_main(main: Callable[[Sequence[str] | None], int], argv: Sequence[str] | None = None) -> int:
    """Call ``main(argv)``; turn a NaoBtError into a message on stderr and exit code 2.

    Args:
        main: the command's main function, returning its exit code.
        argv: arguments without the program name (None: sys.argv[1:]).

    Returns:
        The exit code to pass to sys.exit.
    """
    try:
        return main(argv)
    except NaoBtError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # Ctrl-C, or a StopRequested of SIGTERM/SIGHUP (nao_bt.cli.signals)
        print("interrupted", file=sys.stderr)
        return 128 + int(getattr(exc, "signum", signal.SIGINT))
