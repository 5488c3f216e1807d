"""The type stubs (`cyberoctopus/_native.pyi`) describe the extension module as it is: mypy's
stubtest compares every name, signature and class in them with the module at run time."""

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mypy", reason="mypy is not installed (pip install ./python[test])")


def test_the_stubs_match_the_module():
    allowlist = Path(__file__).with_name("stubtest-allowlist.txt")
    result = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "cyberoctopus._native",
         "--allowlist", str(allowlist)],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr
