"""The command line keeps what XLA compiles for the next run (suspopt.cli.compile_cache):
a second ``suspopt`` process loads the kernels the first compiled, with the same output;
the user's JAX cache and the opt-out are respected; a folder that cannot be made is no
reason to fail."""

import json
import os
import subprocess
import sys

from suspopt.cli.compile_cache import CACHE_ENV, cache_folder, enable_compile_cache

ARGS = ["trips", "--json", "--speeds-kmh", "100,80,20"]
#: a second process that counts JAX's persistent-cache hits and misses, then runs the CLI
COUNTING = """
import sys, jax.monitoring
events = {"hits": 0, "misses": 0}
def count(event, **kwargs):
    if event == "/jax/compilation_cache/cache_hits": events["hits"] += 1
    if event == "/jax/compilation_cache/cache_misses": events["misses"] += 1
jax.monitoring.register_event_listener(count)
from suspopt.cli.app import main
sys.argv = ["suspopt"] + sys.argv[1:]
code = main()
print("EVENTS", events["hits"], events["misses"], file=sys.stderr)
sys.exit(code)
"""


def _env(tmp_path, **extra):
    """The tests' environment without any JAX cache, XDG_CACHE_HOME in ``tmp_path``."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("JAX_COMPILATION_CACHE", "JAX_PERSISTENT_CACHE"))
           and k != CACHE_ENV}
    return {**env, "XDG_CACHE_HOME": str(tmp_path / "xdg"), **extra}


def test_a_second_run_loads_what_the_first_compiled(tmp_path):
    env = _env(tmp_path)
    first = subprocess.run([sys.executable, "-m", "suspopt.cli", *ARGS], env=env,
                           capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    folder = tmp_path / "xdg" / "suspopt" / "xla"
    entries = sorted(p.name for p in folder.iterdir())
    assert entries, "the first run cached nothing"
    second = subprocess.run([sys.executable, "-c", COUNTING, *ARGS], env=env,
                            capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stderr
    hits, misses = (int(x) for x in second.stderr.split("EVENTS")[1].split())
    assert hits >= len(entries) > 0 and misses == 0, (hits, misses, len(entries))
    assert json.loads(second.stdout) == json.loads(first.stdout)
    assert sorted(p.name for p in folder.iterdir()) == entries  # nothing compiled anew


def test_the_users_jax_cache_wins_and_nothing_is_added(tmp_path):
    env = {"JAX_COMPILATION_CACHE_DIR": str(tmp_path / "mine"),
           "XDG_CACHE_HOME": str(tmp_path / "xdg")}
    assert enable_compile_cache(env) == tmp_path / "mine"
    assert env == {"JAX_COMPILATION_CACHE_DIR": str(tmp_path / "mine"),
                   "XDG_CACHE_HOME": str(tmp_path / "xdg")}
    assert not (tmp_path / "xdg").exists() and not (tmp_path / "mine").exists()


def test_opt_out_and_a_chosen_folder(tmp_path):
    for off in ("0", "off", "", "No"):
        env = {CACHE_ENV: off, "XDG_CACHE_HOME": str(tmp_path / "xdg")}
        assert cache_folder(env) is None and enable_compile_cache(env) is None
        assert "JAX_COMPILATION_CACHE_DIR" not in env
    assert not (tmp_path / "xdg").exists()
    env = {CACHE_ENV: str(tmp_path / "here" / "xla")}
    assert enable_compile_cache(env) == tmp_path / "here" / "xla"
    assert env["JAX_COMPILATION_CACHE_DIR"] == str(tmp_path / "here" / "xla")
    assert env["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] == "0"
    assert (tmp_path / "here" / "xla").is_dir()


def test_default_folder_under_xdg_or_home(tmp_path):
    assert cache_folder({"XDG_CACHE_HOME": str(tmp_path)}) == tmp_path / "suspopt" / "xla"
    home = cache_folder({})
    assert home == type(home)(os.path.expanduser("~")) / ".cache" / "suspopt" / "xla"


def test_a_folder_that_cannot_be_made_means_no_cache(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder", encoding="utf-8")
    env = {"XDG_CACHE_HOME": str(blocker)}
    assert enable_compile_cache(env) is None
    assert "JAX_COMPILATION_CACHE_DIR" not in env
    assert blocker.read_text(encoding="utf-8") == "not a folder"
    r = subprocess.run([sys.executable, "-m", "suspopt.cli", "modes", "--json"],
                       env=_env(tmp_path, XDG_CACHE_HOME=str(blocker)), capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0 and r.stderr == "", r.stderr


def _entries(folder, sizes):
    """JAX-like entries of ``sizes`` bytes, oldest first (modification times 1 s apart)."""
    folder.mkdir(parents=True, exist_ok=True)
    for k, size in enumerate(sizes):
        path = folder / f"jit_kernel{k}-{k:064x}-cache"
        path.write_bytes(b"x" * size)
        os.utime(path, (1_000_000 + k, 1_000_000 + k))
    return [f"jit_kernel{k}-{k:064x}-cache" for k in range(len(sizes))]


def test_the_default_folder_is_trimmed_and_a_named_one_is_not(tmp_path, monkeypatch):
    import suspopt.cli.compile_cache as cc

    monkeypatch.setattr(cc, "CACHE_LIMIT", 2000)
    env = {"XDG_CACHE_HOME": str(tmp_path / "xdg")}
    own = tmp_path / "xdg" / "suspopt" / "xla"
    names = _entries(own, [500] * 6)
    assert enable_compile_cache(env) == own
    assert sorted(p.name for p in own.iterdir()) == sorted(names[-2:])
    mine = tmp_path / "mine"
    names = _entries(mine, [500] * 6)
    assert enable_compile_cache({CACHE_ENV: str(mine)}) == mine
    assert sorted(p.name for p in mine.iterdir()) == sorted(names)


def test_an_entry_cut_short_is_a_silent_miss_healed_in_the_own_folder(tmp_path):
    """JAX writes each cache entry in place and never replaces one it finds: a run stopped
    while JAX wrote one (an interrupt ends the process at once; a kill) left it truncated,
    and every later run printed JAX's warning (two lines a kernel) and compiled that kernel
    anew.  Now a later run says nothing and prints the same output; in the package's own
    folder the kernel's entries are written afresh, and a folder the user names is left as
    it is (here the same folder, named: JAX's keys depend on the folder's path)."""
    args = [sys.executable, "-m", "suspopt.cli", *ARGS]     # two kernels, 2.7 and 13 kB
    first = subprocess.run(args, env=_env(tmp_path), capture_output=True, text=True,
                           timeout=300)
    assert first.returncode == 0, first.stderr
    own = tmp_path / "xdg" / "suspopt" / "xla"
    entries = sorted(p.name for p in own.glob("*-cache"))
    cut = max(entries, key=lambda n: (own / n).stat().st_size)  # one kernel's largest entry
    short = (own / cut).read_bytes()[:100]
    (own / cut).write_bytes(short)
    for env in (_env(tmp_path, **{CACHE_ENV: str(own)}), _env(tmp_path)):
        again = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300)
        assert again.returncode == 0 and again.stderr == "", again.stderr
        assert json.loads(again.stdout) == json.loads(first.stdout)
        if CACHE_ENV in env:                            # a named folder: as it was
            assert sorted(p.name for p in own.glob("*-cache")) == entries
            assert (own / cut).read_bytes() == short
    # the own folder healed: the entry written anew (the kernel's entries for other shapes
    # that the run had loaded before are gone: compiled again when next needed)
    assert (own / cut).is_file() and (own / cut).read_bytes() != short
    assert set(p.name for p in own.glob("*-cache")) <= set(entries)


def test_an_entry_that_cannot_be_written_is_one_line_and_leaves_no_part(tmp_path):
    """A full disk (here a file size limit, RLIMIT_FSIZE: EFBIG on the larger entries) made
    JAX print its two-line warning for each kernel it could not write and leave the part it
    wrote, an entry cut short for every later run.  Now: one line naming the folder and the
    error, the same output, no part left in the own folder; the next run is silent."""
    args = [sys.executable, "-m", "suspopt.cli", *ARGS]     # two kernels, 2.7 and 13 kB
    # the limit set by a small Python that then becomes the command (exec), not by a
    # preexec_fn: forking this process, where JAX runs threads, could deadlock the child
    limited = [sys.executable, "-c", "import os, resource, sys; resource.setrlimit("
               "resource.RLIMIT_FSIZE, (4000, 4000)); os.execv(sys.executable, sys.argv[1:])",
               *args]
    own = tmp_path / "xdg" / "suspopt" / "xla"
    full = subprocess.run(limited, env=_env(tmp_path), capture_output=True, text=True,
                          timeout=300)
    assert full.returncode == 0, full.stderr
    lines = full.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: warning: could not write to "
                                                   f"the compile cache {own} ("), lines
    assert "File too large" in lines[0]
    sizes = [p.stat().st_size for p in own.glob("*-cache")]
    assert sizes and max(sizes) < 4000                 # only the entries written whole
    again = subprocess.run(args, env=_env(tmp_path), capture_output=True, text=True,
                           timeout=300)
    assert again.returncode == 0 and again.stderr == "", again.stderr
    assert json.loads(again.stdout) == json.loads(full.stdout)
    assert max(p.stat().st_size for p in own.glob("*-cache")) > 4000


def test_jax_cache_failures_as_the_command_line_reads_them():
    from suspopt.cli.compile_cache import cache_failure

    assert cache_failure("Error reading persistent compilation cache entry for "
                         "'jit_mean_squares': error: Error -5 while decompressing data") == (
        "read", "jit_mean_squares", "error: Error -5 while decompressing data")
    assert cache_failure("Error writing persistent compilation cache entry for "
                         "'jit__probe': OSError: [Errno 28] No space left on device") == (
        "write", "jit__probe", "OSError: [Errno 28] No space left on device")
    assert cache_failure("Error reading something else") is None
