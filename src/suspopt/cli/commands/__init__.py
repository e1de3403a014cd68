"""Subcommands of the ``suspopt`` command line, one module each.

Each module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> (data, text)``: ``data`` is the JSON document printed with
``--json``, ``text`` what a person reads otherwise.  A module whose ``--out``
names a folder sets ``OUT_KIND = "folder"`` (or defines ``out_kind(args)`` when that
depends on the options, as ``sweep --scheduler`` does); otherwise ``--out`` is a file, which
:func:`suspopt.cli.check_output_file` checks before the command runs.  Every
module listed in :data:`suspopt.cli.COMMANDS` must import: a missing one is an
error, never a hidden command.  Shared helpers are in
:mod:`suspopt.cli`.
"""
