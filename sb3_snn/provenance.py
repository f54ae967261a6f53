"""What software made a result: the installed releases of the packages a run's numbers depend on.

A simulator's or a learning library's release changes the bits of every trajectory (MuJoCo 4.1's
SIMD kernels, for one), so two runs of the same command on two installations are two samples, not
one result twice. Training and evaluation records carry :func:`software_versions` beside their
numbers, so a reader can tell which runs were made alike. Read from the installed distributions'
metadata: nothing is imported (``sb3_snn`` does not load MuJoCo to name its version).
"""

from __future__ import annotations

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
