"""sb3_snn.provenance: a record names the software that made it, without importing it."""

from __future__ import annotations

import platform
import subprocess
import sys

import torch

import gym_spacearm
from sb3_snn.provenance import PACKAGES, software_versions


def test_the_versions_are_the_installed_ones_in_order():
    versions = software_versions(modules=(gym_spacearm,))
    assert list(versions) == ["python", *PACKAGES, "gym_spacearm"]
    assert versions["python"] == platform.python_version() and versions["torch"] == torch.__version__
    assert versions["gym_spacearm"] == gym_spacearm.__version__


def test_a_package_that_is_not_installed_is_named_so():
    assert software_versions(["no-such-distribution-here"])["no-such-distribution-here"] == "not installed"


def test_naming_mujocos_version_does_not_load_mujoco():
    code = "import sys; from sb3_snn.provenance import software_versions; v = software_versions(); " \
           "print(v['mujoco'], 'mujoco' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    import mujoco

    assert result.stdout.split() == [mujoco.__version__, "False"]


def test_the_machine_names_the_cpu_the_cores_and_the_system(monkeypatch, tmp_path):
    import os

    from sb3_snn import provenance

    here = provenance.machine()
    assert here["cores"] == len(os.sched_getaffinity(0)) and here["system"] == platform.platform()
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 7B13\nflags\t: fpu\n")
    monkeypatch.setattr(provenance, "CPUINFO", str(cpuinfo))
    assert provenance.machine()["cpu"] == "AMD EPYC 7B13"
    monkeypatch.setattr(provenance, "CPUINFO", str(tmp_path / "absent"))   # not Linux: platform's word
    monkeypatch.setattr(platform, "processor", lambda: "arm")
    assert provenance.machine()["cpu"] == "arm"
