#!/usr/bin/env bash
# One virtual environment per NIR importer for benchmarks/nir_frameworks.py, each with the CPU
# build of torch installed first and pinned (a bare torch, or a framework that pulls one, brings a
# multi-GB CUDA build), then this package (editable), then the framework. A triton pulled in
# beside the CPU torch is uninstalled: it made torch-using processes segfault at random here.
#   bash benchmarks/nir_venvs.sh [ROOT] [FRAMEWORK ...]   # default ROOT /work/nirvenvs, all six
#   ROOT/<framework>/bin/python benchmarks/nir_frameworks.py --framework <framework>
# A framework that fails to install leaves its log in ROOT/<framework>.log (the check reports it).
set -uo pipefail
ROOT="${1:-/work/nirvenvs}"
shift || true
FRAMEWORKS=("$@")
[ ${#FRAMEWORKS[@]} -eq 0 ] && FRAMEWORKS=(snntorch norse sinabs rockpool spyx spikingjelly lava-nc)
REPO="$(cd "$(dirname "$0")/.." && pwd)"
TORCH="torch==2.13.0"
mkdir -p "$ROOT"
for fw in "${FRAMEWORKS[@]}"; do
  venv="$ROOT/$fw"; log="$ROOT/$fw.log"
  echo "== $fw -> $venv (log $log)"
  {
    python3 -m venv "$venv" &&
    echo "$TORCH" > "$venv/torch-pin.txt" &&
    "$venv/bin/pip" install -q "$TORCH" &&
    "$venv/bin/pip" install -q -c "$venv/torch-pin.txt" -e "$REPO" &&
    "$venv/bin/pip" install -c "$venv/torch-pin.txt" "$fw" &&
    # snnTorch 1.0.0, Rockpool 3.1.0 and SpikingJelly 2.0.0 import nirtorch for their NIR importers
    # without declaring it
    case "$fw" in snntorch|rockpool|spikingjelly) "$venv/bin/pip" install -q -c "$venv/torch-pin.txt" nirtorch ;; esac
  } > "$log" 2>&1
  status=$?
  if "$venv/bin/pip" show triton > /dev/null 2>&1; then
    "$venv/bin/pip" uninstall -y triton >> "$log" 2>&1
    echo "triton uninstalled" >> "$log"
  fi
  echo "$fw: pip exit $status" | tee -a "$log"
done
