"""Shared fixtures: the `dec` CLI binary whose JSON the module must reproduce."""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


def _find_cli():
    """$DEC_CLI, else target/release/dec, else target/debug/dec, else a debug build."""
    given = os.environ.get("DEC_CLI")
    if given:
        return pathlib.Path(given)
    for profile in ("release", "debug"):
        path = REPO / "target" / profile / "dec"
        if path.is_file():
            return path
    subprocess.run(
        ["cargo", "build", "--quiet", "-p", "dec-cli"], cwd=REPO, check=True
    )
    return REPO / "target" / "debug" / "dec"


@pytest.fixture(scope="session")
def cli():
    """Runs `dec ARGS...` and returns its stdout parsed as JSON (exit status 0 asserted)."""
    binary = _find_cli()

    def run(*args):
        done = subprocess.run(
            [str(binary), *map(str, args)], cwd=REPO, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    return run


@pytest.fixture(scope="session")
def cli_error():
    """Runs `dec ARGS...` expecting failure; returns (exit status, stderr line)."""
    binary = _find_cli()

    def run(*args):
        done = subprocess.run(
            [str(binary), *map(str, args)], cwd=REPO, capture_output=True, text=True
        )
        assert done.returncode != 0
        assert done.stdout == ""
        return done.returncode, done.stderr.strip()

    return run


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(autouse=True)
def _in_repo(monkeypatch):
    """Relative paths (params/human.json) mean the same to the module and the CLI."""
    monkeypatch.chdir(REPO)
