"""The single, vector and tensor envs replay the recorded trajectories to the bit (tests/trajectory_digest.py)."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco

from trajectory_digest import record

#: MuJoCo release -> env kind -> case -> digest (a release changes the bits: each has its own).
RECORDED = Path(__file__).with_name("data") / "trajectory_digests.json"


def test_trajectories_are_bit_identical_to_the_recorded_ones():
    recorded = json.loads(RECORDED.read_text())
    assert mujoco.__version__ in recorded, (
        f"no trajectories recorded for MuJoCo {mujoco.__version__} (only {sorted(recorded)}): record them with "
        "python tests/trajectory_digest.py, in a commit of their own that says why the bits moved")
    assert record() == recorded[mujoco.__version__]
