"""The microgravity task variants and their physics: cabin air, the velcro mount, drift and tumble.

Three variants of the target's state at the start of an episode (``variant=`` at ``make``, or a
sequence of them to draw one per reset, or ``reset(options={"variant": ...})``):

``"velcro"``
    The object sits on the locker's velcro pad, held by a MuJoCo ``adhesion`` actuator whose
    pull-off force scales with the object's mass (:attr:`MicrogravityConfig.velcro_hold_acceleration`).
    This is the project's design, not the paper's: it is how stowed items are kept in place aboard.
``"floating"``
    The object floats free, at rest, 1-6 cm above the locker. Nothing holds it: a touch sets it
    drifting, and the fingers must close on it without pushing it away.
``"drifting"``
    As ``"floating"``, but the object starts with a random drift (a uniformly random direction,
    speed drawn from :attr:`MicrogravityConfig.drift_speed`, m/s) and tumble (a random axis, rate
    drawn from :attr:`MicrogravityConfig.tumble_rate`, rad/s): the paper's "unexpected drift and
    rotation of target objects".

Cabin air is MuJoCo's inertia-box fluid model (whose equivalent box is the cube itself), applied to
the free object only (:mod:`gym_spacearm.cabin_air`; ``air_drag="all"`` gives MuJoCo's own model on
every body, at twice the physics cost), so drag comes from physics and takes minutes to stop a drift
(docs/environment.md states the time constants; ``tests/test_physics.py`` measures them).

Domain randomisation: the object's mass and friction are scaled by factors drawn per reset from
:attr:`MicrogravityConfig.mass_scale` and :attr:`MicrogravityConfig.friction_scale`. Every drawn
quantity can be fixed for one episode with ``reset(options=...)``; see :data:`RESET_OPTIONS`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Mapping, Sequence

import numpy as np

from gym_spacearm.cabin_air import AIR_DRAG_MODES
from gym_spacearm.checks import check_fields, check_number
from gym_spacearm.objects import OBJECT_KIND_NAMES, object_kind_index

#: Every task variant, in the order of ``info["variant_index"]``.
VARIANTS: tuple[str, ...] = ("velcro", "floating", "drifting")
#: The variants of ``gymnasium.make("SpaceArmGrasp-v1")``: all three, one drawn per reset, so that a
#: policy meets every state of the object (and every value of ``semantic/attached``) in training.
DEFAULT_VARIANTS: tuple[str, ...] = VARIANTS


#: The physically sensible bounds of every drawn quantity, for the config's ranges and the reset's
#: options alike: float height (m), drift speed (m/s), tumble rate (rad/s), mass and friction factors.
BOUNDS: dict[str, tuple[float, float]] = {
    "float_height": (0.0, 0.3), "drift_speed": (0.0, 1.0), "tumble_rate": (0.0, 10.0),
    "mass_scale": (0.1, 10.0), "friction_scale": (0.1, 10.0),
}

#: Bounds of the cabin's physical constants: air density (kg/m^3; cabin air is 1.2; up to water's
#: 1000, so that the drag can be amplified to be measured, as tests/test_physics.py does at 100x),
#: air viscosity (Pa s; air 1.8e-5, up to water's 1e-3) and the velcro's hold (m/s^2; 0 is no hold,
#: 100 already holds ten times what the pads can pull).
CABIN_BOUNDS: dict[str, tuple[float, float]] = {
    "air_density": (0.0, 1000.0), "air_viscosity": (0.0, 1e-3), "velcro_hold_acceleration": (0.0, 100.0),
}


@dataclass(frozen=True)
class MicrogravityConfig:
    """Cabin air, the velcro mount and the ranges drawn per reset. Validated at construction.

    Cabin air: the ISS keeps 101.3 kPa at 18-27 C, so air of about 1.2 kg/m^3 with a dynamic
    viscosity of 1.8e-5 Pa s.
    """

    air_density: float = 1.2        # kg/m^3: cabin air
    air_viscosity: float = 1.8e-5   # Pa s: cabin air
    air_drag: str = "object"        # where the air acts: one of AIR_DRAG_MODES
    # The velcro patch is sized as stowage restraints are: to hold any item against the same
    # acceleration. 15 m/s^2 gives 2.25 / 6.0 / 12.0 N for the 0.15 / 0.40 / 0.80 kg kinds; the
    # heaviest stays well below what the pads can pull (2 pads x 20 N x friction 1.2 = 48 N).
    velcro_hold_acceleration: float = 15.0        # m/s^2: pull-off force = mass * this
    # The training distribution: each range as wide as the scripted expert lifts at >= 95 % at its
    # ends (tests/test_scripted.py); gym_spacearm.conditions names its ends and what lies beyond.
    float_height: tuple[float, float] = (0.01, 0.06)  # m: gap between a free object and the locker
    drift_speed: tuple[float, float] = (0.0, 0.03)    # m/s: "drifting" start speed (random direction)
    tumble_rate: tuple[float, float] = (0.0, 0.5)     # rad/s: "drifting" start spin (random axis)
    mass_scale: tuple[float, float] = (0.5, 2.0)      # factor on the kind's mass (and inertia)
    friction_scale: tuple[float, float] = (0.7, 1.3)  # factor on the object's sliding friction

    def __post_init__(self) -> None:
        check_fields(self, bounds={**BOUNDS, **CABIN_BOUNDS}, bounded=tuple(CABIN_BOUNDS),
                     bounded_range=tuple(BOUNDS), choices={"air_drag": AIR_DRAG_MODES})


@dataclass(frozen=True)
class Conditions:
    """What one episode's reset drew: the variant, the object and its motion.

    :param variant: one of :data:`VARIANTS`.
    :param kind: index into :data:`gym_spacearm.objects.OBJECT_KINDS`.
    :param mass_scale: factor on the kind's mass and inertia.
    :param friction_scale: factor on the object's sliding friction.
    :param float_height: m, gap between the object and the locker (0 for ``"velcro"``).
    :param drift_speed: m/s, the object's initial speed.
    :param tumble_rate: rad/s, the object's initial spin rate.
    """

    variant: str
    kind: int
    mass_scale: float = 1.0
    friction_scale: float = 1.0
    float_height: float = 0.0
    drift_speed: float = 0.0
    tumble_rate: float = 0.0


#: Keys ``reset(options=...)`` accepts, each fixing one drawn quantity for that episode.
RESET_OPTIONS: tuple[str, ...] = ("variant", "object_kind") + tuple(
    f.name for f in fields(Conditions) if f.name not in ("variant", "kind"))


def check_variants(variant: str | Sequence[str]) -> tuple[str, ...]:
    """The variants to draw from: ``variant`` as a non-empty tuple of names, else ``ValueError``."""
    names = (variant,) if isinstance(variant, str) else tuple(variant) if isinstance(variant, (list, tuple)) else None
    if not names or any(v not in VARIANTS for v in names):
        raise ValueError(f"variant must be one of {list(VARIANTS)} or a non-empty sequence of them, "
                         f"got {variant!r}")
    return names


def draw_conditions(rng: np.random.Generator, variants: tuple[str, ...], kind: int | None,
                    cfg: MicrogravityConfig, options: Mapping[str, Any] | None = None) -> Conditions:
    """Draw one episode's conditions; ``options`` (see :data:`RESET_OPTIONS`) fix any of them.

    The draws happen in a fixed order whatever the options, so that fixing one quantity does not
    change the others for a given seed.
    """
    if options is not None and not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict of reset options ({list(RESET_OPTIONS)}) or None, got {options!r}")
    options = dict(options or {})
    unknown = set(options) - set(RESET_OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset options {sorted(unknown)}; allowed: {list(RESET_OPTIONS)}")
    variant = variants[int(rng.integers(len(variants)))]
    drawn_kind = int(rng.integers(len(OBJECT_KIND_NAMES)))
    draws = {
        "mass_scale": rng.uniform(*cfg.mass_scale),
        "friction_scale": rng.uniform(*cfg.friction_scale),
        "float_height": rng.uniform(*cfg.float_height),
        "drift_speed": rng.uniform(*cfg.drift_speed),
        "tumble_rate": rng.uniform(*cfg.tumble_rate),
    }
    if "variant" in options:
        variant = options["variant"]
        if variant not in VARIANTS:
            raise ValueError(f"options['variant'] must be one of {list(VARIANTS)}, got {variant!r}")
    if "object_kind" in options:
        kind = object_kind_index(options["object_kind"])
    draws.update(_fixed_draws(options))
    _zero_what_the_variant_lacks(variant, draws, options)
    return Conditions(variant=variant, kind=drawn_kind if kind is None else int(kind), **draws)


def _zero_what_the_variant_lacks(variant: str, draws: dict[str, float], options: Mapping[str, Any]) -> None:
    """Set to 0 the draws ``variant`` has none of (motion unless drifting, the gap for velcro); an
    option that fixes one of them to a nonzero value is a ``ValueError``."""
    lacks = {"velcro": ("float_height", "drift_speed", "tumble_rate"), "floating": ("drift_speed", "tumble_rate")}
    for name in lacks.get(variant, ()):
        if options.get(name):
            applies = "the free variants ('floating', 'drifting')" if name == "float_height" else "the 'drifting' variant"
            raise ValueError(f"options[{name!r}] applies to {applies} only; this episode's variant is {variant!r}")
        draws[name] = 0.0


def _fixed_draws(options: Mapping[str, Any]) -> dict[str, float]:
    """The quantities of :data:`BOUNDS` that ``options`` fixes, checked against their bounds."""
    return {name: check_number(f"options[{name!r}]", options[name], bounds=bounds)
            for name, bounds in BOUNDS.items() if name in options}


def initial_velocity(rng: np.random.Generator, c: Conditions) -> np.ndarray:
    """The object's ``(6,)`` initial free-joint velocity ``[linear m/s, angular rad/s]`` (world frame).

    Directions are uniform on the sphere; always drawn (so the stream of draws does not depend on
    the variant), then scaled by the conditions' speed and rate.
    """
    directions = rng.normal(size=(2, 3))
    directions /= np.maximum(np.linalg.norm(directions, axis=1, keepdims=True), 1e-12)
    return np.concatenate([directions[0] * c.drift_speed, directions[1] * c.tumble_rate])
