"""Progress bars of long library calls (tqdm on stderr; DESIGN.md: the caller can switch
them off).

``progress="auto"`` (the default of the optimisers) shows a bar only when the call has
run for over a second and stderr is a terminal; ``True`` shows it at once, wherever
stderr goes; ``False`` never.  Nothing is printed to stdout.
"""

from __future__ import annotations

import sys

from .errors import SuspoptError

__all__ = ["progress_bar", "check_progress", "PROGRESS_CHOICES"]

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
