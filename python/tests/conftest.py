"""Shared fixtures: the Rust commands the package is checked against (``harness``, ``plant``),
from ``CYBEROCTOPUS_BIN`` (a folder; ``cargo xtask test`` sets it) or built here with cargo."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def bin_dir() -> Path:
    folder = os.environ.get("CYBEROCTOPUS_BIN")
    if folder:
        return Path(folder)
    cargo = os.environ.get("CARGO", "cargo")
    subprocess.run(
        [cargo, "build", "--release", "-q", "-p", "harness", "-p", "plant"],
        cwd=ROOT,
        check=True,
    )
    return ROOT / "target" / "release"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT
