#!/usr/bin/env bash
# A virtual environment for the FetchPickAndPlace-v4 peer: gymnasium-robotics 1.4.2 fails on
# mujoco >= 3.12 (docs/performance.md), so it gets mujoco 3.11 and this package (without torch).
#   bash benchmarks/peer_venv.sh [.venv-peers]
#   .venv-peers/bin/python benchmarks/bench_env.py
set -euo pipefail
VENV="${1:-.venv-peers}"
python3 -m venv "$VENV"
"$VENV/bin/pip" install -q "mujoco==3.11.0" "gymnasium-robotics==1.4.2" "gymnasium>=1.2" numpy
"$VENV/bin/pip" install -q --no-deps -e "$(dirname "$0")/.."
"$VENV/bin/python" -c "import gymnasium as g, gym_spacearm, gymnasium_robotics; g.make('FetchPickAndPlace-v4').reset(seed=0); print('peer venv ready:', '$VENV')"
