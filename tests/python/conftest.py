"""Shared fixtures of the Python tests (run by ctest: tests/CMakeLists.txt sets the paths).

TCPFINGER_CLI is the command line program, TCPFINGER_SOURCE_DIR the source tree; every test
works in its own temporary folder (pytest's tmp_path).
"""

import os
import pathlib
import subprocess
from collections.abc import Callable

import pytest

SOURCE_DIR = pathlib.Path(
    os.environ.get("TCPFINGER_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2])
)
EXAMPLES = SOURCE_DIR / "examples"


def example_configs() -> list[pathlib.Path]:
    """Every bundled example config, as tests/golden/check_examples.sh runs them."""
    return sorted(EXAMPLES.glob("*.toml")) + sorted((EXAMPLES / "fit").glob("*.toml"))


@pytest.fixture
def cli() -> Callable[..., subprocess.CompletedProcess[str]]:
    """Runs the tcpfinger program with arguments; returns the completed process."""
    program = os.environ.get("TCPFINGER_CLI")
    if not program:
        pytest.fail("TCPFINGER_CLI is not set (run the tests with ctest)")

    def run(*args: str | os.PathLike[str], cwd: os.PathLike[str] | None = None,
            check: bool = True) -> subprocess.CompletedProcess[str]:
        p = subprocess.run([program, *map(str, args)], cwd=cwd, capture_output=True, text=True)
        if check and p.returncode != 0:
            command = " ".join(map(str, args))
            raise AssertionError(f"tcpfinger {command}: exit {p.returncode}: {p.stderr}")
        return p

    return run


def error_line(stderr: str) -> str:
    """The command line's error line without "error: " (what the Python exception says)."""
    lines = [line for line in stderr.splitlines() if line.startswith("error: ")]
    assert len(lines) == 1, stderr
    return lines[0][len("error: "):]


def body(path: os.PathLike[str]) -> str:
    """A run record or fitted config without its comment lines (command line, paths)."""
    text = pathlib.Path(path).read_text()
    return "".join(line + "\n" for line in text.splitlines() if not line.startswith("#"))
