"""Cabin air on the free object: MuJoCo's inertia-box fluid model, applied to that one body.

MuJoCo's fluid model (``opt.density``, ``opt.viscosity`` > 0) acts on every body of the model, the
arm's links included, and costs half of ``mj_step``'s throughput on this scene. The only body whose
motion the air shapes is the free-floating object (the position-servoed arm does not feel it), so
the engine applies the same model to the object alone: :func:`gym_spacearm.kernels.world_air` is the
arithmetic of MuJoCo's ``mj_inertiaBoxFluidModel`` (engine_passive.c; no wind): Stokes drag of the box's
mean-side sphere (viscosity) and quadratic drag per inertial axis (density). The engine adds the
resulting force and torque to the object's ``xfrc_applied`` before each control step's physics
substeps. ``tests/test_physics.py`` checks it against MuJoCo's own ``qfrc_fluid`` on the scene.

The difference from MuJoCo's model: the wrench is evaluated once per control step (20 ms, at the
velocity the step starts with) instead of at every substep. Over a step the object's speed changes
by a fraction ``dt / tau`` of itself, with drag time constants ``tau`` of thousands of seconds
(docs/environment.md), so the two agree to about 1e-5 of the wrench.
"""

from __future__ import annotations

import numpy as np

from gym_spacearm.ops import namespace

#: Where cabin air acts: ``"object"`` (the free object only, applied by the engine: the default),
#: ``"all"`` (MuJoCo's fluid model on every body, ``opt.density`` / ``opt.viscosity``), ``"none"``.
AIR_DRAG_MODES: tuple[str, ...] = ("object", "all", "none")

#: MuJoCo's ``mjMINVAL``: the floor under an equivalent-box dimension's square.
_MINVAL = 1e-15


def inertia_box(mass: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """``(..., 3)`` m: the sides of the box with a body's ``mass`` ``(...)`` (kg) and principal
    ``inertia`` ``(..., 3)`` (kg m^2), as MuJoCo's inertia-box model sizes it (a cube's own side
    for a uniform cube)."""
    xp = namespace(inertia)
    i0, i1, i2 = inertia[..., 0], inertia[..., 1], inertia[..., 2]
    sums = xp.stack([i1 + i2 - i0, i0 + i2 - i1, i0 + i1 - i2], axis=-1)
    return xp.sqrt(xp.maximum(sums, _MINVAL) / mass[..., None] * 6.0)


def wrench_coefficients(box: np.ndarray, density: float, viscosity: float) -> tuple[np.ndarray, np.ndarray]:
    """The constants of the air's wrench on bodies of equivalent ``box`` ``(..., 3)`` (m), in air of
    ``density`` (kg/m^3) and ``viscosity`` (Pa s):
    ``linear`` ``(..., 2, 1)`` (the Stokes terms of force and torque) and ``quadratic`` ``(..., 2, 3)``
    (the drag terms per inertial axis), so that ``[force; torque] = -linear * u - quadratic * |u| u``
    for ``u = [linear; angular]`` velocity ``(..., 2, 3)`` in the inertial frame."""
    xp = namespace(box)
    b0, b1, b2 = box[..., 0], box[..., 1], box[..., 2]
    diameter = (b0 + b1 + b2) / 3.0
    linear = xp.stack([3.0 * np.pi * diameter * viscosity, np.pi * diameter * diameter * diameter * viscosity],
                      axis=-1)[..., None]
    fourth = box * box * box * box
    lever = xp.stack([b0 * (fourth[..., 1] + fourth[..., 2]), b1 * (fourth[..., 0] + fourth[..., 2]),
                      b2 * (fourth[..., 0] + fourth[..., 1])], axis=-1)
    areas = xp.stack([b1 * b2, b0 * b2, b0 * b1], axis=-1)
    return linear, xp.stack([0.5 * density * areas, density * lever / 64.0], axis=-2)
