"""The Gymnasium API of SpaceArmGrasp-v1: make, spaces, checkers, info, stages, bad input, seeding."""

from __future__ import annotations

import pickle
import re
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from gym_spacearm import REWARD_TERMS, SpaceArmGraspEnv, apply_obs_mode
from gym_spacearm import rewards as R
from gym_spacearm.control import ControlConfig
from gym_spacearm.env import MAX_EPISODE_STEPS
from gym_spacearm.layout import GEOMETRY, SEMANTIC, TACTILE
from gym_spacearm.microgravity import VARIANTS, MicrogravityConfig
from gym_spacearm.objects import OBJECT_KIND_NAMES
from gym_spacearm.start import ResetConfig

OBS_SIZES = {"multimodal": 58, "unimodal": 39}


@pytest.mark.parametrize("obs_mode", ["multimodal", "unimodal", "dict"])
def test_quick_start_and_spaces(make_env, obs_mode):
    env = make_env(obs_mode=obs_mode, render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    assert isinstance(reward, float) and not terminated and not truncated
    assert env.action_space.shape == (7,) and env.action_space.dtype == np.float32
    if obs_mode == "dict":
        assert set(obs) == {"geometry", "tactile", "semantic"}
        assert [obs[k].shape[0] for k in ("geometry", "tactile", "semantic")] == [39, 13, 6]
    else:
        assert obs.shape == (OBS_SIZES[obs_mode],) and obs.dtype == np.float32
    for space in (env.observation_space.spaces.values() if obs_mode == "dict" else [env.observation_space]):
        assert np.isfinite(space.low).all() and np.isfinite(space.high).all()


def test_registered_with_time_limit(make_env):
    env = make_env()
    assert env.spec.max_episode_steps == MAX_EPISODE_STEPS
    assert env.unwrapped.dt == pytest.approx(0.02)      # 50 Hz control
    env.reset(seed=0)
    for step in range(MAX_EPISODE_STEPS):
        *_, terminated, truncated, _ = env.step(np.zeros(7, dtype=np.float32))
        if terminated or truncated:
            assert truncated and step == MAX_EPISODE_STEPS - 1
            break
    else:
        pytest.fail(f"no truncation in {MAX_EPISODE_STEPS} steps")


def test_make_without_import_in_a_fresh_process():
    code = ("import gymnasium, sys; env = gymnasium.make('gym_spacearm:SpaceArmGrasp-v1');"
            "obs, _ = env.reset(seed=0); assert obs.shape == (58,);"
            "assert 'gym_spacearm' in sys.modules; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
@pytest.mark.parametrize("obs_mode", ["multimodal", "unimodal", "dict"])
def test_gymnasium_and_sb3_env_checkers(obs_mode):
    # Gymnasium's checker on the env with only the obs_mode wrapper (what make adds on top is its own).
    env = apply_obs_mode(SpaceArmGraspEnv(), obs_mode)
    gym_check_env(env, skip_render_check=True)
    env.close()
    env = gym.make("SpaceArmGrasp-v1", obs_mode=obs_mode)
    sb3_check_env(env, warn=True)
    env.close()


@pytest.mark.parametrize("control_mode,dim", [("ee_delta", 7), ("joint", 8)])
def test_control_modes(make_env, control_mode, dim):
    env = make_env(control_mode=control_mode)
    env.reset(seed=0)
    assert env.action_space.shape == (dim,)
    q0 = env.unwrapped.data.qpos[:7].copy()
    action = np.zeros(dim, dtype=np.float32)
    action[0] = 1.0
    for _ in range(5):
        env.step(action)
    assert np.abs(env.unwrapped.data.qpos[:7] - q0).max() > 0.01


@pytest.mark.parametrize("stage", [1, 2, 3])
def test_reward_is_the_sum_of_weighted_terms(make_env, stage):
    env = make_env(stage=stage)
    env.reset(seed=stage)
    weights = env.unwrapped.stages[stage - 1].reward_weights
    rng = np.random.default_rng(stage)
    for _ in range(30):
        _, reward, *_, info = env.step(rng.uniform(-1, 1, 7).astype(np.float32))
        assert info["stage"] == stage
        total = sum(info[f"reward_{t}"] for t in REWARD_TERMS)
        assert reward == pytest.approx(total, abs=1e-9)
        for t in REWARD_TERMS:
            assert info[f"reward_{t}"] == pytest.approx(weights[t] * info[f"raw_{t}"])
        for key in ("approached", "grasped", "lifted", "is_success"):
            assert isinstance(info[key], bool)


def test_stage_reward_channel():
    """Stage 1 pays geo, sym, hover; stage 2 adds t_g; stage 3 adds p_l."""
    from gym_spacearm.curriculum import DEFAULT_STAGES

    paid = [{t for t, w in s.reward_weights.items() if w != 0} for s in DEFAULT_STAGES]
    assert {"geo", "sym", "hover"} <= paid[0] and not {"t_g", "p_l"} & paid[0]
    assert paid[1] - paid[0] == {"t_g"}
    assert paid[2] - paid[1] == {"p_l"}
    assert [s.success_key for s in DEFAULT_STAGES] == ["approached", "grasped", "lifted"]


def test_set_stage_takes_effect_at_next_reset(make_env):
    env = make_env(stage=1)
    env.reset(seed=0)
    env.unwrapped.set_stage(3)
    *_, info = env.step(env.action_space.sample())
    assert info["stage"] == 1
    _, info = env.reset(seed=1)
    assert info["stage"] == 3
    *_, info = env.step(env.action_space.sample())
    assert info["stage"] == 3 and env.unwrapped.stage == 3


def test_same_seed_same_episode(make_env):
    def rollout(env):
        obs, info = env.reset(seed=42)
        trace = [obs]
        rng = np.random.default_rng(0)
        for _ in range(25):
            obs, reward, *_ = env.step(rng.uniform(-1, 1, 7).astype(np.float32))
            trace += [obs, np.array([reward])]
        return np.concatenate(trace), info["object_kind"]

    a, kind_a = rollout(make_env())
    b, kind_b = rollout(make_env())
    assert kind_a == kind_b
    np.testing.assert_array_equal(a, b)
    env = make_env()
    first, _ = env.reset(seed=1)
    second, _ = env.reset(seed=2)
    assert not np.array_equal(first, second)


def test_reset_randomises_kind_and_position(make_env):
    env = make_env(obs_mode="dict")
    kinds, positions = set(), []
    for seed in range(30):
        _, info = env.reset(seed=seed)
        kinds.add(info["object_kind"])
        positions.append(env.unwrapped.data.xpos[env.unwrapped.index.obj_body].copy())
    assert kinds == set(OBJECT_KIND_NAMES)
    positions = np.array(positions)
    assert np.ptp(positions[:, 0]) > 0.1 and np.ptp(positions[:, 1]) > 0.2


@pytest.mark.parametrize("kwargs,argument", [
    ({"obs_mode": "pixels"}, "obs_mode"),
    ({"control_mode": "torque"}, "control_mode"),
    ({"stage": 4}, "stage"),
    ({"stage": 0}, "stage"),
    ({"object_kind": "wrench"}, "object_kind"),
    ({"variant": "glued"}, "variant"),
    ({"variant": []}, "variant"),
    ({"microgravity_config": "cabin"}, "microgravity_config"),
    ({"reward_config": "x"}, "reward_config"),
    ({"render_mode": "ascii"}, "render_mode"),
    ({"frame_skip": 0}, "frame_skip must be an int >= 1"),
    ({"width": 0}, "width must be an int >= 1"),
    ({"height": 2.5}, "height must be an int >= 1"),
    ({"camera_name": "top"}, r"camera_name must be one of \['overview', 'side'\] or None"),
])
def test_bad_arguments_name_the_argument_and_allowed_values(kwargs, argument):
    with pytest.raises(ValueError, match=argument) as err:
        gym.make("SpaceArmGrasp-v1", **kwargs)
    if argument in ("obs_mode", "control_mode", "object_kind", "variant", "stage"):
        assert "one of" in str(err.value)


def test_set_stage_rejects_unknown_stage(make_env):
    env = make_env()
    with pytest.raises(ValueError, match=r"stage must be one of \[1, 2, 3\]"):
        env.unwrapped.set_stage(7)


def test_bad_actions(make_env):
    env = make_env()
    env.reset(seed=0)
    for bad in (np.full(7, np.nan), np.array([0, 0, np.inf, 0, 0, 0, 0])):
        with pytest.raises(ValueError, match="NaN or inf"):
            env.step(bad.astype(np.float32))
    with pytest.raises(ValueError, match=r"shape \(7,\)"):
        env.step(np.zeros(6, dtype=np.float32))


def test_out_of_range_actions_are_clipped(make_env):
    a, b = make_env(), make_env()
    a.reset(seed=3)
    b.reset(seed=3)
    big = np.array([5, -5, 3, 2, -9, 4, 7], dtype=np.float32)
    oa, ra, *_ = a.step(big)
    ob, rb, *_ = b.step(np.clip(big, -1, 1))
    np.testing.assert_array_equal(oa, ob)
    assert ra == rb


def test_physics_divergence_truncates_and_reset_recovers(make_env, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                     # MuJoCo writes MUJOCO_LOG.TXT into the cwd
    env = make_env()
    env.reset(seed=0)
    base = env.unwrapped
    base.data.qvel[base.index.obj_dadr] = 1e12          # a state MuJoCo flags as unstable
    obs, reward, terminated, truncated, info = env.step(np.zeros(7, dtype=np.float32))
    assert truncated and not terminated
    assert "physics_error" in info and "BADQVEL" in info["physics_error"]
    assert env.observation_space.contains(obs)
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(np.zeros(7, dtype=np.float32))
    assert "physics_error" not in info and not truncated and np.isfinite(obs).all()


def test_a_non_finite_control_is_reported_as_a_physics_error(make_env, tmp_path, monkeypatch):
    """MuJoCo zeroes a NaN control and warns (BADCTRL); the env reports it and truncates."""
    monkeypatch.chdir(tmp_path)
    env = make_env()
    env.reset(seed=0)
    base = env.unwrapped
    monkeypatch.setattr(base.engine, "_control", lambda actions, **_: base.data.ctrl.__setitem__(slice(None), np.nan))
    obs, reward, terminated, truncated, info = env.step(np.zeros(7, dtype=np.float32))
    assert truncated and "BADCTRL" in info["physics_error"]


def _doc_table(doc: str, header: str) -> list[list[str]]:
    section = doc.split(f"## {header}")[1].split("\n    ## ")[0]
    rows = [line.strip() for line in section.splitlines() if line.strip().startswith("|")]
    return [[c.strip() for c in re.split(r"(?<!\\)\|", r)[1:-1]] for r in rows[2:]]


def test_docstring_tables_match_the_code():
    doc = SpaceArmGraspEnv.__doc__
    obs_rows = _doc_table(doc, "Observation Space")
    last = int(obs_rows[-1][0].split("-")[-1])
    assert last + 1 == len(GEOMETRY.names) + len(TACTILE.names) + len(SEMANTIC.names) == 58
    by_modality = {}
    for row in obs_rows:
        lo, _, hi = row[0].partition("-")
        by_modality[row[2]] = by_modality.get(row[2], 0) + int(hi or lo) - int(lo) + 1
    assert by_modality == {"geometry": len(GEOMETRY.names), "tactile": len(TACTILE.names),
                           "semantic": len(SEMANTIC.names)}
    assert "58-dim" in doc and "geometry only (39)" in doc
    reward_terms = [row[0].strip("`") for row in _doc_table(doc, "Rewards")]
    assert reward_terms == list(REWARD_TERMS)
    action_rows = _doc_table(doc, "Action Space")
    assert len(action_rows) == 7


def test_a_sequence_of_variants_draws_one_per_reset(make_env):
    env = make_env(variant=("velcro", "floating", "drifting"))
    drawn = {env.reset(seed=seed)[1]["variant"] for seed in range(30)}
    assert drawn == set(VARIANTS)


def test_drifting_variant_starts_within_its_ranges(make_env):
    cfg = MicrogravityConfig()
    env = make_env(obs_mode="dict", variant="drifting")
    for seed in range(10):
        obs, info = env.reset(seed=seed)
        geometry = dict(zip(GEOMETRY.names, obs["geometry"], strict=True))
        speed = np.linalg.norm([geometry[f"obj_linvel_{i}"] for i in range(3)])
        spin = np.linalg.norm([geometry[f"obj_angvel_{i}"] for i in range(3)])
        assert cfg.drift_speed[0] <= info["drift_speed"] <= cfg.drift_speed[1]
        assert cfg.tumble_rate[0] <= info["tumble_rate"] <= cfg.tumble_rate[1]
        assert speed == pytest.approx(info["drift_speed"], rel=1e-4)
        assert spin == pytest.approx(info["tumble_rate"], rel=1e-4)


def test_reset_options_fix_the_episode_and_leave_the_other_draws_alone(make_env):
    env = make_env(obs_mode="dict")
    _, plain = env.reset(seed=5)
    options = {"variant": "drifting", "object_kind": "tool_box", "drift_speed": 0.03, "tumble_rate": 0.4,
               "mass_scale": 1.5, "friction_scale": 0.8}
    obs, info = env.reset(seed=5, options=options)
    assert (info["variant"], info["object_kind"]) == ("drifting", "tool_box")
    assert (info["drift_speed"], info["tumble_rate"], info["mass_scale"], info["friction_scale"]) == (0.03, 0.4, 1.5, 0.8)
    base = env.unwrapped
    assert base.object_mass == pytest.approx(0.6) and obs["semantic"][SEMANTIC.names.index("mass")] == pytest.approx(0.6)
    assert base.model.geom_friction[base.index.obj_geom, 0] == pytest.approx(0.8)
    # The arm's start does not depend on what the options fixed.
    _, again = env.reset(seed=5)
    assert again == plain


def test_domain_randomisation_ranges(make_env):
    cfg = MicrogravityConfig(mass_scale=(0.5, 2.0), friction_scale=(0.5, 1.5))
    env = make_env(obs_mode="dict", microgravity_config=cfg, object_kind="tool_box")
    masses = [env.reset(seed=s)[1]["mass_scale"] for s in range(20)]
    assert 0.5 <= min(masses) < max(masses) <= 2.0


@pytest.mark.parametrize("options,argument", [
    ({"variant": "glued"}, "variant"),
    ({"drift_speed": -0.1}, "drift_speed"),
    ({"mass_scale": float("nan")}, "mass_scale"),
    ({"object_kind": "wrench"}, "object_kind"),
    ({"gravity": 9.81}, "gravity"),
    ({"variant": "floating", "drift_speed": 0.02}, "drifting' variant only"),
])
def test_bad_reset_options_name_the_option(make_env, options, argument):
    env = make_env()
    with pytest.raises(ValueError, match=argument):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize("kwargs,argument", [
    ({"drift_speed": (0.05, 0.01)}, "drift_speed"),
    ({"tumble_rate": (0.0, float("inf"))}, "tumble_rate"),
    ({"air_density": -1.0}, "air_density"),
    ({"mass_scale": 2.0}, "mass_scale"),
])
def test_bad_microgravity_config_names_the_field(kwargs, argument):
    with pytest.raises(ValueError, match=argument):
        MicrogravityConfig(**kwargs)


@pytest.mark.parametrize("make,message", [
    (lambda: R.RewardConfig(lift_height=float("nan")), "RewardConfig.lift_height must be a finite number > 0"),
    (lambda: R.RewardConfig(geo_mean_weight=float("nan")), "RewardConfig.geo_mean_weight must be a finite number"),
    (lambda: R.RewardConfig(workspace_radius=-1), "RewardConfig.workspace_radius must be a finite number > 0"),
    (lambda: R.RewardConfig(balance_tolerance=1.5), r"RewardConfig.balance_tolerance must be a number in \(0, 1\]"),
    (lambda: R.RewardConfig(gate_symmetry_on_contact="yes"), "gate_symmetry_on_contact must be True or False"),
    (lambda: ControlConfig(max_speed=float("nan")), "ControlConfig.max_speed must be a finite number > 0"),
    (lambda: ControlConfig(posture_gain=-0.1), "ControlConfig.posture_gain must be a finite number >= 0"),
    (lambda: ControlConfig(finger_opening=0.1), r"finger_opening must be a number in \(0, 0.06\]"),
    (lambda: ResetConfig(object_x=(0.6, 0.4)), "ResetConfig.object_x must be a .* with low <= high"),
    (lambda: ResetConfig(object_yaw=float("inf")), r"ResetConfig.object_yaw must be a number in \[0.0, 3.14"),
])
def test_bad_config_fields_are_refused_at_construction_naming_the_field(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_an_object_may_start_only_over_the_locker_top():
    """ResetConfig's bounds on the start are the locker's top in the model."""
    import mujoco

    from gym_spacearm.env import MODEL_PATH
    from gym_spacearm.start import START_BOUNDS

    model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
    locker = model.geom("locker")
    (x, y, _), (hx, hy, _) = locker.pos, locker.size
    assert START_BOUNDS["object_x"] == pytest.approx((x - hx, x + hx))
    assert START_BOUNDS["object_y"] == pytest.approx((y - hy, y + hy))
    default = ResetConfig()
    for name in ("object_x", "object_y"):
        low, high = START_BOUNDS[name]
        assert low <= getattr(default, name)[0] <= getattr(default, name)[1] <= high


def test_a_config_field_without_a_validation_rule_is_a_programming_error():
    """check_fields insists on a rule for every field, so a field added later cannot go unchecked."""
    from dataclasses import dataclass

    from gym_spacearm.checks import check_fields

    @dataclass(frozen=True)
    class Partial:
        gain: float = 1.0
        added_later: float = 2.0

        def __post_init__(self):
            check_fields(self, positive=("gain",))

    with pytest.raises(TypeError, match=r"Partial: fields \['added_later'\] have no validation rule"):
        Partial()


def test_info_reports_the_episode_peaks(make_env):
    env = make_env(variant="velcro")
    env.reset(seed=0)
    peaks = []
    for _ in range(30):
        *_, info = env.step(np.array([1, 0, 0, 0, 0, 0, 1], dtype=np.float32))
        peaks.append((info["peak_contact_speed"], info["peak_pad_force"]))
        assert info["peak_contact_speed"] >= np.linalg.norm(env.unwrapped.last_frame["grip_linvel"]) - 1e-12
    assert peaks == sorted(peaks, key=lambda p: p[0]) and 0.1 < peaks[-1][0] <= 0.25


def test_the_raw_env_refuses_step_before_reset():
    env = SpaceArmGraspEnv()
    with pytest.raises(RuntimeError, match=r"step\(\) before reset\(\)"):
        env.step(env.action_space.sample())
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


def test_hold_features_holds_the_named_entries_and_names_the_allowed_ones():
    """An input ablation: the held entry reads its value in every step; the rest is the env's own."""
    from gym_spacearm.wrappers import HoldFeatures, parse_held_features

    plain = gym.make("SpaceArmGrasp-v1", obs_mode="multimodal", variant="velcro")
    held = HoldFeatures(gym.make("SpaceArmGrasp-v1", obs_mode="multimodal", variant="velcro"),
                        parse_held_features(["semantic/attached=0"]))
    index = held.get_wrapper_attr("feature_names").index("semantic/attached")
    expected, _ = plain.reset(seed=3)
    observed, _ = held.reset(seed=3)
    assert expected[index] == 1.0 and observed[index] == 0.0            # velcro: mounted, held at 0
    assert np.array_equal(np.delete(observed, index), np.delete(expected, index))
    action = plain.action_space.sample()
    expected, *_ = plain.step(action)
    observed, *_ = held.step(action)
    assert observed[index] == 0.0 and np.array_equal(np.delete(observed, index), np.delete(expected, index))
    assert observed.dtype == expected.dtype and held.observation_space == plain.observation_space
    with pytest.raises(ValueError, match=r"one or more of \['geometry/mid_rel_obj_0'.*got \['semantic/glue'\]"):
        HoldFeatures(plain, {"semantic/glue": 0.0})
    with pytest.raises(ValueError, match=r"values\['semantic/attached'\] must lie in the feature's bounds \[0, 1\], got 2.0"):
        HoldFeatures(plain, {"semantic/attached": 2.0})
    with pytest.raises(TypeError, match="flat observation with feature_names"):
        HoldFeatures(gym.make("SpaceArmGrasp-v1", obs_mode="dict"), {"semantic/attached": 0.0})
    with pytest.raises(ValueError, match="NAME=VALUE with a number VALUE.*got 'semantic/attached'"):
        parse_held_features(["semantic/attached"])


def test_the_task_arguments_are_written_once_and_documented():
    """The single env and the vector env take TaskSettings' fields (their one definition) as keywords;
    each is named in the env's Arguments section; an unknown one is named in a ValueError."""
    import dataclasses
    import inspect

    from gym_spacearm.engine import TaskSettings

    names = [f.name for f in dataclasses.fields(TaskSettings)]
    own = [p for p in inspect.signature(SpaceArmGraspEnv.__init__).parameters if p not in ("self", "task")]
    assert own == ["render_mode", "width", "height", "camera_name"]
    arguments = SpaceArmGraspEnv.__doc__.split("## Arguments")[1].split("##")[0]
    assert all(f"``{name}``" in arguments for name in names + own), arguments
    env = SpaceArmGraspEnv(variant="velcro", stage=2)
    assert env.settings == TaskSettings(variant="velcro", stage=2) and env.settings.variant == ("velcro",)
    copy = pickle.loads(pickle.dumps(env))
    assert copy.settings == env.settings
    for make in (lambda: SpaceArmGraspEnv(shape="cube"), lambda: gym.make_vec("SpaceArmGrasp-v1", num_envs=2, shape="cube")):
        with pytest.raises(ValueError, match=r"unknown arguments \['shape'\]; the task's are \['control_mode'"):
            make()
    env.close()
    copy.close()
