"""TOML files: :mod:`suspopt.files.toml` (the file-format layer below the models, which
``Vehicle.from_toml`` and ``Route.from_toml`` use); this path is kept for code that
imports it from here."""

from ..files.toml import parse_toml, read_packaged_toml, read_toml

__all__ = ["read_toml", "read_packaged_toml", "parse_toml"]
