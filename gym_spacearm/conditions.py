"""Named evaluation conditions of ``SpaceArmGrasp-v1``: where a policy is measured, in and beyond training.

The training distribution (the env's defaults: :class:`~gym_spacearm.microgravity.MicrogravityConfig`
and every variant mixed) draws drift, tumble, mass and friction over ranges. Each condition here
is that distribution with some ranges narrowed to one end of it (``held_out=False``: inside what
training saw) or moved past it (``held_out=True``: beyond every training range it names), and
optionally one variant only. ``evaluate.py --condition``, the study and the docs read this one table.

    from gym_spacearm.conditions import CONDITIONS
    env = gymnasium.make("SpaceArmGrasp-v1", **CONDITIONS["fast_tumble"].env_kwargs())

The scripted expert's lift rate in each is measured by ``tests/test_scripted.py`` and quoted in
docs/environment.md (``python examples/microgravity_report.py``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from gym_spacearm.microgravity import BOUNDS, DEFAULT_VARIANTS, MicrogravityConfig, check_variants

#: The ranges a condition may set (fields of :class:`MicrogravityConfig`).
CONDITION_RANGES: tuple[str, ...] = ("drift_speed", "tumble_rate", "mass_scale", "friction_scale")


@dataclass(frozen=True)
class EvaluationCondition:
    """One named condition: the training distribution with ``ranges`` replaced, on ``variant``.

    :param name: its name (a key of :data:`CONDITIONS`).
    :param description: one line for tables.
    :param variant: the variants drawn (default: all, as in training).
    :param ranges: field of :class:`MicrogravityConfig` -> the ``(low, high)`` range drawn instead of
        the training one (drift m/s, tumble rad/s, mass and friction factors).
    :param held_out: whether the ranges lie beyond the training ones (else inside them).
    """

    name: str
    description: str
    variant: tuple[str, ...] = DEFAULT_VARIANTS
    ranges: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    held_out: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "variant", check_variants(self.variant))
        unknown = sorted(set(self.ranges) - set(CONDITION_RANGES))
        if unknown:
            raise ValueError(f"condition {self.name!r}: ranges {unknown} are not among {list(CONDITION_RANGES)}")
        self.microgravity_config()   # validates the ranges against BOUNDS

    def microgravity_config(self, base: MicrogravityConfig | None = None) -> MicrogravityConfig:
        """``base`` (default: the training distribution) with this condition's ranges."""
        return dataclasses.replace(base or MicrogravityConfig(), **dict(self.ranges))

    def env_kwargs(self, base: MicrogravityConfig | None = None) -> dict[str, Any]:
        """The env arguments of this condition (``variant``, ``microgravity_config``), for
        ``gymnasium.make`` and the vector env alike."""
        return {"variant": self.variant, "microgravity_config": self.microgravity_config(base)}

    def beyond_training(self, training: MicrogravityConfig | None = None) -> dict[str, bool]:
        """For each range it sets: whether it lies wholly outside ``training``'s range of that field."""
        training = training or MicrogravityConfig()
        out = {}
        for name, (low, high) in self.ranges.items():
            t_low, t_high = getattr(training, name)
            out[name] = high < t_low or low > t_high
        return out


def _conditions(*conditions: EvaluationCondition) -> dict[str, EvaluationCondition]:
    return {c.name: c for c in conditions}


_EVERYTHING = {"drift_speed": (0.025, 0.03), "tumble_rate": (0.4, 0.5), "mass_scale": (1.8, 2.0),
               "friction_scale": (0.7, 0.8)}
_BEYOND_EVERYTHING = {"drift_speed": (0.035, 0.045), "tumble_rate": (0.6, 0.8), "mass_scale": (2.5, 3.0),
                      "friction_scale": (0.5, 0.6)}

#: Every named condition, in table order: inside the training ranges first, then held out.
CONDITIONS: dict[str, EvaluationCondition] = _conditions(
    EvaluationCondition("default", "the training distribution: every variant, every range"),
    EvaluationCondition("velcro", "the velcro-mounted object only", variant=("velcro",)),
    EvaluationCondition("floating", "the free object at rest only", variant=("floating",)),
    EvaluationCondition("drifting", "the drifting, tumbling object only", variant=("drifting",)),
    EvaluationCondition("fast_drift", "drifting at the top of the training drift, 2.5-3 cm/s",
                        variant=("drifting",), ranges={"drift_speed": (0.025, 0.03)}),
    EvaluationCondition("fast_tumble", "tumbling at the top of the training tumble, 0.4-0.5 rad/s",
                        variant=("drifting",), ranges={"tumble_rate": (0.4, 0.5)}),
    EvaluationCondition("light", "the lightest objects of training, mass x0.5-0.6",
                        ranges={"mass_scale": (0.5, 0.6)}),
    EvaluationCondition("heavy", "the heaviest objects of training, mass x1.8-2", ranges={"mass_scale": (1.8, 2.0)}),
    EvaluationCondition("everything", "drifting with the fastest drift and tumble, heaviest, least friction of "
                        "training", variant=("drifting",), ranges=_EVERYTHING),
    EvaluationCondition("faster_drift", "drifting faster than training, 3.5-4.5 cm/s", variant=("drifting",),
                        ranges={"drift_speed": (0.035, 0.045)}, held_out=True),
    EvaluationCondition("faster_tumble", "tumbling faster than training, 0.6-0.8 rad/s", variant=("drifting",),
                        ranges={"tumble_rate": (0.6, 0.8)}, held_out=True),
    EvaluationCondition("lighter", "lighter than training, mass x0.3-0.4", ranges={"mass_scale": (0.3, 0.4)},
                        held_out=True),
    EvaluationCondition("heavier", "heavier than training, mass x2.5-3", ranges={"mass_scale": (2.5, 3.0)},
                        held_out=True),
    EvaluationCondition("slipperier", "less friction than training, x0.5-0.6", ranges={"friction_scale": (0.5, 0.6)},
                        held_out=True),
    EvaluationCondition("beyond_everything", "drifting with drift, tumble, mass and friction all beyond training",
                        variant=("drifting",), ranges=_BEYOND_EVERYTHING, held_out=True),
)
#: The condition training draws from, and the one a run's own evaluation uses.
TRAINING_CONDITION = "default"
#: Selections ``evaluate.py --condition`` accepts besides the names.
CONDITION_GROUPS: dict[str, tuple[str, ...]] = {
    "all": tuple(CONDITIONS),
    "in_range": tuple(n for n, c in CONDITIONS.items() if not c.held_out),
    "held_out": tuple(n for n, c in CONDITIONS.items() if c.held_out),
}

assert set(BOUNDS) >= set(CONDITION_RANGES)


def select_conditions(selection: str | Sequence[str]) -> tuple[str, ...]:
    """The condition names of ``selection``: a name, a group of :data:`CONDITION_GROUPS`, or names and
    groups joined by commas (or as a sequence); a ``ValueError`` lists what is allowed."""
    parts = selection.split(",") if isinstance(selection, str) else list(selection)
    names: list[str] = []
    for part in (p.strip() for p in parts):
        if part in CONDITION_GROUPS:
            names += [n for n in CONDITION_GROUPS[part] if n not in names]
        elif part in CONDITIONS:
            names += [] if part in names else [part]
        else:
            raise ValueError(f"condition must be one of {list(CONDITIONS)} or a group {list(CONDITION_GROUPS)}, "
                             f"or several joined by commas; got {selection!r}")
    if not names:
        raise ValueError(f"condition must name at least one of {list(CONDITIONS)}; got {selection!r}")
    return tuple(names)
