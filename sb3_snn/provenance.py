"""What made a result: the installed releases of the packages a run's numbers depend on, and the machine.

A simulator's or a learning library's release changes the bits of every trajectory (MuJoCo 4.1's
SIMD kernels, for one), so two runs of the same command on two installations are two samples, not
one result twice. Training and evaluation records carry :func:`software_versions` beside their
numbers, so a reader can tell which runs were made alike. Read from the installed distributions'
metadata: nothing is imported (``sb3_snn`` does not load MuJoCo to name its version).

The same release on another CPU is another sample too (the main job's seed 0 lifted in 88 % and
76 % on two machines with MuJoCo 4.0.1; another CPU may take other code paths and round sums
differently), so the records carry :func:`machine` as well.
"""

from __future__ import annotations

import os
import platform
from collections.abc import Iterable
from importlib import metadata
from types import ModuleType

#: The distributions whose release changes a run's numbers (the simulator, the env API, the learner).
PACKAGES = ("mujoco", "gymnasium", "stable-baselines3", "torch", "numpy")


def software_versions(packages: Iterable[str] = PACKAGES, modules: Iterable[ModuleType] = ()) -> dict[str, str]:
    """``{"python": "3.11.7", "mujoco": "4.1.0", ...}``: Python's version, each distribution's
    installed version (``"not installed"`` where absent), in ``packages``' order, then each of
    ``modules``' ``__version__`` under its name (for a package run from its source checkout, whose
    installed metadata may be older than the code: ``modules=(gym_spacearm,)``)."""
    versions = {"python": platform.python_version()}
    for name in packages:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    for module in modules:
        versions[module.__name__] = str(getattr(module, "__version__", "unknown"))
    return versions


#: Where Linux names the CPU model.
CPUINFO = "/proc/cpuinfo"


def machine() -> dict[str, object]:
    """``{"cpu": "Intel(R) Xeon(R) ...", "cores": 2, "system": "Linux-6.1-x86_64-with-glibc2.36"}``:
    the CPU model (``/proc/cpuinfo``'s ``model name``; ``platform.processor()`` where that file is
    absent, ``"unknown"`` where both say nothing), the cores this process may use, and the OS."""
    cpu = ""
    try:
        with open(CPUINFO) as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), "")
    except OSError:
        pass
    cpu = cpu or platform.processor() or "unknown"
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu": cpu, "cores": cores, "system": platform.platform()}
