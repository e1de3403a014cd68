"""Atomic file and folder output, and JSON-ready data (used only by the I/O layer).

Everything is written under a temporary name beside the target and renamed
into place when complete, so a failed or interrupted run leaves no partial
file, no half-filled folder and no parent folder it created behind.  The
clean-up itself runs with interrupts deferred (:func:`suspopt._signals.deferred`),
so a second Ctrl-C cannot cut it short.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

from ._signals import deferred, raise_pending

__all__ = ["atomic_path", "atomic_write_text", "atomic_directory", "to_jsonable",
           "check_target"]

#: Characters the temporary name adds to a target's name (``.NAME.XXXXXXXX.part``).
_TEMP_EXTRA = 15


def to_jsonable(obj):
    """A JSON-ready copy of ``obj``: plain dicts, lists, str, int, float, bool and None.

    numpy scalars and arrays become Python numbers and lists, non-finite floats
    None, DataFrames a list of row records, Series a dict, objects with a
    ``to_dict`` method (result objects) and dataclasses their dict; mapping keys
    become strings.  The one converter of the package (CLI ``--json`` and the
    report's ``summary.json``).
    """
    import numpy as np

    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, str | int | float | bool) or obj is None:
        return obj
    import pandas as pd

    if isinstance(obj, pd.DataFrame):
        return to_jsonable(obj.to_dict(orient="records"))
    if isinstance(obj, pd.Series):
        return to_jsonable(obj.to_dict())
    if hasattr(obj, "to_dict"):
        return to_jsonable(obj.to_dict())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return to_jsonable(dataclasses.asdict(obj))
    return obj


def check_target(path, folder: bool = False) -> None:
    """Refuse an output target before anything is computed or created.

    Refused: an empty name; for a file, a folder (``.``, ``..``, a name ending in
    ``/``, an existing folder); a path under a regular file; a name too long for
    the file system (with the temporary name's extra characters); a place where
    nothing can be created (probed with a temporary file removed at once).

    Raises
    ------
    SuspoptError
        Naming the target and why (no CLI option: the caller adds it).
    """
    from .errors import SuspoptError, shorten

    text = str(path)
    if not text.strip():
        raise SuspoptError("empty name; give a " + ("folder" if folder else "file") + " name")
    p = Path(text)
    if not folder and (p.name in ("", ".", "..") or text.endswith(("/", os.sep))):
        raise SuspoptError(f"{shorten(text)!r} is a folder; give a file name")
    try:
        limit = os.pathconf(".", "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    last = len(p.parts) - 1
    if any(len(os.fsencode(part)) + _TEMP_EXTRA * (k == last) > limit
           for k, part in enumerate(p.parts)):
        raise SuspoptError(f"{shorten(text)!r}: a name in it is too long for the file system "
                           f"(at most {limit - _TEMP_EXTRA} bytes)")
    if not folder and p.is_dir():
        raise SuspoptError(f"{shorten(text)!r} is a folder; give a file name")
    ancestor = _parent_of(p)
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise SuspoptError(f"{shorten(text)!r}: {str(ancestor)!r} is a file, not a folder")
    with deferred():  # an interrupt between creating and removing the probe leaves nothing
        try:
            fd, probe = tempfile.mkstemp(prefix=".suspopt-probe.", dir=ancestor)
        except OSError as exc:
            raise SuspoptError(f"{shorten(text)!r}: cannot create a file in "
                               f"{str(ancestor)!r}: {exc.strerror or exc}") from None
        os.close(fd)
        os.unlink(probe)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _publish_mode(path: Path, directory: bool) -> None:
    """Give a finished temp file/folder the mode a plain open()/mkdir() would (mkstemp
    and mkdtemp create them owner-only)."""
    base = 0o777 if directory else 0o666
    with contextlib.suppress(OSError):
        os.chmod(path, base & ~_umask())


def _parent_of(target: Path) -> Path:
    return target.parent if str(target.parent) else Path(".")


def _make_parents(parent: Path) -> list[Path]:
    """Create ``parent`` and its missing ancestors; return those created, deepest first."""
    missing = []
    p = parent
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    parent.mkdir(parents=True, exist_ok=True)
    return missing


def _remove_created(created: list[Path]) -> None:
    for d in created:  # deepest first; only if still empty
        with contextlib.suppress(OSError):
            d.rmdir()


@contextlib.contextmanager
def atomic_path(target):
    """Yield a temporary path beside ``target``; rename it to ``target`` on success.

    On any exception (including KeyboardInterrupt) the temporary file and the
    parent folders this call created are removed and ``target`` is left as it was.
    """
    target = Path(target)
    created, tmp = [], None
    try:
        with deferred():
            created = _make_parents(_parent_of(target))
            fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part",
                                        dir=_parent_of(target))
            os.close(fd)
            tmp = Path(name)
        yield tmp
        raise_pending()
        with deferred():
            if tmp.exists():
                _publish_mode(tmp, directory=False)
            os.replace(tmp, target)
    except BaseException:
        with deferred():
            if tmp is not None:
                with contextlib.suppress(FileNotFoundError):
                    tmp.unlink()
            _remove_created(created)
        raise


def atomic_write_text(target, text: str) -> Path:
    """Write ``text`` to ``target`` atomically (UTF-8); return the path."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(target)


def _replace_folder(tmp: Path, target: Path) -> None:
    """Put the finished folder ``tmp`` in place of ``target`` (an old one removed whole)."""
    _publish_mode(tmp, directory=True)
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old",
                                    dir=_parent_of(target)))
        try:
            os.replace(target, old / "x")
        except BaseException:
            old.rmdir()
            raise
        os.replace(tmp, target)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, target)


@contextlib.contextmanager
def atomic_directory(target):
    """Yield a temporary folder beside ``target``; on success it replaces ``target``.

    An existing ``target`` folder is replaced whole (old content removed);
    on failure the temporary folder and the parent folders this call created
    are removed and ``target`` is untouched.
    """
    target = Path(target)
    created, tmp = [], None
    try:
        with deferred():
            created = _make_parents(_parent_of(target))
            tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".part",
                                        dir=_parent_of(target)))
        yield tmp
        raise_pending()
        with deferred():
            _replace_folder(tmp, target)
    except BaseException:
        with deferred():
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
            _remove_created(created)
        raise
