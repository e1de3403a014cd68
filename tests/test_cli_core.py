"""Command-line basics (the CLI's main in process, stdout and stderr captured at the fd level:
conftest.run_cli; the entry point itself is tested through subprocesses in test_cli_conventions)."""

import json

import pytest
from conftest import run_cli


def run(*args):
    return run_cli(*args)


def test_modes_json_holds_table1():
    r = run("modes", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert round(data["natural_frequencies"]["front"]["bounce_hz"], 4) == 1.1701
    assert round(data["natural_frequencies"]["rear"]["hop_hz"], 4) == 11.9307
    assert set(data["modes"]["front"]) == {"bounce", "hop"}


def test_version_and_help():
    r = run("--version")
    assert r.returncode == 0 and "suspopt" in r.stdout
    r = run("--help")
    assert r.returncode == 0 and "modes" in r.stdout


@pytest.mark.parametrize("args", [["modes", "--vehicle", "missing.toml"], ["modes", "--nope"],
                                  ["nosuchcommand"]])
def test_bad_input_one_line_exit_2(args):
    r = run(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:")
    assert "Traceback" not in r.stderr


def test_parse_numbers():
    from suspopt.cli.main import CliError, parse_numbers

    assert parse_numbers("1,2.5,3") == [1.0, 2.5, 3.0]
    assert parse_numbers("1000:9000:5") == [1000.0, 3000.0, 5000.0, 7000.0, 9000.0]
    for bad in ("1:2", "a,b", "1:2:0", "1:2:x", "", "nan"):
        with pytest.raises(CliError):
            parse_numbers(bad, "--damping")
