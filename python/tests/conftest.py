"""Shared by the tests: the repository, the CLI binary they compare against, and
how to run it."""

import json
import re
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"
BINARY = Path(os.environ.get("STICKSLIP_BIN", ROOT / "target" / "release" / "stickslip"))


def problem_files():
    return sorted(PROBLEMS.glob("*.toml"))


class Cli:
    """One run of the command line: exit code, stdout, the error message."""

    def __init__(self, *args, cwd=ROOT):
        run = subprocess.run([str(BINARY), *map(str, args)], cwd=cwd, capture_output=True, text=True)
        self.code = run.returncode
        self.stdout = run.stdout
        self.stderr = run.stderr

    def json(self):
        return json.loads(self.stdout)

    def message(self):
        """The error message as printed after `error: `."""
        assert self.stderr.startswith("error: "), self.stderr
        return self.stderr[len("error: "):].rstrip("\n")

    def python_message(self):
        """The message as the package words it: an override named as the
        `set={"path": value}` entry a caller writes, not as `--set path=value`."""
        # Only where the message names a value's source (its start, or a list of sources),
        # not a suggested command line in its text.
        return re.sub(
            r'(^|, )--set ([^=\s]+)=(\S+?)(?=: |, |$)', lambda m: f'{m[1]}set={{"{m[2]}": {m[3]}}}', self.message()
        )


@pytest.fixture(scope="session")
def cli():
    if not BINARY.exists():
        pytest.fail(f"{BINARY} is missing: run `cargo build --release` first (or set STICKSLIP_BIN)")
    return Cli


@pytest.fixture(autouse=True)
def in_the_repository(monkeypatch):
    """Problem files are named as the README names them, from the repository's root."""
    monkeypatch.chdir(ROOT)
