"""The NIR graphs in other frameworks (benchmarks/nir_frameworks.py): the committed results and the docs
agree (default run), and the check on a small budget for each framework whose venv exists (slow:
heavy optional dependencies, one venv per framework made by benchmarks/nir_venvs.sh; NIR_VENVS names
their folder, default /work/nirvenvs). A framework importable in this interpreter runs here instead."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "nir_frameworks.py"
VENVS = Path(os.environ.get("NIR_VENVS", "/work/nirvenvs"))
#: framework -> (its Python module, whether it reproduces the policy: see docs/nir.md's table)
FRAMEWORKS = {"snntorch": ("snntorch", True), "norse": ("norse", True), "sinabs": ("sinabs", True),
              "spikingjelly": ("spikingjelly", True), "spyx": ("spyx", False), "rockpool": ("rockpool", False)}
BUDGET = ["--observations", "400", "--trials", "1", "--n-envs", "10"]

RESULTS = ROOT / "results" / "nir" / "frameworks"


def test_the_docs_table_is_the_committed_results_and_four_frameworks_reproduce_the_policy():
    """docs/nir.md quotes results/nir/frameworks/README.md's rows (made by --summarize from the JSONs);
    at least four frameworks give the torch policy's actions within float32 rounding and its lift
    rate within 2 points on the same 100 episodes, with the same task software."""
    table = [line for line in (RESULTS / "README.md").read_text().splitlines() if line.startswith("| ")]
    docs = (ROOT / "docs" / "nir.md").read_text()
    assert len(table) >= 8
    for row in table:
        assert row in docs, row
    torch_record = json.loads((RESULTS / "torch.json").read_text())
    torch_lift = torch_record["closed_loop"]["framework"]["lifted_rate"]
    assert torch_record["closed_loop"]["framework"]["episodes"] == 100
    reproduced = []
    for path in sorted(RESULTS.glob("*.json")):
        record = json.loads(path.read_text())
        if path.stem in ("torch", "nir_actor") or not record.get("actions"):
            continue
        loop = record["closed_loop"]["framework"]
        same = all(record["versions"][k] == torch_record["versions"][k] for k in ("mujoco", "numpy", "torch"))
        if (record["actions"]["normalized"]["max_abs_error_vs_policy"] <= 1e-5 and loop["episodes"] == 100
                and abs(loop["lifted_rate"] - torch_lift) <= 0.02 and same):
            reproduced.append(path.stem)
            assert f"| {path.stem} |" in docs and ("| yes |" in next(r for r in table if r.startswith(f"| {path.stem} |")))
    assert len(reproduced) >= 4, reproduced


def _python_for(framework: str) -> str | None:
    if importlib.util.find_spec(FRAMEWORKS[framework][0]) is not None:
        return sys.executable
    python = VENVS / framework / "bin" / "python"
    return str(python) if python.is_file() else None


def _run(python: str, framework: str, out: Path) -> dict:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    result = subprocess.run([python, str(SCRIPT), "--framework", framework, "--out", str(out), *BUDGET],
                            capture_output=True, text=True, timeout=1800, env=env, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads((out / f"{framework}.json").read_text())


@pytest.fixture(scope="module")
def torch_lifts(tmp_path_factory):
    out = tmp_path_factory.mktemp("torch")
    python = next((p for p in map(_python_for, FRAMEWORKS) if p), sys.executable)
    return _run(python, "torch", out)["closed_loop"]["framework"]["lifted_per_trial"]


@pytest.mark.slow
@pytest.mark.parametrize("framework", list(FRAMEWORKS))
def test_the_framework_imports_and_runs_the_policy(framework, tmp_path, torch_lifts):
    python = _python_for(framework)
    if python is None:
        pytest.skip(f"{framework}: not importable here and no venv at {VENVS / framework} (bash benchmarks/nir_venvs.sh)")
    record = _run(python, framework, tmp_path)
    reproduces = FRAMEWORKS[framework][1]
    if framework == "rockpool":  # its importer reads tau_mem from every LIF node (docs/nir.md)
        assert "tau_mem" in record["import_error"]
        return
    assert record.get("import_error") is None, record.get("traceback")
    error = record["actions"]["normalized"]["max_abs_error_vs_policy"]
    if not reproduces:  # Spyx's LIF spikes from the previous step's membrane and resets by subtraction
        assert error > 1e-2
        return
    assert error <= 1e-5
    lifted = record["closed_loop"]["framework"]["lifted_per_trial"]
    assert abs(lifted[0] - torch_lifts[0]) <= 1  # 10 episodes: within one episode of the torch policy
