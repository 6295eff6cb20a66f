"""Ctrl-C and SIGTERM while IPOPT runs: stop the solve at once, then deliver the signal.

CasADi checks Python's signal handlers during a solve; an exception they raise stops IPOPT, but
IPOPT reports it as a failed solve (``NonIpopt_Exception_Thrown``) and the exception itself is
lost. A receding-horizon loop would then take the interrupt for a failed plan, stop safely and
go on, and a run the user interrupted would finish with a success code. Around each solve
:func:`signals_after_solve` notes the signal, lets IPOPT stop, and once the solver has returned
hands the signal to the handler that was there before (``KeyboardInterrupt`` for Ctrl-C, the
command line's own for SIGTERM, or the default action).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator

from switchpot import interrupts

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _SolveInterrupted(BaseException):
    """Raised inside the solver's signal check so that IPOPT stops; never leaves this module."""


@contextlib.contextmanager
def signals_after_solve() -> Iterator[None]:
    """Run the block (one solver call) with SIGINT / SIGTERM noted and re-delivered after it.

    Outside the main thread Python delivers no signals, so the block runs unchanged there.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    # a signal that came before, and whose exception compiled code lost (CasADi's SWIG overload
    # resolution clears errors), ends the run here rather than after the whole loop
    interrupts.raise_if_pending()
    caught: list[int] = []

    def note(signum: int, frame: object) -> None:
        caught.append(signum)
        raise _SolveInterrupted

    previous = {s: signal.signal(s, note) for s in SIGNALS}
    try:
        yield
    except _SolveInterrupted:
        pass  # the signal came between CasADi's checks, in Python code of the block
    except Exception:
        if not caught:
            raise
        # CasADi turned the interrupt into an error of its own: the interrupt is what happened
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if caught:
        _deliver(caught[0], previous[caught[0]])


def _deliver(signum: int, handler: object) -> None:
    if callable(handler):
        handler(signum, None)  # e.g. signal.default_int_handler raises KeyboardInterrupt
    elif handler != signal.SIG_IGN:
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)  # the default action: the process ends by this signal
