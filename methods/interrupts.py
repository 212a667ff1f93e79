"""Interrupts during solves: Ctrl-C and SIGTERM stop a suite, never pass for a failed run.

Three things go wrong without this module, each seen in a test or an audit:

- CasADi turns a KeyboardInterrupt raised inside a function evaluation into a failed
  evaluation, which IPOPT survives (``interrupts_kept``).
- A Python SIGTERM handler runs only when IPOPT returns to Python, which may take minutes
  (``sigterm_at_once``).
- A signal handler that raises KeyboardInterrupt may run wherever Python next checks for
  signals, and the exception is lost there: inside NumPy's conversion of a CasADi matrix it
  became ``SystemError: DM.__array__ returned a result with an exception set``, which a
  suite took for an error row and went on (1 in 4 runs of the SIGTERM test with both cores
  busy, 2026-12-21). So a handler also notes the stop (``request_stop``), and
  ``methods.solve`` honours the note before and after every solve (``honour_stop``).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading

_STOP: list[str] = []
"""Why this process was asked to stop (e.g. 'SIGTERM'), in order; empty when it was not."""


def request_stop(why: str) -> None:
    """Note that the process was asked to stop (call it from a signal handler, before it
    raises KeyboardInterrupt)."""
    _STOP.append(why)


def clear_stop() -> None:
    """Forget the noted stops (a command's start and end)."""
    _STOP.clear()


def stop_requested() -> str | None:
    """The first noted stop, or None."""
    return _STOP[0] if _STOP else None


def honour_stop() -> None:
    """Raise KeyboardInterrupt when a stop was noted, wherever its own exception went.

    Raises:
        KeyboardInterrupt: a stop was requested (its text says which).
    """
    if _STOP:
        raise KeyboardInterrupt(f"stop requested ({_STOP[0]})")


@contextlib.contextmanager
def sigterm_at_once():
    """During a solve, give SIGTERM back its default action (the process ends at once)
    when its handler asks for that (an ``at_once_in_solves`` attribute: the ``gaitbench``
    command's). A Python handler runs only when the solver returns to Python, which IPOPT
    may not do for minutes, and an exception it raised inside the solver's callbacks would
    be swallowed. Only in the main thread, where handlers can be changed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handler = signal.getsignal(signal.SIGTERM)
    if not getattr(handler, "at_once_in_solves", False):
        yield
        return
    _swap_held(signal.SIG_DFL)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, handler)


def _swap_held(action) -> None:
    """Install ``action`` for SIGTERM with SIGTERM held. A SIGTERM whose Python handler is
    still pending when the handler is swapped for SIG_DFL is dropped by CPython ("ignored
    due to race condition"): the solve then ran on for minutes (1 in 4 runs of the SIGTERM
    test with both cores busy, 2026-12-21). Asking for the mask first runs any pending
    handler (between solves: its KeyboardInterrupt); a SIGTERM that comes while held is
    delivered when the mask is restored, with the default action."""
    if not hasattr(signal, "pthread_sigmask"):
        signal.signal(signal.SIGTERM, action)
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, ())
    try:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
        signal.signal(signal.SIGTERM, action)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


@contextlib.contextmanager
def interrupts_kept(what: str):
    """Make a Ctrl-C during a solve reach the caller. CasADi turns the KeyboardInterrupt
    raised inside a function evaluation into a failed evaluation, which IPOPT survives: the
    solve went on and returned a result of a cut-short run as if nothing had happened (a
    suite then saved it as finished; audit of 2026-12-21). The signal is noted here and
    raised again once the method returns; a second Ctrl-C ends the process at once (by
    SIGINT's default action: files are written atomically, so none is left half-written).
    Only in the main thread, where Python takes signals, and not where SIGINT is ignored."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) in (signal.SIG_IGN, None)):
        yield
        return
    hit = []

    def note(signum, frame):
        hit.append(signum)
        request_stop("SIGINT")
        if len(hit) > 1:
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGINT)
        print(f"interrupted: {what} stops when the solver returns (Ctrl-C again: at once)",
              file=sys.stderr, flush=True)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, note)
    why = f"interrupted during {what}; its result is discarded"
    try:
        yield
    except Exception:  # an error the interrupt caused (or met) is not a failed run
        if hit:
            raise KeyboardInterrupt(why) from None
        raise
    finally:
        signal.signal(signal.SIGINT, previous)
    if hit:
        raise KeyboardInterrupt(why)
