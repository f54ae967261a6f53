"""The GPU path's own kernels (gym_spacearm.cuda_launchers), run by numba's CUDA simulator on the
CPU, step the worlds as the CPU launchers do: the same world functions, launched one thread per world."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = r"""
import json, sys
import mujoco, numpy as np
from gym_spacearm.backend import BatchBackend
from gym_spacearm.engine import GraspEngine, TaskSettings
from gym_spacearm.env import MODEL_PATH
from gym_spacearm.launch import CudaSimulatorLaunch

n, steps = 3, int(sys.argv[1])
settings = TaskSettings.from_arguments(variant=("velcro", "floating", "drifting"))
results = {}
for name, launch in (("cpu", None), ("cuda", CudaSimulatorLaunch())):
    model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
    settings.apply_to_model(model)
    engine = GraspEngine(BatchBackend(model, n, 1), settings, launch=launch)
    engine.reset(np.arange(n), [np.random.default_rng(10 + i) for i in range(n)])
    rows = []
    for t, a in enumerate(np.random.default_rng(0).uniform(-1, 1, (steps, n, 7))):
        r = engine.step(a)
        rows.append([r.raw.tolist(), r.reward.tolist(), r.flags.tolist(), engine.observations["geometry"].tolist(),
                     engine.observations["tactile"].tolist(), engine.jacobian().tolist()])
        if t == steps // 2:
            engine.reset(np.array([1]), [np.random.default_rng(99)])
    results[name] = rows
print(json.dumps(results))
"""


def test_the_cuda_kernels_step_the_worlds_as_the_cpu_launchers_do():
    """Three worlds (one of each variant), 12 steps of random actions and a reset midway: rewards, raw
    terms, flags, observations and the Jacobian agree between the CUDA kernels (simulated) and the
    compiled CPU loop."""
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1")
    done = subprocess.run([sys.executable, "-c", SCRIPT, "12"], capture_output=True, text=True, env=env, cwd=ROOT,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    results = json.loads(done.stdout.strip().splitlines()[-1])
    for t, (cpu, cuda) in enumerate(zip(results["cpu"], results["cuda"], strict=True)):
        for name, a, b in zip(("raw", "reward", "flags", "geometry", "tactile", "jacobian"), cpu, cuda, strict=True):
            np.testing.assert_allclose(np.asarray(b, float), np.asarray(a, float), rtol=0, atol=1e-9,
                                       err_msg=f"{name} at step {t}")
