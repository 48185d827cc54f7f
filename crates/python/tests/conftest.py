"""Shared fixtures: the command line and the Rust reference stepper the Python results are checked
against. ``scripts/test-all.sh`` passes them as ``ALTRUIST_BIN`` and ``ALTRUIST_REFERENCE``; run
alone, pytest builds them with cargo (dev profile, as ``cargo test`` does)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]


def _cargo_built(env_var: str, args: list[str], relative: str) -> Path:
    given = os.environ.get(env_var)
    if given:
        path = Path(given)
        assert path.is_file(), f"{env_var}={given} is not a file"
        return path
    subprocess.run(["cargo", "build", "--quiet", *args], cwd=REPO, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    path = target / "debug" / relative
    assert path.is_file(), f"cargo built no {path}"
    return path


@pytest.fixture(scope="session")
def altruist_cli() -> Path:
    """The ``altruist`` command line."""
    return _cargo_built("ALTRUIST_BIN", ["-p", "altruist", "--bin", "altruist"], "altruist")


@pytest.fixture(scope="session")
def reference_stepper() -> Path:
    """``crates/python/examples/reference.rs``: stepping in Rust alone."""
    return _cargo_built("ALTRUIST_REFERENCE", ["-p", "altruist-python", "--example", "reference"], "examples/reference")
