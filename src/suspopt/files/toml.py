"""Reading TOML files: the one reader of the vehicle and route files.

Every failure becomes one :class:`~suspopt.errors.SuspoptError` line that
names the file (and, for malformed TOML, the line and column), so that a
person can find what to fix.  A UTF-8 byte-order mark at the start of the file
(which some Windows editors write) is accepted; TOML 1.0 itself says nothing
about it, and ``tomllib`` refuses it.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from ..errors import SuspoptError

__all__ = ["read_toml", "read_packaged_toml", "parse_toml"]

_BOM = "\ufeff"


def parse_toml(text: str, source: str) -> dict:
    """Parse TOML ``text``; errors name ``source`` and the line.

    Parameters
    ----------
    text : str
        The document (a leading UTF-8 byte-order mark is ignored).
    source : str
        Name of the file (or other origin) for messages.

    Returns
    -------
    dict
        The parsed document.

    Raises
    ------
    SuspoptError
        ``"<source>: malformed TOML: <what> (at line L, column C)"``.
    """
    try:
        return tomllib.loads(text.removeprefix(_BOM))
    except tomllib.TOMLDecodeError as exc:
        what = " ".join(str(exc).split())
        raise SuspoptError(f"{source}: malformed TOML: {what}") from None


def read_toml(path) -> dict:
    """Read and parse a TOML file; every failure is one :class:`SuspoptError` naming the file.

    Parameters
    ----------
    path : str or os.PathLike
        The file (UTF-8, with or without a byte-order mark).

    Returns
    -------
    dict
        The parsed document.

    Raises
    ------
    SuspoptError
        If the path is empty, does not exist, is a folder, cannot be read, is
        not UTF-8 text, or is malformed TOML (the message gives the line).
    """
    text_path = str(path)
    if not text_path.strip():
        raise SuspoptError(f"file name {text_path!r} is empty; give the path of a TOML file")
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise SuspoptError(f"file {text_path!r} does not exist") from None
    except IsADirectoryError:
        raise SuspoptError(f"file {text_path!r} cannot be read: it is a folder, not a TOML "
                           "file") from None
    except OSError as exc:
        raise SuspoptError(f"file {text_path!r} cannot be read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise SuspoptError(f"file {text_path!r} cannot be read: it is not UTF-8 text (byte "
                           f"{exc.start + 1}, line {line}); save it as UTF-8") from None
    return parse_toml(text, text_path)


def read_packaged_toml(name: str) -> dict:
    """Read one of the TOML files shipped in ``suspopt/data`` (e.g. ``"reference_car.toml"``)."""
    text = resources.files("suspopt.data").joinpath(name).read_text("utf-8")
    return parse_toml(text, name)
