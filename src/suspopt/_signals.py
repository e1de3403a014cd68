"""Interrupts (Ctrl-C = SIGINT, SIGTERM) as one exception that always arrives.

The command line turns both signals into :class:`Interrupted` (a
KeyboardInterrupt) for as long as :func:`interrupts_raise` is active, so the
``finally`` blocks of the atomic writers remove every temporary file and the
command exits 128 + signal number (130, 143) with one line.

Python ignores an exception raised inside a garbage-collector callback or a
``__del__`` method (it prints "Exception ignored in ..." and goes on); JAX
installs such a callback, so a Ctrl-C early in a run used to vanish.  While
:func:`interrupts_raise` is active such a swallowed interrupt is delivered
again, at the next point where Python can raise it.

:func:`deferred` holds interrupts back while a clean-up or a rename runs, and
raises them when it ends, so a second Ctrl-C cannot cut a clean-up short.
"""

from __future__ import annotations

import _thread
import contextlib
import signal
import sys
import threading

__all__ = ["Interrupted", "interrupts_raise", "deferred"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_state = {"active": False, "deferring": 0, "pending": None, "hook": None}


class Interrupted(KeyboardInterrupt):
    """The run was interrupted by signal ``signum`` (SIGINT or SIGTERM).

    Attributes
    ----------
    signum : int
        The signal's number.
    exit_code : int
        128 + signum, the shell's convention (130 for SIGINT, 143 for SIGTERM).
    """

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)
        self.exit_code = 128 + self.signum

    @property
    def signal_name(self) -> str:
        """``'SIGINT'`` or ``'SIGTERM'``."""
        return signal.Signals(self.signum).name


def _handler(signum, frame):
    if _state["deferring"]:
        _state["pending"] = _state["pending"] or signum
        return
    raise Interrupted(signum)


def _unraisable(info):
    if _state["active"] and isinstance(info.exc_value, KeyboardInterrupt):
        # swallowed where Python cannot raise (a gc callback, __del__): raise it again
        _thread.interrupt_main(getattr(info.exc_value, "signum", signal.SIGINT))
        return
    (_state["hook"] or sys.__unraisablehook__)(info)


@contextlib.contextmanager
def interrupts_raise():
    """SIGINT and SIGTERM raise :class:`Interrupted` inside the block (main thread only)."""
    if threading.current_thread() is not threading.main_thread() or _state["active"]:
        yield
        return
    old = {s: signal.signal(s, _handler) for s in _SIGNALS}
    _state.update(active=True, pending=None, hook=sys.unraisablehook)
    sys.unraisablehook = _unraisable
    try:
        yield
    finally:
        sys.unraisablehook = _state["hook"]
        _state.update(active=False, pending=None, hook=None)
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def deferred():
    """Hold interrupts back inside the block; one that arrived is raised at its end."""
    _state["deferring"] += 1
    try:
        yield
    finally:
        _state["deferring"] -= 1
        if not _state["deferring"] and _state["pending"] is not None:
            signum, _state["pending"] = _state["pending"], None
            raise Interrupted(signum)
