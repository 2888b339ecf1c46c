"""Shared command-line plumbing: bad input prints one clear line and exits 2, never a traceback."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

from nao_bt.errors import NaoBtError

EXIT_BAD_INPUT = 2
#: Longest error message printed, [characters] (the rest is cut, the line stays one line).
MESSAGE_CHARS = 2000


def one_line(message: str) -> str:
    """A message as a single line: line breaks become spaces, and it is cut to MESSAGE_CHARS."""
    text = " ".join(message.splitlines()).strip()
    return text if len(text) <= MESSAGE_CHARS else text[:MESSAGE_CHARS - 3] + "..."


def _argparse_error(self: argparse.ArgumentParser, message: str) -> NoReturn:
    """argparse's error(), as one line (no usage block): 'error: PROG: MESSAGE', exit 2."""
    self.exit(EXIT_BAD_INPUT, f"error: {self.prog}: {one_line(message)} (see --help)\n")


def run_main(main: Callable[[Sequence[str] | None], int], argv: Sequence[str] | None = None) -> int:
    """Call ``main(argv)``; turn a NaoBtError into one line on stderr and exit code 2.

    While ``main`` runs, a bad command-line option is also reported on one line (argparse's usage
    block is left out; --help still shows it).

    Args:
        main: the command's main function, returning its exit code.
        argv: arguments without the program name (None: sys.argv[1:]).

    Returns:
        The exit code to pass to sys.exit.
    """
    saved = argparse.ArgumentParser.error
    argparse.ArgumentParser.error = _argparse_error  # type: ignore[method-assign]
    try:
        return main(argv)
    except NaoBtError as exc:
        print(f"error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # Ctrl-C, or a StopRequested of SIGTERM/SIGHUP (nao_bt.cli.signals)
        print("interrupted", file=sys.stderr)
        return 128 + int(getattr(exc, "signum", signal.SIGINT))
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): stop quietly, as cat does
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # the interpreter's final flush must not fail again
        os.close(devnull)
        return 128 + int(signal.SIGPIPE)
    finally:
        argparse.ArgumentParser.error = saved  # type: ignore[method-assign]
