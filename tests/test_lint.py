"""The code passes the project's lint configuration (pyproject.toml's [tool.ruff]), as CI runs it."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    beside = Path(sys.executable).parent / "ruff"   # the venv's, where pytest runs from one
    ruff = str(beside) if beside.is_file() else shutil.which("ruff")
    assert ruff, "ruff is installed by the dev extra (pip install -e '.[dev]')"
    result = subprocess.run([ruff, "check", "."], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
