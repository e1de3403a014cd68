"""Atomic files and folders: :mod:`suspopt.files.atomic` (the file-format layer below the
models); this path is kept for code that imports it from here."""

from ..files.atomic import (
    MARKER,
    WRITTEN_BY,
    atomic_directory,
    atomic_path,
    atomic_write_text,
    check_target,
    folder_refusal,
    to_jsonable,
)

__all__ = ["atomic_path", "atomic_write_text", "atomic_directory", "to_jsonable",
           "check_target", "folder_refusal", "MARKER", "WRITTEN_BY"]
