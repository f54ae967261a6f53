"""Cabin-safe motion: the 0.25 m/s speed limit and speed and separation monitoring near the object."""

from __future__ import annotations

import numpy as np
import pytest

from gym_spacearm import kernels as K
from gym_spacearm.control import ControlConfig
from gym_spacearm.diagnostics import place_object

CC = ControlConfig()


def _separation(velocity, offset, object_velocity):
    """The compiled control law's speed and separation monitor (:func:`kernels.separation_limit`)."""
    return np.array(K.separation_limit(tuple(velocity), tuple(offset), tuple(object_velocity), K.config_vector(CC)))


def test_separation_limit_caps_the_relative_speed_by_the_range():
    v_obj = np.array([0.02, 0.0, 0.0])
    offset = np.array([0.0, 0.10, 0.0])                         # 10 cm away: at most 0.15 m/s relative
    fast = np.array([0.0, 0.25, 0.0])
    limited = _separation(fast, offset, v_obj)
    assert np.linalg.norm(limited - v_obj) == pytest.approx(CC.approach_rate * 0.10)
    # Close in: the floor min_relative_speed.
    near = _separation(fast, np.array([0.0, 0.005, 0.0]), v_obj)
    assert np.linalg.norm(near - v_obj) == pytest.approx(CC.min_relative_speed)
    # Moving with the object (carrying it, matching its drift) is not slowed; far away nothing changes.
    np.testing.assert_allclose(_separation(v_obj, np.zeros(3), v_obj), v_obj)
    np.testing.assert_allclose(_separation(fast, np.array([0.0, 0.5, 0.0]), v_obj), fast)


@pytest.mark.parametrize("control_mode", ["ee_delta", "joint"])
def test_bang_bang_actions_never_exceed_the_speed_limit(make_env, control_mode):
    env = make_env(obs_mode="dict", variant="floating", control_mode=control_mode)
    rng = np.random.default_rng(0)
    n = env.action_space.shape[0]
    for seed in range(3):
        env.reset(seed=seed)
        action = np.ones(n, dtype=np.float32)
        for t in range(120):
            if t % 10 == 0:
                action = np.sign(rng.normal(size=n)).astype(np.float32)
            *_, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        assert 0.05 < info["peak_contact_speed"] <= CC.max_speed


def test_the_speed_limit_holds_at_every_point_that_can_touch_the_object(make_env):
    """Full-rate turns with the gripper opening and closing: the fingertips and palm corners, far
    from the gripper centre, move faster than it, and none passes the limit."""
    env = make_env(obs_mode="dict", variant="floating")
    base = env.unwrapped
    rng = np.random.default_rng(1)
    centre, fastest = 0.0, 0.0
    for seed in range(2):
        env.reset(seed=seed)
        for t in range(100):
            if t % 8 == 0:
                action = np.concatenate([0.3 * rng.normal(size=3), np.sign(rng.normal(size=4))]).astype(np.float32)
            *_, terminated, truncated, info = env.step(action)
            frame = base.last_frame
            centre, fastest = max(centre, frame["grip_speed"]), max(fastest, frame["contact_speed"])
            if terminated or truncated:
                break
    assert fastest > centre + 0.05                       # the limit at the centre alone would not do
    assert info["peak_contact_speed"] <= CC.max_speed


def test_the_speed_limit_leaves_room_for_the_fingers_slide():
    """A point whose finger slides 2 mm this step may move 3 mm by the arm under a 5 mm limit
    (:func:`kernels.speed_limit`: joint 1 moves the hand 1 m per rad along x, joint 2 turns it
    about z, so a point 1 m out along y moves by both)."""
    jac = np.zeros((6, 7))
    jac[0, 0] = 1.0          # joint 1: the hand translates along x
    jac[5, 1] = 1.0          # joint 2: the hand turns about z
    offsets = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])        # the centre, and a point 1 m out
    dq = np.array([0.004, 0.0, 0, 0, 0, 0, 0])                    # both points move 4 mm
    assert K.speed_limit(jac, dq, offsets, np.array([0.0, 0.0]), 0.005) == 1.0
    assert K.speed_limit(jac, dq, offsets, np.array([0.002, 0.0]), 0.005) == pytest.approx(0.003 / 0.004)
    assert K.speed_limit(jac, dq, offsets, np.array([0.006, 0.0]), 0.005) == 0.0
    turn = np.array([0.0, 0.006, 0, 0, 0, 0, 0])                  # the outer point moves 6 mm, the centre not
    assert K.speed_limit(jac, turn, offsets, np.array([0.0, 0.0]), 0.005) == pytest.approx(0.005 / 0.006)


def test_a_lunge_at_a_floating_object_only_nudges_it(make_env):
    """Full speed at a cube floating at rest, sideways into the fingers: the monitor slows the
    gripper near it, so the cube leaves at under 0.1 m/s (0.086 measured; unmonitored, with
    approach_rate=1e6, the same lunge sent it off at 0.30 m/s)."""
    env = make_env(obs_mode="dict", variant="floating", object_kind="tool_box")
    env.reset(seed=0)
    f = env.unwrapped.last_frame
    place_object(env, f["p_mid"] + [0.15, 0.0, 0.0], np.zeros(3), np.zeros(3))
    env.unwrapped.remeasure()
    lunge = np.array([1, 0, 0, 0, 0, 0, -1], dtype=np.float32)   # closed gripper, straight at it
    speeds = []
    for _ in range(60):
        env.step(lunge)
        speeds.append(float(np.linalg.norm(env.unwrapped.last_frame["obj_linvel"])))
    assert max(speeds) > 0.005, "the gripper reached the cube"
    assert max(speeds) < 2.0 * 1.1 * max(CC.min_relative_speed, CC.approach_rate * 0.03)


def test_fingers_close_at_the_gripper_speed_limit(make_env):
    """A full close command moves each finger at most max_finger_speed (0.1 m/s): a full close takes
    about 1 s (the damped servo follows its slewed target 0.2 s behind), not the single 20 ms step
    an unlimited 20 N servo took."""
    env = make_env(obs_mode="dict", variant="floating")
    env.reset(seed=0)
    gaps = [float(env.unwrapped.last_frame["gap"])]
    for _ in range(50):
        env.step(np.array([0, 0, 0, 0, 0, 0, -1], dtype=np.float32))
        gaps.append(float(env.unwrapped.last_frame["gap"]))
    per_step = -np.diff(gaps)
    dt = env.unwrapped.control_dt
    assert per_step.max() <= 2 * CC.max_finger_speed * dt * 1.05          # two fingers
    assert gaps[-1] < 0.01                                                  # and it does close
