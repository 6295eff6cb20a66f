"""One interrupt policy for every command: Ctrl-C and SIGTERM end a run promptly, by exception.

Ctrl-C (SIGINT) raises :class:`KeyboardInterrupt` as Python always does;
:func:`signals_as_exceptions` makes SIGTERM raise :class:`Terminated`, a
:class:`KeyboardInterrupt` too, so that the same ``except KeyboardInterrupt`` / ``finally``
blocks clean up after both: staged outputs are removed, worker processes are stopped, finished
sweep rows stay in their log. The command line then exits with :func:`exit_code` (130 for
SIGINT, 143 for SIGTERM, the shell's codes).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator

#: The exit codes of an interrupted command: SIGINT, SIGTERM.
EXIT_CODES = (128 + signal.SIGINT, 128 + signal.SIGTERM)
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM, delivered as an exception so that cleanups run (exit code 143)."""


@contextlib.contextmanager
def signals_as_exceptions() -> Iterator[list[int]]:
    """Within the block Ctrl-C raises :class:`KeyboardInterrupt` and SIGTERM :class:`Terminated`;
    the previous handlers come back after it (a no-op outside the main thread, where Python
    delivers no signals).

    Yields
    ------
    list of int
        The signals received so far. Compiled code (CasADi through SWIG) can wrap the exception
        raised in its own error (``SystemError``, ``RuntimeError``); a caller that sees an error
        while this list is not empty was interrupted (:func:`interrupt_for`).
    """
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def handler(signum: int, frame: object) -> None:
        received.append(signum)
        raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt

    # the handler shows what it got: raise_if_pending reads it from the handler in place, so that
    # inside deferred() (another handler) a cleanup still writes
    handler.received = received  # type: ignore[attr-defined]
    previous = current_handlers()
    for s in SIGNALS:
        signal.signal(s, handler)
    try:
        yield received
    finally:
        restore(previous)


def raise_if_pending() -> None:
    """Raise the interrupt of a signal that arrived but whose exception was swallowed.

    The exception a signal handler raises can be lost: CasADi's SWIG wrappers try overload
    after overload and clear the error of each failed try, so a SIGTERM that lands in
    ``2.0 * casadi.SX`` vanishes and the run would go on and claim success. Writers of outputs
    that claim completion (:func:`switchpot.outputs.write_atomically`), loops of many steps and
    the command line call this; it costs one list look-up.

    Within :func:`deferred` (a cleanup that must finish, such as a sweep's tables) nothing is
    raised.

    Raises
    ------
    KeyboardInterrupt
        :class:`Terminated` for SIGTERM, if the SIGINT handler in place is that of a
        :func:`signals_as_exceptions` block and has received a signal.
    """
    received = getattr(signal.getsignal(signal.SIGINT), "received", None)
    if received:
        raise interrupt_for(received[0])


def interrupt_for(signum: int) -> KeyboardInterrupt:
    """The exception of signal ``signum`` (:class:`Terminated` for SIGTERM)."""
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def exit_code(interrupt: KeyboardInterrupt) -> int:
    """130 for Ctrl-C, 143 for SIGTERM."""
    return 128 + (signal.SIGTERM if isinstance(interrupt, Terminated) else signal.SIGINT)


def describe(interrupt: KeyboardInterrupt) -> str:
    """``"interrupted (Ctrl-C)"`` or ``"terminated (SIGTERM)"``."""
    return "terminated (SIGTERM)" if isinstance(interrupt, Terminated) else "interrupted (Ctrl-C)"


def current_handlers() -> dict[int, object]:
    """The handlers of SIGINT and SIGTERM now, for :func:`restore`."""
    return {s: signal.getsignal(s) for s in SIGNALS}


def ignore_further() -> None:
    """Ignore SIGINT and SIGTERM from now on: the run is over and its report is being written
    (Python would otherwise end with a traceback, or by the signal while it shuts down)."""
    if threading.current_thread() is threading.main_thread():
        for s in SIGNALS:
            signal.signal(s, signal.SIG_IGN)


def restore(handlers: dict[int, object]) -> None:
    """Put back the handlers of :func:`current_handlers`."""
    if threading.current_thread() is threading.main_thread():
        for s, handler in handlers.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT / SIGTERM during a short block that must not be cut (writing the tables that
    say what finished); a signal that came meanwhile is delivered right after it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: caught.append(signum)) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if caught:
        handler = previous[caught[0]]
        if callable(handler):
            handler(caught[0], None)
        elif handler != signal.SIG_IGN:
            signal.signal(caught[0], signal.SIG_DFL)
            os.kill(os.getpid(), caught[0])
