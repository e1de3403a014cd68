"""Interrupts as one exception: :mod:`suspopt.files.signals` (the file-format layer below
the models, which its atomic writers need); this path is kept for code that imports it
from here."""

from ..files.signals import Interrupted, deferred, interrupts_raise, raise_pending, stop_raising

__all__ = ["Interrupted", "interrupts_raise", "deferred", "raise_pending", "stop_raising"]
