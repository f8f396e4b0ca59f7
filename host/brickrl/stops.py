"""How a command stops on a signal: Ctrl-C raises KeyboardInterrupt in the
main thread, and SIGTERM (once the CLI installs `on_sigterm`) raises
Terminated there, so every `with` block closes what it opened (a child
process, a temporary key folder, a log) on either. A command with
something to say about where it stopped raises Stopped with that line;
the CLI prints it and exits 130 (SIGINT) or 143 (SIGTERM).

May import nothing of the project (every layer may raise these)."""

from __future__ import annotations

import signal
from types import FrameType

EXIT_SIGINT = 128 + signal.SIGINT  # 130
EXIT_SIGTERM = 128 + signal.SIGTERM  # 143


class Terminated(BaseException):
    """SIGTERM, as KeyboardInterrupt is SIGINT: not an Exception, so no
    `except Exception` swallows it on the way out."""


class Stopped(BaseException):
    """A command stopped by a signal, with the one line to print."""

    def __init__(self, line: str, code: int) -> None:
        super().__init__(line)
        self.line, self.code = line, code


def exit_code(e: BaseException) -> int:
    return EXIT_SIGTERM if isinstance(e, Terminated) else EXIT_SIGINT


def on_sigterm(signum: int, frame: FrameType | None) -> None:
    raise Terminated()
