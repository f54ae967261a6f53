"""The energy table: measured rates on shared observations, formatted as Markdown and CSV."""

from __future__ import annotations

import csv
import io

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import sb3_snn  # noqa: F401
from gym_spacearm import MAX_EPISODE_STEPS
from gym_spacearm.scripted import scripted_observations
from gym_spacearm.wrappers import flatten_observations as flatten_for
from sb3_snn.energy import PRECISIONS, EnergyCosts, ann_breakdown, ann_energy, snn_breakdown, snn_energy
from sb3_snn.energy_report import breakdown_markdown, energy_table, main, to_csv, to_markdown
from spacearm_lab import energy_report as spacearm_lab_energy_report

SMALL = {"hidden_sizes": [32]}


def _model(policy, obs_mode="multimodal"):
    return PPO(policy, gym.make("SpaceArmGrasp-v1", obs_mode=obs_mode), n_steps=64, batch_size=32,
               policy_kwargs=SMALL, seed=0, device="cpu")


@pytest.fixture(scope="module")
def raw_observations():
    return scripted_observations(episodes=1)


def test_rows_match_the_energy_models(raw_observations):
    snn, ann = _model("SNNPolicy"), _model("ANNPolicy")
    obs = flatten_for(raw_observations, 58)
    rows = energy_table({"SNN": snn.policy, "ANN": ann.policy}, obs)
    s, a = rows
    assert (s.kind, a.kind) == ("snn", "ann")
    assert s.batch == a.batch == len(obs) == MAX_EPISODE_STEPS
    assert s.steps == snn.policy.num_steps and a.steps == 1
    assert s.sizes == a.sizes == (58, 32, 7)
    assert 0 < s.rate < 1 and 0 < s.out_rate <= 1 and 0 < s.input_rate <= 1
    for name, precision in PRECISIONS.items():     # the executed count, one inference
        costs = EnergyCosts(precision)
        expected = snn_breakdown((58, 32, 7), s.steps, (s.rate,), s.input_rate, costs)
        assert s.executed_nj[name] == pytest.approx(expected.energy_nj, rel=1e-9)
        assert s.executed_memory_nj[name] == pytest.approx(expected.memory_nj, rel=1e-9)
        expected = ann_breakdown((58, 32, 7), a.input_rate, (a.rate,), costs)
        assert a.executed_nj[name] == pytest.approx(expected.energy_nj, rel=1e-9)
        assert s.savings[f"executed {name}"] == pytest.approx(1 - s.executed_nj[name] / a.executed_nj[name])
    # the paper's, B = T = 1 (its r_in is the share of inputs > 0)
    assert s.paper_nj == pytest.approx(snn_energy(1, 1, 58, 32, 7, s.rate, s.out_rate) * 1e9, rel=1e-6)
    r_pos = float((obs > 0).mean())
    assert a.paper_nj == pytest.approx(ann_energy(1, 1, 58, 32, 7, r_pos, a.rate) * 1e9, rel=1e-6)
    assert s.savings["paper"] == pytest.approx(1 - s.paper_nj / a.paper_nj)
    assert a.savings is None
    md = to_markdown(rows)
    header = md.splitlines()[0]
    assert header.startswith("| model | B | T | N0 | N1 | N2 | r_in | r (r_out) | r_mem | executed fp32 (nJ)")
    assert header.index("executed fp32") < header.index("executed int8") < header.index("paper eqs. (7)-(8) (nJ)")
    assert header.endswith("| saving, executed fp32 | saving, executed int8 | saving, paper |")
    assert "mJ" not in header and len(md.splitlines()) == 4
    parsed = list(csv.DictReader(io.StringIO(to_csv(rows))))
    assert [r["model"] for r in parsed] == ["SNN", "ANN"]
    assert float(parsed[0]["executed_fp32_nJ"]) == pytest.approx(s.executed_nj["fp32"]) == s.energy_nj_per_inference
    assert float(parsed[0]["saving_paper"]) == pytest.approx(s.savings["paper"])
    details = breakdown_markdown(rows)
    assert "SNN, fp32:" in details and "ANN, int8:" in details and "Break-even spike rate" in details


def test_a_table_without_an_ann_row_has_no_empty_saving_column(raw_observations):
    rows = energy_table({"SNN": _model("SNNPolicy").policy}, flatten_for(raw_observations, 58))
    header = to_markdown(rows).splitlines()[0]
    assert header.endswith("| paper eqs. (7)-(8) (nJ) |") and "saving" not in header
    assert "saving" not in to_csv(rows).splitlines()[0]


def test_flatten_for_each_obs_mode(raw_observations):
    assert flatten_for(raw_observations, 58).shape == (MAX_EPISODE_STEPS, 58)
    uni = flatten_for(raw_observations, 39)
    np.testing.assert_array_equal(uni, flatten_for(raw_observations, 58)[:, :39])
    with pytest.raises(ValueError, match="n_inputs must be the size of an obs_mode"):
        flatten_for(raw_observations, 12)


def test_spacearm_script_with_vecnormalize_stats_and_two_obs_modes(tmp_path, capsys):
    """spacearm_lab.energy_report (examples/energy_report.py): scripted SpaceArm states, flattened per model,
    normalised per model."""
    snn = _model("SNNPolicy")
    snn.save(tmp_path / "snn")
    ann = _model("ANNPolicy", obs_mode="unimodal")
    ann.save(tmp_path / "ann")
    stats = VecNormalize(DummyVecEnv([lambda: gym.make("SpaceArmGrasp-v1", obs_mode="unimodal")]))
    stats.save(str(tmp_path / "ann_stats.pkl"))
    code = spacearm_lab_energy_report.main([
        f"snn={tmp_path / 'snn.zip'}", f"ann={tmp_path / 'ann.zip'}:{tmp_path / 'ann_stats.pkl'}",
        "--episodes", "1", "--csv", str(tmp_path / "t.csv"), "--markdown", str(tmp_path / "t.md")])
    assert code == 0
    out = capsys.readouterr().out
    assert "| snn |" in out and "| ann |" in out and "%" in out
    assert (tmp_path / "t.csv").read_text().startswith("model,kind,B,T,sizes,r_in")
    assert (tmp_path / "t.md").read_text() == out


def test_cli_rejects_a_bad_spec(tmp_path, capsys):
    np.save(tmp_path / "obs.npy", np.zeros((2, 3)))
    with pytest.raises(SystemExit) as err:
        main(["just_a_path.zip", "--observations", str(tmp_path / "obs.npy")])
    assert err.value.code == 2
    assert "NAME=MODEL.zip" in capsys.readouterr().err


def test_generic_cli_on_saved_observations_of_any_env(tmp_path, capsys):
    """python -m sb3_snn.energy_report needs no SpaceArm: a model of Pendulum-v1 on saved observations."""
    model = PPO("SNNPolicy", "Pendulum-v1", policy_kwargs=SMALL, n_steps=64, batch_size=32, device="cpu", seed=0)
    model.save(tmp_path / "pendulum")
    env = gym.make("Pendulum-v1")
    np.save(tmp_path / "obs.npy", np.stack([env.observation_space.sample() for _ in range(50)]))
    assert main([f"p={tmp_path / 'pendulum.zip'}", "--observations", str(tmp_path / "obs.npy")]) == 0
    out = capsys.readouterr().out
    assert "| p | 50 | 5 | 3 | 32 | 1 |" in out
    assert main([f"p={tmp_path / 'pendulum.zip'}", "--observations", str(tmp_path / "obs.npy"), "--breakdown"]) == 0
    out = capsys.readouterr().out
    assert "SNN, fp32:" in out and "| hidden1 | mac | compute |" in out and "SNN, int8:" in out
    np.save(tmp_path / "wrong.npy", np.zeros((5, 4)))
    with pytest.raises(SystemExit) as err:
        main([f"p={tmp_path / 'pendulum.zip'}", "--observations", str(tmp_path / "wrong.npy")])
    assert err.value.code == 2 and "must be a (B, 3) array" in capsys.readouterr().err
