"""Shared fixtures: the repository's examples and the command line to compare with."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"


def _cli() -> pathlib.Path:
    given = os.environ.get("PROFICIO_CLI")
    if given:
        return pathlib.Path(given)
    for profile in ("release", "debug"):
        path = ROOT / "target" / profile / "proficio"
        if path.exists():
            return path
    pytest.exit(
        "the command line is needed to compare with: build it (`cargo build`) or set PROFICIO_CLI",
        returncode=2,
    )


@pytest.fixture(scope="session")
def cli():
    """Runs `proficio ARGS` and returns (status, stdout, stderr)."""
    path = _cli()

    def run(*args):
        done = subprocess.run(
            [str(path), *map(str, args)], capture_output=True, text=True, cwd=ROOT
        )
        return done.returncode, done.stdout, done.stderr

    return run


@pytest.fixture(scope="session")
def examples():
    return EXAMPLES
