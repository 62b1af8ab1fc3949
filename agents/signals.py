"""SIGTERM handled as Ctrl-C: what a batch scheduler, ``timeout`` or ``kill`` sends stops a
run the way Ctrl-C does (the state saved, one line, ``--resume`` continues), with the
shell's exit status 128 + 15 = 143 instead of 130.

:func:`terminate_as_interrupt` (installed by the CLI for the length of a command) turns
SIGTERM into :class:`Terminated`, a ``KeyboardInterrupt``: every ``except
KeyboardInterrupt`` of training and campaigns handles both. :func:`signals_ignored`
holds both signals off while a state is written, and makes worker processes started in
it ignore them (their parent decides; it stops them itself).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

#: Exit statuses of an interrupted command: Ctrl-C (SIGINT) and SIGTERM, as a shell reports
#: a process killed by them (128 + the signal number).
EXIT_SIGINT = 128 + int(signal.SIGINT)
EXIT_SIGTERM = 128 + int(signal.SIGTERM)
#: The signals that interrupt a run.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C's KeyboardInterrupt would be."""


def exit_status(exc: BaseException) -> int:
    """The exit status of a command stopped by ``exc`` (143 for SIGTERM, 130 for Ctrl-C)."""
    return EXIT_SIGTERM if isinstance(exc, Terminated) or getattr(exc, "terminated", False) \
        else EXIT_SIGINT


def _raise_terminated(signum, frame):
    raise Terminated(f"terminated (signal {signum})")


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` in the main thread (elsewhere,
    or where SIGTERM is ignored, nothing changes)."""
    if threading.current_thread() is not threading.main_thread() \
            or signal.getsignal(signal.SIGTERM) == signal.SIG_IGN:
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def signals_ignored() -> Iterator[None]:
    """Ignore Ctrl-C and SIGTERM within the block: a state being written must not be cut
    short (training has stopped by then anyway), and worker processes started in it leave
    the signals to this process."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for sig in STOP_SIGNALS:
        handler = signal.getsignal(sig)
        if handler in (None, signal.SIG_IGN):
            continue
        previous[sig] = handler
        signal.signal(sig, lambda signum, frame: None)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def ignore_in_worker() -> None:
    """For a worker process: leave Ctrl-C and SIGTERM to the parent, which stops its
    workers itself (a whole process group signalled by ``timeout`` or a scheduler must not
    kill a worker mid-chunk with a traceback)."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
