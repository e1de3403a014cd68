"""Atomic file and folder output, and JSON-ready data (used only by the I/O layer).

Everything is written under a temporary name beside the target and renamed
into place when complete, so a failed or interrupted run leaves no partial
file, no half-filled folder and no parent folder it created behind.  The
clean-up itself runs with interrupts deferred (:func:`suspopt.files.signals.deferred`),
so a second Ctrl-C cannot cut it short.

A folder the package writes (:func:`atomic_directory`: the report folder, a sweep's
Parquet dataset) holds a marker file :data:`MARKER` (``.suspopt``, JSON: who wrote it,
which version, what kind of folder and every file it wrote).  An existing folder is
replaced only when it is empty or carries that marker and holds nothing the marker
does not list (:func:`folder_refusal`); any other folder, and a plain file, is refused
before anything is computed, and checked again just before the replacement.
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

from .signals import deferred, raise_pending

__all__ = ["atomic_path", "atomic_write_text", "atomic_directory", "to_jsonable",
           "check_target", "folder_refusal", "MARKER", "WRITTEN_BY"]

#: Characters the temporary name adds to a target's name (``.NAME.XXXXXXXX.part``).
_TEMP_EXTRA = 15

#: Marker file in every folder the package writes (hidden: Parquet readers skip it).
MARKER = ".suspopt"
#: The marker's ``written_by`` value.
WRITTEN_BY = "suspopt"
#: Largest marker read [bytes] (a marker lists the folder's file names).
_MAX_MARKER_BYTES = 1 << 22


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


def _entries(folder: Path):
    """Every path under ``folder`` (files and folders, relative, POSIX form), links not
    followed."""
    def unreadable(exc):
        raise exc

    for root, dirs, files in os.walk(folder, onerror=unreadable):
        rel = Path(root).relative_to(folder)
        for name in sorted(dirs) + sorted(files):
            yield (rel / name).as_posix()


def _read_marker(folder: Path):
    """The marker's content when it is one the package wrote, else None."""
    import json

    marker = folder / MARKER
    try:
        if marker.is_symlink() or not marker.is_file():
            return None
        if marker.stat().st_size > _MAX_MARKER_BYTES:
            return None
        data = json.loads(marker.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if (not isinstance(data, dict) or data.get("written_by") != WRITTEN_BY
            or not isinstance(data.get("files"), list)):
        return None
    return data


def folder_refusal(path) -> str | None:
    """Why the existing ``path`` may not be replaced by a folder, or None when it may.

    It may when it does not exist, is an empty folder, or is a folder this package
    wrote: its :data:`MARKER` names suspopt and lists every file and folder in it
    (a file added since, e.g. a thesis, makes it a folder the package did not write
    whole).  Never a plain file or a symbolic link.
    """
    from ..errors import shorten

    p = Path(path)
    name = shorten(str(path))
    if p.is_symlink():
        return (f"{name!r} is a symbolic link; give the name of a new folder (suspopt "
                "replaces only a folder it wrote itself)")
    if not p.exists():
        return None
    if not p.is_dir():
        return f"{name!r} is a file; a folder is never written in place of a file"
    marker = _read_marker(p)
    if marker is None and os.path.lexists(p / MARKER):
        return (f"{name!r} holds a {MARKER} file that is not a marker suspopt wrote; suspopt "
                "replaces only an empty folder or one it wrote itself; give a new folder's "
                "name")
    known = set() if marker is None else {str(f) for f in marker["files"]} | {MARKER}
    try:
        for entry in _entries(p):
            if entry in known:
                continue
            why = ("it has no suspopt marker (.suspopt), so suspopt did not write it"
                   if marker is None else "suspopt did not write that file")
            return (f"{name!r} holds {shorten(entry, 60)!r}: {why}; suspopt replaces only an "
                    "empty folder or one it wrote itself; give a new folder's name")
    except OSError as exc:
        return (f"{name!r} cannot be read through ({exc.strerror or exc}); suspopt replaces "
                "only a folder it can see is empty or its own; give a new folder's name")
    return None


def _write_marker(folder: Path, kind: str) -> None:
    """Write :data:`MARKER` into the finished ``folder``, listing everything in it."""
    import json

    from .. import __version__

    files = [e for e in _entries(folder) if e != MARKER]
    doc = {"written_by": WRITTEN_BY, "version": __version__, "kind": kind, "files": files}
    (folder / MARKER).write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")


def check_target(path, folder: bool = False) -> None:
    """Refuse an output target before anything is computed or created.

    Refused: an empty name; for a file, a folder (``.``, ``..``, a name ending in
    ``/``, an existing folder); for a folder, an existing file, link or folder the
    package may not replace (:func:`folder_refusal`); a path under a regular file; a
    name too long for the file system (with the temporary name's extra characters);
    a place where nothing can be created (probed with a temporary file removed at once).

    Raises
    ------
    SuspoptError
        Naming the target and why (no CLI option: the caller adds it).
    """
    from ..errors import SuspoptError, shorten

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
    if folder and (p.name in ("", ".", "..")
                   or Path.cwd().resolve().is_relative_to(p.resolve())):
        raise SuspoptError(f"{shorten(text)!r} is the current folder or one above it; a "
                           "folder output replaces its folder whole, so give a new folder's name")
    refusal = folder_refusal(p) if folder else None
    if refusal is not None:
        raise SuspoptError(refusal)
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


def _refuse_foreign(target: Path) -> None:
    from ..errors import SuspoptError

    refusal = folder_refusal(target)
    if refusal is not None:
        raise SuspoptError(refusal)


@contextlib.contextmanager
def atomic_directory(target, kind: str = "folder"):
    """Yield a temporary folder beside ``target``; on success it replaces ``target``.

    ``target`` must be new, an empty folder or a folder the package wrote
    (:func:`folder_refusal`; SuspoptError otherwise, checked on entry and again just
    before the replacement).  On success the folder gets its :data:`MARKER` (``kind``
    says what it holds, e.g. "report", "sweep-dataset") and replaces ``target`` whole;
    on failure the temporary folder and the parent folders this call created are
    removed and ``target`` is untouched.
    """
    target = Path(target)
    created, tmp = [], None
    _refuse_foreign(target)
    try:
        with deferred():
            created = _make_parents(_parent_of(target))
            tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".part",
                                        dir=_parent_of(target)))
        yield tmp
        raise_pending()
        with deferred():
            _write_marker(tmp, kind)
            _refuse_foreign(target)  # nothing of the user's appeared there meanwhile
            _replace_folder(tmp, target)
    except BaseException:
        with deferred():
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
            _remove_created(created)
        raise
