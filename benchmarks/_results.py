"""Write one benchmark's section of benchmarks/RESULTS.md (other sections are kept).

Each benchmark script calls :func:`write_section` with its own name; the
section sits between ``<!-- begin NAME -->`` and ``<!-- end NAME -->`` and is
replaced whole on every run, headed with machine, date and commit.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import re
import subprocess
from pathlib import Path

RESULTS = Path(__file__).with_name("RESULTS.md")
HEADER = ("# Benchmark results\n\nWritten by the scripts in `benchmarks/`; each section is "
          "replaced when its script runs. Ratios compare timings taken in the same run on "
          "the same machine.\n")


def machine() -> str:
    """One line describing the machine and the JAX device."""
    try:
        import jax

        dev = ", ".join(sorted({d.device_kind for d in jax.devices()}))
        jax_v = jax.__version__
    except Exception:  # pragma: no cover
        dev, jax_v = "unknown", "?"
    try:
        import numpy as np

        np_v = np.__version__
    except Exception:  # pragma: no cover
        np_v = "?"
    return (f"{platform.node()} | {platform.processor() or platform.machine()} | "
            f"{os.cpu_count()} cores | Python {platform.python_version()} | numpy {np_v} | "
            f"jax {jax_v} on {dev}")


def commit() -> str:
    """Short commit hash of the working tree (with '+dirty' when it has changes)."""
    here = Path(__file__).parent
    try:
        h = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here, text=True,
                           capture_output=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=here, text=True, capture_output=True).stdout.strip()
        return h + ("+dirty" if dirty else "")
    except Exception:  # pragma: no cover
        return "unknown"


def write_section(name: str, title: str, body: str) -> Path:
    """Replace (or append) section ``name`` of RESULTS.md with ``body`` (markdown)."""
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    block = (f"<!-- begin {name} -->\n## {title}\n\n"
             f"*{stamp} · commit {commit()} · {machine()}*\n\n{body.rstrip()}\n"
             f"<!-- end {name} -->\n")
    text = RESULTS.read_text(encoding="utf-8") if RESULTS.exists() else HEADER
    pattern = re.compile(rf"<!-- begin {re.escape(name)} -->.*?<!-- end {re.escape(name)} -->\n",
                         re.S)
    text = pattern.sub(lambda _m: block, text) if pattern.search(text) else (
        text.rstrip() + "\n\n" + block)
    tmp = RESULTS.with_suffix(".md.part")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(RESULTS)
    return RESULTS
