"""The engine on MuJoCo Warp (CPU) against the C engine, in figures: nine worlds, one per object kind
and variant, reset alike, run by the scripted expert through the grasp and the lift.

    pip install -e ".[gpu]" && python benchmarks/warp_parity.py

The expert's actions come from the C engine's frames and go to both engines. Printed: the largest
position difference before the first touch, how often the success flags agree, the step at which
each world lifts in each engine, and the pad forces' relative difference in the final, static hold.
``tests/test_warp_backend.py`` asserts on these same figures.
"""

from __future__ import annotations

import mujoco
import numpy as np

from gym_spacearm.backend import BatchBackend
from gym_spacearm.engine import GraspEngine, TaskSettings
from gym_spacearm.env import MODEL_PATH
from gym_spacearm.objects import OBJECT_KINDS
from gym_spacearm.scripted import ScriptedGraspPolicy
from gym_spacearm.start import ResetConfig
from gym_spacearm.vector import World

VARIANTS = ("velcro", "floating", "drifting")
#: The reset's draws fixed for every world (the kind's own mass and friction, a moderate drift and
#: tumble), so that each world's expert lifts within the steps compared.
PARITY_DRAWS = {"mass_scale": 1.0, "friction_scale": 1.0}
PARITY_MOTION = {"drift_speed": 0.01, "tumble_rate": 0.1}   # m/s, rad/s: the drifting worlds
#: One world per object kind and variant.
WORLDS = [(kind.name, variant) for kind in OBJECT_KINDS for variant in VARIANTS]
#: Control steps of the scripted expert before any pad touches a cube in these worlds.
FREE_STEPS = 120


def engines(warp_arrays: str = "numpy") -> tuple[GraspEngine, GraspEngine]:
    """The C engine (mujoco.batch) and the Warp engine (its arrays numpy views or torch tensors), each
    with the same nine worlds reset alike."""
    from gym_spacearm.warp_backend import WarpBackend

    # Upright cubes: a tilted cube squared by the squeeze is a chaotic contact, where float32 and
    # float64 part ways within a few steps and the comparison would measure that instead.
    settings = TaskSettings.from_arguments(variant=VARIANTS, reset_config=ResetConfig(free_orientation=False))
    made = []
    for make in (lambda m: BatchBackend(m, len(WORLDS), 1), lambda m: WarpBackend(m, len(WORLDS), arrays=warp_arrays)):
        model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
        settings.apply_to_model(model)
        engine = GraspEngine(make(model), settings)
        for i, (kind, variant) in enumerate(WORLDS):
            motion = PARITY_MOTION if variant == "drifting" else {}
            engine.reset(np.array([i]), [np.random.default_rng(100 + i)],
                         {"object_kind": kind, "variant": variant, **PARITY_DRAWS, **motion})
        made.append(engine)
    return made[0], made[1]


def scripted_grasp(steps: int = 260) -> dict:
    """Run the expert ``steps`` control steps in both engines; the comparison's figures."""
    c, w = engines()
    experts = [ScriptedGraspPolicy(World(c, i)) for i in range(len(WORLDS))]
    lifted_at = np.full((2, len(WORLDS)), -1)
    agree, free_position, touched_early = [], 0.0, False
    for t in range(steps):
        actions = np.stack([expert() for expert in experts])
        rc, rw = c.step(actions), w.step(actions)
        if t < FREE_STEPS:
            touched_early |= bool(((c.frame["contact_lf"] + c.frame["contact_rf"]) > 0).any())
            free_position = max(free_position, *(float(np.abs(w.frame[k] - c.frame[k]).max()) for k in ("p_mid", "p_obj")))
        agree.append(rw.flags == rc.flags)
        for k, result in enumerate((rc, rw)):
            lifted_at[k][(lifted_at[k] < 0) & result.flags[:, 2]] = t
    held = (c.frame["contact_lf"] > 0) & (c.frame["contact_rf"] > 0)
    force = max(float((np.abs(w.frame[k] - c.frame[k]) / c.frame[k]).max()) for k in ("f_lf_norm", "f_rf_norm"))
    return {"touched_before_free_steps": touched_early, "free_position_m": free_position,
            "flag_agreement": float(np.mean(agree)), "lifted_at_c": lifted_at[0], "lifted_at_warp": lifted_at[1],
            "held_at_end": bool(held.all()), "hold_force_relative": force}


def main() -> None:
    figures = scripted_grasp()
    print(f"{len(WORLDS)} worlds (every object kind in every variant), scripted expert, 260 control steps")
    print(f"position difference before the first touch ({FREE_STEPS} steps): {figures['free_position_m']:.2g} m")
    print(f"success flags equal in {figures['flag_agreement']:.1%} of (step, world, flag) entries")
    print(f"lift step, C engine: {figures['lifted_at_c'].tolist()}; Warp: {figures['lifted_at_warp'].tolist()}")
    print(f"pad forces of the final hold, relative difference: {figures['hold_force_relative']:.2g}")


if __name__ == "__main__":
    main()
