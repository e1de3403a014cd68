"""The command line's persistent XLA compilation cache.

Most of a cold ``suspopt`` run's CPU time is XLA compiling the package's kernels (about 60 %
of a cold ``suspopt report``).  A ``suspopt`` process therefore keeps what it compiles in
JAX's persistent compilation cache (JAX's own ``jax_compilation_cache_dir``: entries keyed
by the computation, its shapes, the JAX/XLA version and the machine's backend), so that the
next run on the same machine loads the compiled kernels instead of compiling them again.
The numbers are the same either way: a cached entry is the executable XLA compiled.

Where (first match):

* ``JAX_COMPILATION_CACHE_DIR`` set: that folder, as the user configured JAX (nothing
  else is changed);
* ``SUSPOPT_COMPILE_CACHE=0`` (or ``off``, ``no``, ``false``, empty): no cache;
  ``SUSPOPT_COMPILE_CACHE=FOLDER``: that folder;
* otherwise ``$XDG_CACHE_HOME/suspopt/xla`` (default ``~/.cache/suspopt/xla``).

The folder is created when missing; where it cannot be created or written, the run goes on
without a cache (it is an optimisation, never a reason to fail).  It holds only JAX's cache
entries and can be deleted at any time.  The default folder (the package's own) is kept
under :data:`CACHE_LIMIT`: a run that finds more trims JAX's entries there, oldest first, to
half of it (:func:`trim_cache`; JAX bounds its cache itself only with the ``filelock``
package, not a dependency).  A folder the user names is left as it is.

An entry JAX cannot read is a miss, never a message: JAX writes each entry in place and never
replaces one it finds, so a run stopped while JAX wrote one (an interrupt ends the process at
once, a second thread may be writing; a kill) leaves it truncated, and every later run would
print JAX's two-line warning and compile that kernel anew.  The command line swallows that
warning (the kernel is compiled anew: the same numbers) and, in its own folder, deletes the
kernel's entries (:func:`forget_kernel`) so that the run writes a fresh one.  An entry JAX
cannot write (a full disk, a file size limit) is one line, once a run, naming the folder and
the error; the part JAX wrote is deleted in the own folder (it would be an entry cut short).
In a folder the user names, what JAX left stays (delete the folder's files to heal it).

Only the ``suspopt`` process itself turns the cache on (:func:`suspopt.cli.main` without
``argv``); the library never changes JAX's configuration of a user's program.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

__all__ = ["CACHE_ENV", "CACHE_LIMIT", "cache_base", "cache_folder", "enable_compile_cache",
           "trim_cache", "is_own_folder", "cache_failure", "forget_kernel"]

#: the environment variable that moves or disables the command line's cache
CACHE_ENV = "SUSPOPT_COMPILE_CACHE"
#: values of :data:`CACHE_ENV` that disable the cache
OFF = ("", "0", "off", "no", "false")
#: what JAX caches: every compile (a cold report's ~130 entries are ~1.3 MB in all; the
#: small ones together are ~5 s of its compile time)
MIN_COMPILE_SECONDS = "0"
#: the default folder's bound [bytes]: above it a run trims the oldest entries to half of it
#: (a cold report writes ~1.3 MB; entries pile up with new versions and new shapes)
CACHE_LIMIT = 512 * 2**20
#: JAX's warning when an entry of its persistent cache cannot be read or written
#: (jax._src.compiler, ``_cache_read``, ``_cache_write``), naming the kernel (its module,
#: e.g. ``jit_mean_squares``) and, after a colon, the error
_FAILURE = re.compile(r"Error (reading|writing) persistent compilation cache entry for "
                      r"'([\w.]+)'(?:: (.*))?", re.S)


def cache_folder(environ=None) -> Path | None:
    """The folder the command line caches compiled kernels in, or None (module docstring);
    ``environ`` defaults to ``os.environ``."""
    environ = os.environ if environ is None else environ
    if environ.get("JAX_COMPILATION_CACHE_DIR"):
        return Path(environ["JAX_COMPILATION_CACHE_DIR"])
    value = environ.get(CACHE_ENV)
    if value is not None:
        return None if value.strip().lower() in OFF else Path(value).expanduser()
    return cache_base(environ) / "xla"


def cache_base(environ=None) -> Path:
    """The package's folder of caches, ``$XDG_CACHE_HOME/suspopt`` (default
    ``~/.cache/suspopt``); ``environ`` defaults to ``os.environ``."""
    environ = os.environ if environ is None else environ
    base = environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "suspopt"


def trim_cache(folder, limit: int) -> None:
    """Delete the oldest of JAX's entries (files ``*-cache``, ``*-atime``, by modification
    time) in ``folder`` until they take at most half of ``limit`` [bytes], when they take
    more than ``limit``; nothing else in the folder is touched, and a file that cannot be
    read or removed is left (trimming is an optimisation, never a reason to fail)."""
    entries = []
    try:
        with os.scandir(folder) as found:
            for entry in found:
                if entry.is_file(follow_symlinks=False) and entry.name.endswith(("-cache",
                                                                                 "-atime")):
                    st = entry.stat(follow_symlinks=False)
                    entries.append((st.st_mtime, st.st_size, entry.path))
    except OSError:
        return
    total = sum(size for _, size, _ in entries)
    if total <= limit:
        return
    for _, size, path in sorted(entries):
        if _remove(path):
            total -= size
            if total <= limit // 2:
                break


def _remove(path) -> bool:
    """Delete the file ``path``; False where it cannot be removed (it is left)."""
    try:
        os.remove(path)
    except OSError:
        return False
    return True


def is_own_folder(environ=None) -> bool:
    """Whether the command line would cache in the package's own folder (neither
    ``JAX_COMPILATION_CACHE_DIR`` nor :data:`CACHE_ENV` set): the one it trims and heals.
    Ask before :func:`enable_compile_cache`, which sets ``JAX_COMPILATION_CACHE_DIR``."""
    environ = os.environ if environ is None else environ
    return not environ.get("JAX_COMPILATION_CACHE_DIR") and environ.get(CACHE_ENV) is None


def cache_failure(message) -> tuple[str, str, str] | None:
    """("read" or "write", the kernel (its module name), the error) of JAX's warning
    ``message`` that an entry of its persistent cache could not be read or written; None
    for any other warning (module docstring)."""
    found = _FAILURE.match(str(message))
    if found is None:
        return None
    return ("read" if found.group(1) == "reading" else "write", found.group(2),
            (found.group(3) or "").strip())


def forget_kernel(folder, kernel: str) -> None:
    """Delete JAX's entries of ``kernel`` (files ``KERNEL-<hash>-cache`` and ``-atime``) in
    ``folder``, so that the run, which compiles it anew, writes a fresh entry (JAX does not
    replace an entry it finds); the kernel's entries for other shapes go too and are
    compiled when next needed.  A file that cannot be removed is left."""
    name = re.compile(re.escape(kernel) + r"-[0-9a-f]+-(cache|atime)")
    try:
        with os.scandir(folder) as found:
            paths = [e.path for e in found if name.fullmatch(e.name)
                     and e.is_file(follow_symlinks=False)]
    except OSError:
        return
    for path in paths:
        _remove(path)


def enable_compile_cache(environ=None) -> Path | None:
    """Point JAX at :func:`cache_folder` (through the environment JAX reads when it is
    imported, and its config if it already is and ``environ`` is the process's); returns
    the folder, or None when there is no cache.  A folder the user gave through
    ``JAX_COMPILATION_CACHE_DIR`` is left to JAX as configured."""
    environ = os.environ if environ is None else environ
    if environ.get("JAX_COMPILATION_CACHE_DIR"):
        return Path(environ["JAX_COMPILATION_CACHE_DIR"])
    folder = cache_folder(environ)
    if folder is None:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    if not (folder.is_dir() and os.access(folder, os.W_OK | os.X_OK)):
        return None
    if is_own_folder(environ):            # the package's own folder, not one the user named
        trim_cache(folder, CACHE_LIMIT)
    environ["JAX_COMPILATION_CACHE_DIR"] = str(folder)
    environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", MIN_COMPILE_SECONDS)
    if environ is os.environ and "jax" in sys.modules:  # imported already: set it there too
        import jax

        jax.config.update("jax_compilation_cache_dir", str(folder))
        jax.config.update("jax_persistent_cache_min_compile_time_secs",
                          float(environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]))
    return folder
