"""Subcommands of the ``suspopt`` command line, one module each.

Each module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> (data, text)``: ``data`` is the JSON document printed with
``--json``, ``text`` what a person reads otherwise.  Shared helpers are in
:mod:`suspopt.cli`.
"""
