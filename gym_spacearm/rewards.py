"""Reward terms (the paper's equations (2)-(6) plus penalties) and the three success criteria.

Every term is a function of positions, forces and parameters that broadcasts over a leading batch
axis: vectors are ``(..., 3)``, scalars ``(...)``. Each evaluates the compiled world function of
:mod:`gym_spacearm.kernels` that the step engine runs (``geo_reward``, ...), so there is one
definition of every term. Positions are in metres, forces in newtons. The paper's Y ("up", lift)
axis is MuJoCo's world z axis here, and its X-Z plane is MuJoCo's x-y plane: :data:`LIFT_AXIS` is
the one place that says so.

All weights, kernel widths and thresholds live in :class:`RewardConfig`, named by meaning (the
paper's symbol beside each); the per-stage weights of the terms (the curriculum's reward channel)
live in :mod:`gym_spacearm.curriculum`. Each term the environment pays is a :class:`RewardTerm`
record (a name, a function of the step's :class:`RewardContext`, its parameters):
:data:`DEFAULT_REWARD_TERMS` are the paper's and the penalties, and a user adds one by passing
``reward_terms=`` to the environment. Rewards are per control step (50 Hz), not per second.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gym_spacearm.checks import check_fields
from gym_spacearm.ops import namespace

#: Index of the paper's Y (lift) axis in MuJoCo world coordinates (z).
LIFT_AXIS = 2
#: Indices of the paper's X-Z plane in MuJoCo world coordinates (x, y).
PLANE_AXES = (0, 1)
#: m: the fingertip sites' distance minus the object's side in a firm grasp. The sites sit on the
#: pads' contact faces, and the squeeze presses the soft pads (solref 0.01) about 1 mm into the
#: object: the median over scripted grasps of every kind is -0.9 to -1.0 mm (tests/test_scripted.py).
GRASP_GAP_OFFSET = -0.001


@dataclass(frozen=True)
class RewardConfig:
    """Every weight, kernel width (1/m or 1/N) and threshold (m, N) of the reward and success terms.

    The paper leaves these values unset; the defaults below were chosen for this MuJoCo scene so
    that each term lies in roughly [-1, 2] per step and the kernels are informative over the
    distances that occur (0.4 m at the start of an episode down to millimetres in a grasp).
    Every field is validated at construction (weights finite, widths and thresholds > 0).
    """

    # --- r_geo, eq. (2): proximity of gripper centre and fingertips to the object
    geo_mean_weight: float = 0.4    # alpha_1: weight of the mean gripper/fingertip distance kernel d_1
    geo_centre_weight: float = 0.4  # alpha_2: weight of the gripper-centre distance kernel d_2
    # The in-plane pull (alpha_3, lambda_3). A free object must be met from above (the fingers
    # straddle it); met at its own height it is knocked away. 1.0 / 10 makes "above it first" worth
    # more than "level with it": with 0.2 / 20 policies settled at the object's height 10 cm beside
    # it, the sym band paying for the height (docs/results.md).
    geo_plane_weight: float = 1.0   # alpha_3: weight of the in-plane (paper X-Z) distance kernel d_3
    geo_mean_width: float = 4.0     # lambda_1, 1/m: wide, a gradient from the start (0.2-0.4 m): 0.1 at 30 cm, 0.62 at 10 cm
    geo_centre_width: float = 10.0  # lambda_2, 1/m
    geo_plane_width: float = 10.0   # lambda_3, 1/m: 1 - tanh(10 d_3) is 0.24 at 10 cm, 0.54 at 5 cm, 0.80 at 2 cm
    # --- r_sym, eq. (3): fingertips level, gripper centre at the object's height
    sym_level_weight: float = 0.5   # alpha_4: weight of the fingertip-level kernel
    sym_level_width: float = 20.0   # lambda_4, 1/m on |y_lf - y_rf|
    sym_band_slope: float = 5.0     # gamma_1, 1/m: slope of the height band bonus (max slope * half-width = 0.5)
    sym_band_half_width: float = 0.1  # delta_1, m: half-width of the height band around the object
    # --- r_hover, eq. (4): penalty for hovering above/below the object
    hover_rate: float = 10.0        # lambda_5, 1/m: growth rate of the penalty
    hover_offset: float = 0.15      # delta_2, m: height offset at which the penalty reaches -1
    hover_max_exponent: float = 3.0  # clip of hover_rate (|dy| - hover_offset), keeps the term >= -e^3
    # --- r_t-g, eq. (5): tactile-grasp consistency
    tactile_gap_weight: float = 1.0    # alpha_5: weight of the gap kernel
    tactile_gap_width: float = 100.0   # lambda_6, 1/m on |gap - (s_obj + margin)|
    tactile_balance_width: float = 0.2  # lambda_7, 1/N on the force imbalance | ||f_lf|| - ||f_rf|| |
    tactile_gap_margin: float = 0.01   # epsilon, m: tolerance on the finger gap around the object's side s_obj
    tactile_force_scale: float = 10.0  # N: f . d is divided by this and clipped to [-1, 1] per finger
    gate_symmetry_on_contact: bool = True  # the balance kernel counts only with both pads in contact
    # --- r_p-l, eq. (6): pose and lift guidance
    pose_weight: float = 0.5           # alpha_8: weight of the approach-axis alignment with -Y (top-down grasp)
    lift_progress_weight: float = 1.0  # alpha_9: weight of the lift-progress term
    lift_progress_cap: float = 2.0     # gamma_2: cap and slope of the lift-progress term (h normalised by lift_height)
    lift_progress_offset: float = 0.0  # delta_3: offset added to the normalised lift h before the cap
    # --- success criteria (the curriculum's success channel); each flag implies the one before
    approach_distance: float = 0.02  # m: gripper centre within this of the object centre
    contact_force: float = 0.5       # N: a pad counts as in contact at and above this force
    balance_tolerance: float = 0.35  # max s / (||f_lf|| + ||f_rf||) for a balanced grasp
    grasp_gap_offset: float = GRASP_GAP_OFFSET  # m: fingertip-site gap minus s_obj in a firm grasp
    grasp_gap_tolerance: float = 0.004  # m: |gap - (s_obj + offset)| allowed in a grasp
    lift_height: float = 0.10        # m: h, the carry along the lift axis that counts as lifted
    # --- penalties
    safe_contact_force: float = 25.0  # N: a finger or the hand pressing harder is penalised (the squeeze is <= 20 N)
    workspace_radius: float = 0.45   # m: object farther than this from its start ends the episode

    def __post_init__(self) -> None:
        check_fields(
            self,
            finite=("geo_mean_weight", "geo_centre_weight", "geo_plane_weight", "sym_level_weight", "sym_band_slope",
                    "tactile_gap_weight", "pose_weight", "lift_progress_weight", "lift_progress_cap",
                    "lift_progress_offset", "grasp_gap_offset", "hover_max_exponent"),
            positive=("geo_mean_width", "geo_centre_width", "geo_plane_width", "sym_level_width", "hover_rate",
                      "tactile_gap_width", "tactile_balance_width", "tactile_force_scale", "approach_distance",
                      "contact_force", "grasp_gap_tolerance", "lift_height", "safe_contact_force", "workspace_radius"),
            nonnegative=("sym_band_half_width", "hover_offset", "tactile_gap_margin"),
            fraction=("balance_tolerance",),
            flag=("gate_symmetry_on_contact",),
        )


def _run(rows_function, vectors: tuple, scalars: tuple, cfg: RewardConfig | None, dtype=float) -> Any:
    """Evaluate a compiled world function over the broadcast batch of ``vectors`` (``(..., 3)``) and
    ``scalars`` (``(...)``): the array form of :mod:`gym_spacearm.kernels`' definition."""
    from gym_spacearm import kernels as K

    batch = K.batch_of(*(np.shape(v)[:-1] for v in vectors), *(np.shape(x) for x in scalars))
    args = [K.as_rows(v, batch, 3) for v in vectors] + [K.as_rows(x, batch) for x in scalars]
    out = np.empty(int(np.prod(batch, dtype=int)), dtype=dtype)
    rows_function(*args, *(() if cfg is None else (K.cached_config_vector(cfg),)), out)
    return K.like_inputs(out.reshape(batch), *vectors, *scalars)


def _kernels():
    from gym_spacearm import kernels

    return kernels


def r_geo(p_mid: np.ndarray, p_lf: np.ndarray, p_rf: np.ndarray, p_obj: np.ndarray,
          cfg: RewardConfig) -> np.ndarray:
    """Eq. (2): ``sum_i alpha_i (1 - tanh(lambda_i d_i))`` (``alpha_i``, ``lambda_i``: the ``geo_*_weight``
    and ``geo_*_width`` fields of :class:`RewardConfig`).

    ``d_1`` is the mean distance of gripper centre and both fingertips to the object, ``d_2`` the
    gripper-centre distance, ``d_3`` the gripper-centre distance in the paper's X-Z plane.
    """
    return _run(_kernels().geo_rows, (p_mid, p_lf, p_rf, p_obj), (), cfg)


def r_sym(p_mid: np.ndarray, p_lf: np.ndarray, p_rf: np.ndarray, p_obj: np.ndarray,
          cfg: RewardConfig) -> np.ndarray:
    """Eq. (3): ``alpha_4 (1 - tanh(lambda_4 |y_lf - y_rf|)) + gamma_1 max(0, delta_1 - |y_mid - y_obj|)``
    (``sym_level_weight``, ``sym_level_width``, ``sym_band_slope``, ``sym_band_half_width``)."""
    return _run(_kernels().sym_rows, (p_mid, p_lf, p_rf, p_obj), (), cfg)


def r_hover(p_mid: np.ndarray, p_obj: np.ndarray, cfg: RewardConfig) -> np.ndarray:
    """Eq. (4): ``-exp(lambda_5 (|y_mid - y_obj| - delta_2))`` (``hover_rate``, ``hover_offset``), the
    exponent clipped at ``hover_max_exponent``."""
    return _run(_kernels().hover_rows, (p_mid, p_obj), (), cfg)


def r_tactile_grasp(gap: np.ndarray, side: np.ndarray, f_lf: np.ndarray, f_rf: np.ndarray,
                    dir_lf: np.ndarray, dir_rf: np.ndarray, contact_lf: np.ndarray,
                    contact_rf: np.ndarray, cfg: RewardConfig) -> np.ndarray:
    """Eq. (5), ``r_t-g``.

    ``alpha_5 exp(-lambda_6 |gap - (s_obj + eps)|) + 1/2 [ (1 - tanh(lambda_7 s))
    + (f_lf . d_lf + f_rf . d_rf) + (1_lf + 1_rf) ]`` (``tactile_gap_weight``, ``tactile_gap_width``,
    ``tactile_balance_width``, ``tactile_gap_margin``)

    The paper's force-direction products are in newtons and unbounded; here each is divided by
    ``tactile_force_scale`` and clipped to [-1, 1], so a firm, well-aimed squeeze is worth 1 per finger. With
    ``gate_symmetry_on_contact`` the balance kernel counts only while both pads touch (otherwise an
    open gripper far away, with both forces zero, would collect it).

    :param gap: ``(...)`` distance between the fingertips (m).
    :param side: ``(...)`` the object's side ``s_obj`` (m).
    :param dir_lf: ``(..., 3)`` unit direction from the left fingertip to the object centre.
    """
    K = _kernels()
    batch = K.batch_of(*(np.shape(v)[:-1] for v in (f_lf, f_rf, dir_lf, dir_rf)),
                       *(np.shape(x) for x in (gap, side, contact_lf, contact_rf)))
    vectors = [K.as_rows(v, batch, 3) for v in (f_lf, f_rf, dir_lf, dir_rf)]
    gap_, side_, c_lf, c_rf = (K.as_rows(x, batch) for x in (gap, side, contact_lf, contact_rf))
    out = np.empty(int(np.prod(batch, dtype=int)))
    K.tactile_grasp_rows(gap_, side_, *vectors, c_lf, c_rf, K.cached_config_vector(cfg), out)
    return K.like_inputs(out.reshape(batch), gap, f_lf)


def r_pose_lift(approach_axis: np.ndarray, carry: np.ndarray, holding: np.ndarray,
                cfg: RewardConfig) -> np.ndarray:
    """Eq. (6), ``r_p-l = alpha_8 y_eef . (-y) + alpha_9 min(gamma_2 (h + delta_3), gamma_2)``
    (``pose_weight``, ``lift_progress_weight``, ``lift_progress_cap``, ``lift_progress_offset``).

    ``y_eef`` is the gripper's approach axis (palm to fingertips), so the first part is 1 for a
    top-down grasp. ``h`` is the carry: the object's displacement along the lift axis since both
    pads closed on it, divided by ``lift_height`` so that the cap is reached at the lift target.
    The lift part is paid only while ``holding`` (both pads in contact): an object knocked away or
    drifting in microgravity also "rises".

    :param approach_axis: ``(..., 3)`` unit approach axis of the gripper.
    :param carry: ``(...)`` the carry ``h`` (m).
    :param holding: ``(...)`` 1 while both pads touch the object.
    """
    return _run(_kernels().pose_lift_rows, (approach_axis,), (carry, holding), cfg)


def action_rate_penalty(action: np.ndarray, previous_action: np.ndarray) -> np.ndarray:
    """``-||a_t - a_{t-1}||^2 / dim``: discourages jerky commands; ``(..., n) -> (...)``."""
    K = _kernels()
    n = np.shape(action)[-1]
    batch = K.batch_of(np.shape(action)[:-1], np.shape(previous_action)[:-1])
    rows = [K.as_rows(a, batch, n) for a in (action, previous_action)]
    out = np.empty(int(np.prod(batch, dtype=int)))
    K.action_rate_rows(*rows, out)
    return K.like_inputs(out.reshape(batch), action)


def is_approached(p_mid: np.ndarray, p_obj: np.ndarray, cfg: RewardConfig) -> np.ndarray:
    """Stage-1 success: the gripper centre is within ``approach_distance`` of the object centre (the
    frame's ``approached`` also counts a grasp)."""
    return _run(_kernels().approached_rows, (p_mid, p_obj), (), cfg, dtype=bool)


def is_grasped(p_lf: np.ndarray, p_rf: np.ndarray, p_obj: np.ndarray, gap: np.ndarray,
               side: np.ndarray, f_lf_norm: np.ndarray, f_rf_norm: np.ndarray,
               cfg: RewardConfig) -> np.ndarray:
    """Stage-2 success, from position and tactile cues (a grasp also counts as ``approached``).

    The object's centre lies between the pads (its projection on the fingertip segment falls in
    the segment's middle half, within ``s_obj / 2`` of the segment's line, so both pads press on
    faces, not past an edge), both ``||f_i|| >= contact_force``, the forces are balanced
    (``s / (||f_lf|| + ||f_rf||) <= balance_tolerance``) and the gap fits the object:
    ``|gap - (s_obj + grasp_gap_offset)| <= grasp_gap_tolerance``.
    """
    return _run(_kernels().grasped_rows, (p_lf, p_rf, p_obj), (gap, side, f_lf_norm, f_rf_norm), cfg, dtype=bool)


def is_lifted(grasped: np.ndarray, carry: np.ndarray, cfg: RewardConfig) -> np.ndarray:
    """Stage-3 success: grasped, and carried at least ``lift_height`` along the lift axis since both
    pads closed on the object (the contact held all the way)."""
    K = _kernels()
    batch = K.batch_of(np.shape(grasped), np.shape(carry))
    grasped_rows = np.ascontiguousarray(np.broadcast_to(np.asarray(grasped, dtype=bool), batch).reshape(-1))
    out = np.empty(int(np.prod(batch, dtype=int)), dtype=bool)
    K.lifted_rows(grasped_rows, K.as_rows(carry, batch), K.cached_config_vector(cfg), out)
    return K.like_inputs(out.reshape(batch), grasped, carry)


def contact_force_penalty(contact_force_max: np.ndarray, cfg: RewardConfig) -> np.ndarray:
    """``-min(max(0, F - F_safe) / F_safe, 1)`` with ``F`` the largest net force of a gripper part
    (either finger, pad included, or the hand) on the object (N): 0 up to ``safe_contact_force``,
    -1 at twice it; ``(...) -> (...)``."""
    return _run(_kernels().contact_force_rows, (), (contact_force_max,), cfg)


@dataclass(frozen=True)
class RewardContext:
    """What a reward term reads at a step; every array has the batch shape ``(N,)`` in front.

    :param frame: the step's frame (:func:`gym_spacearm.kernels.world_frame`: positions in m, forces in N,
        velocities in m/s, flags), ``(N, ...)`` arrays.
    :param action: ``(N, n)`` the clipped action of this step.
    :param previous_action: ``(N, n)`` the episode's previous action.
    :param success: ``(N,)`` bool, the current stage's success flag.
    :param config: the reward parameters.
    """

    frame: Mapping[str, Any]
    action: Any
    previous_action: Any
    success: Any
    config: RewardConfig


@dataclass(frozen=True)
class RewardTerm:
    """One reward term as data: ``func(context, **params)`` gives its unweighted value ``(N,)`` per step.

    The environment reports it as ``info["raw_<name>"]`` and, weighted by the current stage's
    ``reward_weights[name]`` (:class:`gym_spacearm.curriculum.Stage`; 0 where a stage does not name
    it), as ``info["reward_<name>"]``; the step's reward is the sum of the weighted terms. A new term
    is a module-level function (so that environments pickle, for ``SubprocVecEnv``) and a record:

        def cube_speed(context, scale=1.0):
            return -scale * np.linalg.norm(context.frame["obj_linvel"], axis=-1)   # m/s

        terms = (*DEFAULT_REWARD_TERMS, RewardTerm("cube_speed", cube_speed, {"scale": 1.0}))
        gym.make("SpaceArmGrasp-v1", reward_terms=terms,
                 stages=tuple(s.with_weights(cube_speed=0.2) for s in DEFAULT_STAGES))

    :param name: the term's name (an identifier: it becomes ``info`` keys and ``reward/<name>`` in logs).
    :param func: ``func(context: RewardContext, **params) -> (N,)`` float array.
    :param params: the term's own parameters, named by meaning (the built-in terms read theirs from
        ``context.config``, a :class:`RewardConfig`).
    :param description: one line for tables and logs.
    """

    name: str
    func: Callable[..., Any]
    params: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"RewardTerm.name must be an identifier (it names info keys), got {self.name!r}")
        if not callable(self.func):
            raise ValueError(f"RewardTerm.func of {self.name!r} must be callable, got {self.func!r}")
        if not isinstance(self.params, Mapping) or not all(isinstance(k, str) for k in self.params):
            raise ValueError(f"RewardTerm.params of {self.name!r} must be a mapping of names to values, "
                             f"got {self.params!r}")
        object.__setattr__(self, "params", dict(self.params))

    def __call__(self, context: RewardContext) -> Any:
        return self.func(context, **self.params)


def geo_term(c: RewardContext) -> Any:
    """Eq. (2), :func:`r_geo`."""
    f = c.frame
    return r_geo(f["p_mid"], f["p_lf"], f["p_rf"], f["p_obj"], c.config)


def sym_term(c: RewardContext) -> Any:
    """Eq. (3), :func:`r_sym`."""
    f = c.frame
    return r_sym(f["p_mid"], f["p_lf"], f["p_rf"], f["p_obj"], c.config)


def hover_term(c: RewardContext) -> Any:
    """Eq. (4), :func:`r_hover`."""
    return r_hover(c.frame["p_mid"], c.frame["p_obj"], c.config)


def tactile_grasp_term(c: RewardContext) -> Any:
    """Eq. (5), :func:`r_tactile_grasp`."""
    f = c.frame
    return r_tactile_grasp(f["gap"], f["side"], f["f_lf"], f["f_rf"], f["dir_lf"], f["dir_rf"],
                           f["contact_lf"], f["contact_rf"], c.config)


def pose_lift_term(c: RewardContext) -> Any:
    """Eq. (6), :func:`r_pose_lift`, the lift paid while both pads touch."""
    f = c.frame
    return r_pose_lift(f["approach_axis"], f["carry"], f["contact_lf"] * f["contact_rf"], c.config)


def success_term(c: RewardContext) -> Any:
    """1 on every step the current stage's success criterion holds."""
    return namespace(c.success).as_float(c.success)


def action_rate_term(c: RewardContext) -> Any:
    """:func:`action_rate_penalty` of this step's action against the previous one."""
    return action_rate_penalty(c.action, c.previous_action)


def collision_term(c: RewardContext) -> Any:
    """-1 on every step an arm link touches the cabin."""
    return -c.frame["collision"]


def contact_force_term(c: RewardContext) -> Any:
    """:func:`contact_force_penalty` of the largest force of a gripper part on the object."""
    return contact_force_penalty(c.frame["contact_force_max"], c.config)


def workspace_term(c: RewardContext) -> Any:
    """-1 on the step the object leaves the workspace."""
    out = c.frame["out_of_workspace"]
    return -namespace(out).as_float(out)


#: The environment's reward terms, in the order of ``info["reward_<term>"]`` and of the step's sum.
DEFAULT_REWARD_TERMS: tuple[RewardTerm, ...] = (
    RewardTerm("geo", geo_term, description="eq. (2) geometric proximity"),
    RewardTerm("sym", sym_term, description="eq. (3) pose and symmetry regularisation"),
    RewardTerm("hover", hover_term, description="eq. (4) failure-aversion (hover) penalty"),
    RewardTerm("t_g", tactile_grasp_term, description="eq. (5) tactile-grasp consistency"),
    RewardTerm("p_l", pose_lift_term, description="eq. (6) pose-lift guidance"),
    RewardTerm("success", success_term, description="1 on every step the current stage's success criterion holds"),
    RewardTerm("action_rate", action_rate_term, description="-mean squared change of the action"),
    RewardTerm("collision", collision_term, description="-1 on every step an arm link touches the cabin"),
    RewardTerm("contact_force", contact_force_term,
               description="-(F - F_safe) / F_safe, clipped to [-1, 0]: a gripper part's force above safe_contact_force"),
    RewardTerm("workspace", workspace_term, description="-1 on the step the object leaves the workspace"),
)
#: The names of :data:`DEFAULT_REWARD_TERMS`, in order.
REWARD_TERMS: tuple[str, ...] = tuple(term.name for term in DEFAULT_REWARD_TERMS)


def check_reward_terms(terms: Any) -> tuple[RewardTerm, ...]:
    """``terms`` as a tuple of :class:`RewardTerm` with distinct names, else a ``ValueError`` naming the problem."""
    if isinstance(terms, (str, RewardTerm)) or not isinstance(terms, Sequence):
        raise ValueError(f"reward_terms must be a sequence of RewardTerm, got {terms!r}")
    terms = tuple(terms)
    bad = [t for t in terms if not isinstance(t, RewardTerm)]
    if bad or not terms:
        raise ValueError(f"reward_terms must be a non-empty sequence of RewardTerm, got {bad or terms!r}")
    names = [t.name for t in terms]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"reward_terms must have distinct names, got {repeated} more than once")
    return terms
