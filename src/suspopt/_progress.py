"""Progress bars of long library calls (tqdm on stderr; DESIGN.md: the caller can switch
them off).

``progress="auto"`` (the default of the optimisers) shows a bar only when the call has
run for over a second and stderr is a terminal; ``True`` shows it at once, wherever
stderr goes; ``False`` never.  Nothing is printed to stdout.

A long computation whose amount of work is not known in advance (a speed plan: the
segment kinds' admissible speeds, the proofs, the branch and bound's nodes) runs under
:func:`step_bar`; the code doing the work calls :func:`tick` at each step, which does
nothing when no step bar is open.  A step bar opened while another bar is live (a
co-design's, a batch's, the report's) stays off: one bar at a time.
"""

from __future__ import annotations

import contextlib
import contextvars
import sys

from .errors import SuspoptError

__all__ = ["progress_bar", "check_progress", "PROGRESS_CHOICES", "step_bar", "tick"]

#: [bar, its stage] of the step bar :func:`tick` advances (None: none open here).
_STEP_BAR = contextvars.ContextVar("suspopt_step_bar", default=None)

#: What ``progress=`` accepts.
PROGRESS_CHOICES = (True, False, "auto")
#: Seconds before an ``"auto"`` bar appears.
AUTO_DELAY_S = 1.0


def progress_bar(progress, desc: str, total=None, unit: str = "it"):
    """A tqdm bar on stderr (module notes); use it as a context manager and ``update()``.

    Raises
    ------
    SuspoptError
        ``progress`` not True, False or "auto".
    """
    from tqdm import tqdm

    check_progress(progress)
    auto = progress == "auto"
    disable = (not _is_terminal(sys.stderr)) if auto else not progress
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
                delay=AUTO_DELAY_S if auto else 0.0, disable=disable)


@contextlib.contextmanager
def step_bar(progress, desc: str, unit: str = "step"):
    """A bar without a total, advanced by :func:`tick` from the work under it (module
    notes); off when another tqdm bar is live.

    Raises
    ------
    SuspoptError
        ``progress`` not True, False or "auto".
    """
    from tqdm import tqdm

    check_progress(progress)
    if len(getattr(tqdm, "_instances", ())):  # a bar is already showing this work
        progress = False
    with progress_bar(progress, desc, unit=unit) as bar:
        token = _STEP_BAR.set(None if bar.disable else [bar, None])
        try:
            yield bar
        finally:
            _STEP_BAR.reset(token)


def tick(what: str | None = None, n: int = 1) -> None:
    """Advance the open :func:`step_bar` by ``n`` steps (``what``: the stage, shown after
    the count); nothing when none is open."""
    open_ = _STEP_BAR.get()
    if open_ is None:
        return
    bar, stage = open_
    if what is not None and what != stage:
        open_[1] = what
        bar.set_postfix_str(what, refresh=False)
    bar.update(n)


def check_progress(progress):
    """``progress`` when it is True, False or "auto", else SuspoptError naming it."""
    if not (progress is True or progress is False or progress == "auto"):
        raise SuspoptError(f"progress = {progress!r} must be True, False or 'auto' (a bar "
                           "after 1 s when stderr is a terminal)")
    return progress


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False
