"""Shared helpers: the repository root and the `armlab` binary the package is compared with
(``$ARMLAB_BIN``, else ``$CARGO_TARGET_DIR/debug/armlab``, else ``target/debug/armlab``)."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _binary():
    candidates = [os.environ.get("ARMLAB_BIN")]
    if os.environ.get("CARGO_TARGET_DIR"):
        candidates.append(os.path.join(os.environ["CARGO_TARGET_DIR"], "debug", "armlab"))
    candidates.append(str(ROOT / "target" / "debug" / "armlab"))
    for c in candidates:
        if c and os.access(c, os.X_OK):
            return c
    return None


class Cli:
    def __init__(self, exe):
        self.exe = exe

    def __call__(self, *args, check=True):
        out = subprocess.run(
            [self.exe, *map(str, args)], cwd=ROOT, capture_output=True, text=True
        )
        if check and out.returncode != 0:
            raise AssertionError(f"armlab {' '.join(map(str, args))}: {out.stderr}")
        return out

    def json(self, *args):
        return json.loads(self(*args, "--json").stdout)

    def error(self, *args):
        """The one-line message of a failing command, without the `armlab: ` prefix."""
        out = self(*args, check=False)
        assert out.returncode == 2, (out.returncode, out.stderr)
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1, out.stderr
        assert lines[0].startswith("armlab: ")
        return lines[0][len("armlab: "):]


@pytest.fixture(scope="session")
def cli():
    exe = _binary()
    if exe is None:
        pytest.skip("no armlab binary (build it with `cargo build`, or set ARMLAB_BIN)")
    return Cli(exe)


@pytest.fixture(autouse=True)
def _in_root(monkeypatch):
    # Scene paths relative to the repository, as the CLI sees them.
    monkeypatch.chdir(ROOT)
