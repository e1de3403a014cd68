"""Interrupts (Ctrl-C = SIGINT, SIGTERM, SIGHUP) as one exception that always arrives.

The command line turns these signals into :class:`Interrupted` (a
KeyboardInterrupt) for as long as :func:`interrupts_raise` is active, so the
``finally`` blocks of the atomic writers remove every temporary file and the
command exits 128 + signal number (130, 143, 129) with one line.  SIGHUP (the
terminal closed, an ssh session dropped) is handled as SIGTERM is.

Python ignores an exception raised inside a garbage-collector callback or a
``__del__`` method (it prints "Exception ignored in ..." and goes on); JAX
installs such a callback, so a Ctrl-C early in a run used to vanish.  While
:func:`interrupts_raise` is active such a swallowed interrupt is delivered
again, at the next point where Python can raise it.  An interrupt that arrives
while a module is being imported waits until the import has finished (an
exception inside jaxlib's initialisation crashes or half-imports it).

:func:`deferred` holds interrupts back while a clean-up or a rename runs, and
raises them when it ends, so a second Ctrl-C cannot cut a clean-up short.
"""

from __future__ import annotations

import _thread
import contextlib
import signal
import sys
import threading

__all__ = ["Interrupted", "interrupts_raise", "deferred", "raise_pending", "stop_raising"]

_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                 if hasattr(signal, name))  # no SIGHUP on Windows
#: Delay before a swallowed interrupt is delivered again [s].
_REDELIVER_S = 0.005
_state = {"active": False, "deferring": 0, "pending": None, "hook": None, "import_base": 0}


class Interrupted(KeyboardInterrupt):
    """The run was interrupted by signal ``signum`` (SIGINT, SIGTERM or SIGHUP).

    Attributes
    ----------
    signum : int
        The signal's number.
    exit_code : int
        128 + signum, the shell's convention (130 for SIGINT, 143 for SIGTERM, 129 for
        SIGHUP).
    """

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)
        self.exit_code = 128 + self.signum

    @property
    def signal_name(self) -> str:
        """``'SIGINT'``, ``'SIGTERM'`` or ``'SIGHUP'``."""
        return signal.Signals(self.signum).name


def _imports_under(frame) -> int:
    """How many import machinery frames the stack from ``frame`` down holds."""
    n = 0
    while frame is not None:
        n += frame.f_code.co_filename.startswith("<frozen importlib._bootstrap")
        frame = frame.f_back
    return n


def _deliver_later(signum: int) -> None:
    """Raise the interrupt again soon, from another thread (it lands in the main thread)."""
    while _state["active"]:
        try:
            timer = threading.Timer(_REDELIVER_S, _thread.interrupt_main, (signum,))
            timer.daemon = True
            timer.start()
            return
        except KeyboardInterrupt as again:  # it landed while arming the timer: once more
            signum = getattr(again, "signum", signum)


def _handler(signum, frame):
    if not _state["active"]:  # the run is already stopping: one interrupt is enough
        return
    if _state["deferring"]:
        _state["pending"] = _state["pending"] or signum
        return
    if _imports_under(frame) > _state["import_base"]:
        # a module is being imported: an exception inside an extension's initialisation
        # can crash the interpreter (jaxlib does), so wait until the import has finished
        _state["pending"] = _state["pending"] or signum
        _deliver_later(signum)
        return
    _state["pending"] = None
    raise Interrupted(signum)


def _unraisable(info):
    if _state["active"] and isinstance(info.exc_value, KeyboardInterrupt):
        # swallowed where Python cannot raise (a gc callback, __del__): raise it again,
        # from another thread, so that it lands after this hook has returned
        _deliver_later(getattr(info.exc_value, "signum", signal.SIGINT))
        return
    (_state["hook"] or sys.__unraisablehook__)(info)


def raise_pending() -> None:
    """Raise an interrupt that arrived but is still waiting (for an import to finish).

    Called before a result is published (a file renamed into place, the output
    printed), so that a run interrupted at any moment publishes nothing.
    """
    if _state["active"] and not _state["deferring"] and _state["pending"] is not None:
        signum, _state["pending"] = _state["pending"], None
        raise Interrupted(signum)


def stop_raising() -> None:
    """From now on until :func:`interrupts_raise` ends, further interrupts are ignored
    (the run is already stopping and saying so)."""
    _state.update(active=False, pending=None)


@contextlib.contextmanager
def interrupts_raise():
    """SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` inside the block (main
    thread only).

    A signal that the parent process set to be ignored (``nohup``, a background job
    of a non-interactive shell) stays ignored.
    """
    if threading.current_thread() is not threading.main_thread() or _state["hook"]:
        yield
        return
    # active before the handlers go in: a signal the instant after signal.signal() must
    # raise, not meet an inactive handler and be dropped (seen under load: exit 0)
    _state.update(active=True, pending=None, hook=sys.unraisablehook,
                  import_base=_imports_under(sys._getframe()))
    sys.unraisablehook = _unraisable
    old = {}
    try:
        for s in _SIGNALS:
            if signal.getsignal(s) is not signal.SIG_IGN:
                old[s] = signal.signal(s, _handler)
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
