"""Shared fixtures: the CLI binary the Python results are compared with.

The binary is $PUMPGRIND_BIN, else target/debug/pumpgrind of this repository (built by
`cargo test` / `cargo build`); the tests fail, not skip, when it is missing.
"""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _binary() -> str:
    b = os.environ.get("PUMPGRIND_BIN") or str(ROOT / "target" / "debug" / "pumpgrind")
    if not os.path.exists(b):
        pytest.fail(f"the pumpgrind binary is missing at {b}: run `cargo build` (or set PUMPGRIND_BIN)")
    return b


def run(*args: str, code: int = 0) -> subprocess.CompletedProcess:
    p = subprocess.run([_binary(), *args], capture_output=True, text=True)
    assert p.returncode == code, (args, p.returncode, p.stderr)
    return p


@pytest.fixture
def cli():
    """`cli("tf", "--bore", "80", ...)`: the parsed `--json` output of the CLI (`code=1`: a
    run whose targets are not all met, which prints its JSON and exits 1)."""

    def go(*args: str, code: int = 0):
        return json.loads(run(*args, "--json", code=code).stdout)

    return go


@pytest.fixture
def cli_error():
    """`cli_error(args...)`: the CLI's one-line message (after `error: `) for bad input,
    checking the exit code 2 (`code=1`: for a numerical failure)."""

    def go(*args: str, code: int = 2) -> str:
        p = run(*args, code=code)
        line = p.stderr.strip()
        assert line.count("\n") == 0, line
        assert line.startswith("error: "), line
        return line[len("error: "):]

    return go


@pytest.fixture
def cli_csv():
    """`cli_csv(args...)`: the CSV rows the CLI writes with `--csv -`, as floats."""

    def go(*args: str):
        out = run(*args, "--csv", "-").stdout.strip().splitlines()
        header = out[0].split(",")
        rows = [[float(x) for x in line.split(",")] for line in out[1:]]
        return header, rows

    return go
