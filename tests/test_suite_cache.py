"""The suite's kept compilation cache (tests/conftest.py): trimmed oldest first, never a
file that is not one of JAX's entries (suspopt.cli.compile_cache.trim_cache, which trims the
command line's own folder too)."""

import os

from conftest import _suite_cache

from suspopt.cli.compile_cache import trim_cache


def _entry(folder, name, size, mtime):
    path = folder / name
    path.write_bytes(b"x" * size)
    os.utime(path, (mtime, mtime))
    return path


def test_trim_removes_the_oldest_entries_down_to_half_the_limit(tmp_path):
    old = [_entry(tmp_path, f"jit_f-{i}-cache", 100, 1000 + i) for i in range(6)]
    other = _entry(tmp_path, "notes.txt", 10_000, 1)          # not JAX's: never removed
    trim_cache(str(tmp_path), 450)                             # 600 bytes of entries > 450
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted([p.name for p in old[4:]] + [other.name])   # 200 <= 225


def test_trim_keeps_a_cache_under_its_limit(tmp_path):
    kept = [_entry(tmp_path, f"jit_g-{i}-cache", 100, 1000 + i) for i in range(3)]
    trim_cache(str(tmp_path), 300)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in kept)
    trim_cache(str(tmp_path / "missing"), 0)                   # no folder: no error


def test_cache_choice_from_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("SUSPOPT_TESTS_JAX_CACHE", "0")
    assert _suite_cache() is None
    monkeypatch.setenv("SUSPOPT_TESTS_JAX_CACHE", str(tmp_path / "mine"))
    assert _suite_cache() == (str(tmp_path / "mine"), "given")
    monkeypatch.setenv("SUSPOPT_TESTS_JAX_CACHE", "fresh")
    folder, kind = _suite_cache()
    assert kind == "fresh" and os.path.isdir(folder) and not os.listdir(folder)
    os.rmdir(folder)
    monkeypatch.setenv("SUSPOPT_TESTS_JAX_CACHE", "1")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _suite_cache() == (str(tmp_path / "xdg" / "suspopt" / "tests-xla"), "kept")
