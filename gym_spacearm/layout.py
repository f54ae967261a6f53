"""Observation layouts, written once: each modality is a sequence of named, sized, bounded entries.

A :class:`Layout` is the single source of where a quantity sits in a modality's vector. The
read-out (:func:`gym_spacearm.kernels.world_frame`) *packs* named pieces into a vector in the layout's
order, and everything that reads a slot back (rewards, the scripted expert, docs tables, tests)
takes it by name through :attr:`Layout.slices`. Reordering a layout therefore moves a quantity in
the observation and nowhere else (``tests/test_engine.py`` reorders one and checks the rewards).

Units: positions m (world frame), velocities m/s and rad/s, forces N.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from gymnasium import spaces

from gym_spacearm.objects import OBJECT_KINDS
from gym_spacearm.ops import is_tensor, namespace

# Observation bounds (finite, per quantity): values are clipped into them.
_POS, _AXIS, _VEL, _ANGVEL = 2.0, 1.0, 10.0, 50.0
_FORCE = 200.0


class Layout:
    """A modality's vector: entries ``(name, size, low, high)`` in order.

    :param entries: the entries; names must be unique, sizes >= 1, ``low <= high``.
    :attr slices: ``name -> slice`` into the vector.
    :attr names: one name per scalar slot (``name`` for size 1, else ``name_0``, ``name_1``, ...).
    :attr space: the float32 ``Box`` with the entries' bounds.
    """

    def __init__(self, entries: tuple[tuple[str, int, float, float], ...]) -> None:
        names = [e[0] for e in entries]
        if len(set(names)) != len(names):
            raise ValueError(f"layout entry names must be unique, got {names}")
        self.entries = tuple(entries)
        self.slices: dict[str, slice] = {}
        low, high, slot_names, start = [], [], [], 0
        for name, size, lo, hi in self.entries:
            if size < 1 or lo > hi:
                raise ValueError(f"layout entry {name!r} needs size >= 1 and low <= high, got {size}, {lo}, {hi}")
            self.slices[name] = slice(start, start + size)
            start += size
            low += [lo] * size
            high += [hi] * size
            slot_names += [name] if size == 1 else [f"{name}_{i}" for i in range(size)]
        self.size = start
        self.names: tuple[str, ...] = tuple(slot_names)
        self.low = np.array(low, np.float32)
        self.high = np.array(high, np.float32)
        self.space = spaces.Box(self.low, self.high, dtype=np.float32)

    def __len__(self) -> int:
        return self.size

    def pack(self, pieces: Mapping[str, np.ndarray], batch: tuple[int, ...]) -> np.ndarray:
        """The vector ``batch + (size,)`` (float64) of the named ``pieces``, in this layout's order.

        :param pieces: ``name -> batch + (size,)`` array (or ``batch`` for a size-1 entry).
        """
        missing = [name for name, *_ in self.entries if name not in pieces]
        if missing:
            raise KeyError(f"pieces lack the layout entries {missing}")
        rank = len(batch) + 1
        values = [pieces[name] for name, *_ in self.entries]
        like = next((v for v in values if is_tensor(v)), None)
        xp = namespace(*values)
        arrays = [xp.asarray(v, like) if like is not None else np.asarray(v) for v in values]
        return xp.concatenate([piece if piece.ndim == rank else piece.reshape(batch + (size,))
                               for piece, (_, size, _, _) in zip(arrays, self.entries, strict=True)], axis=-1)

    def reordered(self, order: tuple[str, ...]) -> "Layout":
        """The same entries in ``order`` (a permutation of the entry names)."""
        by_name = {e[0]: e for e in self.entries}
        if sorted(order) != sorted(by_name):
            raise ValueError(f"order must be a permutation of {list(by_name)}, got {list(order)}")
        return Layout(tuple(by_name[name] for name in order))


#: Geometry modality. Positions in m, velocities in m/s and rad/s.
GEOMETRY = Layout((
    ("mid_rel_obj", 3, -_POS, _POS),      # p_mid - p_obj: gripper centre relative to the object
    ("lf_rel_obj", 3, -_POS, _POS),       # p_lf - p_obj: left fingertip relative to the object
    ("rf_rel_obj", 3, -_POS, _POS),       # p_rf - p_obj
    ("approach_axis", 3, -_AXIS, _AXIS),  # gripper approach axis (palm -> fingertips), unit
    ("closing_axis", 3, -_AXIS, _AXIS),   # gripper closing axis (left -> right fingertip), unit
    ("gap", 1, 0.0, 0.2),                 # gap_eef: fingertip distance
    ("obj_linvel", 3, -_VEL, _VEL),       # object linear velocity
    ("obj_angvel", 3, -_ANGVEL, _ANGVEL),  # object angular velocity
    ("obj_x_axis", 3, -_AXIS, _AXIS),     # object frame x axis (cube face normal)
    ("obj_z_axis", 3, -_AXIS, _AXIS),     # object frame z axis (cube face normal)
    ("grip_linvel", 3, -_VEL, _VEL),      # gripper-centre linear velocity
    ("carry", 1, -_POS, _POS),            # h: object displacement along the lift axis since both pads closed on it
    ("arm_qpos", 7, -1.0, 1.0),           # arm joint positions, scaled to [-1, 1] over their range
))
#: Tactile modality: the features of the paper's eq. (1).
TACTILE = Layout((
    ("f_lf", 3, -_FORCE, _FORCE),            # left pad force on the object, world frame (N)
    ("f_rf", 3, -_FORCE, _FORCE),            # right pad force on the object (N)
    ("f_lf_norm", 1, 0.0, 2 * _FORCE),       # ||f_lf||
    ("f_rf_norm", 1, 0.0, 2 * _FORCE),       # ||f_rf||
    ("symmetry", 1, 0.0, 2 * _FORCE),        # s = | ||f_lf|| - ||f_rf|| |
    ("cos_theta_lf", 1, -1.0, 1.0),          # alignment of f_lf with the tip -> centre-of-mass direction
    ("cos_theta_rf", 1, -1.0, 1.0),
    ("contact_lf", 1, 0.0, 1.0),             # 1_lf_t
    ("contact_rf", 1, 0.0, 1.0),             # 1_rf_t
))
#: Semantic modality: constant within an episode.
SEMANTIC = Layout((
    ("kind_onehot", len(OBJECT_KINDS), 0.0, 1.0),  # object class
    ("side", 1, 0.0, 0.1),                         # s_obj (m)
    ("mass", 1, 0.0, 10.0),                        # kg (after the reset's mass scale)
    ("attached", 1, 0.0, 1.0),                     # 1 in the "velcro" variant (the object was mounted)
))

#: The modalities, in their fixed concatenation order.
MODALITIES: tuple[str, ...] = ("geometry", "tactile", "semantic")
#: The default layout of each modality.
LAYOUTS: dict[str, Layout] = {"geometry": GEOMETRY, "tactile": TACTILE, "semantic": SEMANTIC}
#: The name of every entry of each modality, in order.
FEATURE_NAMES: dict[str, tuple[str, ...]] = {m: layout.names for m, layout in LAYOUTS.items()}


def modality_space() -> spaces.Dict:
    """The base observation space: a ``Dict`` of the three modalities' boxes (a new ``Dict`` per call)."""
    return spaces.Dict({m: LAYOUTS[m].space for m in MODALITIES})
