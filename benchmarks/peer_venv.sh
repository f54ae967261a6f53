#!/usr/bin/env bash
# A virtual environment for the FetchPickAndPlace-v4 peer: gymnasium-robotics 1.4.2 fails on
# mujoco >= 3.12 (docs/performance.md), so it gets mujoco 3.11, and nothing of this package (which
# needs mujoco >= 4). bench_targets.py runs Fetch in it, beside SpaceArmGrasp-v1 in the project's own:
#   bash benchmarks/peer_venv.sh [.venv-peers]
#   python benchmarks/bench_targets.py --peer-python .venv-peers/bin/python
set -euo pipefail
VENV="${1:-.venv-peers}"
python3 -m venv "$VENV"
"$VENV/bin/pip" install -q "mujoco==3.11.0" "gymnasium-robotics==1.4.2" "gymnasium>=1.2" numpy
"$VENV/bin/python" -c "import gymnasium as g, gymnasium_robotics; g.register_envs(gymnasium_robotics); g.make('FetchPickAndPlace-v4').reset(seed=0); print('peer venv ready:', '$VENV')"
