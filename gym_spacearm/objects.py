"""The catalogue of target objects: cubes of three sizes and masses, one semantic class each.

The environment picks one kind per episode (uniformly, or the kind named by ``object_kind``) and
writes its size and mass into the compiled model before the episode starts.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ObjectKind:
    """One kind of target object.

    :param name: the semantic class, also the value accepted by ``object_kind=``.
    :param side: the cube's side length ``s_obj`` (m).
    :param mass: its mass (kg).
    :param rgba: its colour, so that the class is visible in renders.
    """

    name: str
    side: float
    mass: float
    rgba: tuple[float, float, float, float]


#: Every kind the environment can spawn, in the order of the semantic one-hot.
#: Sizes fit the gripper's 0.12 m maximum opening with room to spare at any yaw (a 6 cm cube's diagonal is 8.5 cm).
OBJECT_KINDS: tuple[ObjectKind, ...] = (
    ObjectKind("sample_vial_case", side=0.040, mass=0.15, rgba=(0.95, 0.85, 0.15, 1.0)),
    ObjectKind("tool_box", side=0.050, mass=0.40, rgba=(0.10, 0.55, 0.85, 1.0)),
    ObjectKind("battery_pack", side=0.060, mass=0.80, rgba=(0.80, 0.20, 0.20, 1.0)),
)

OBJECT_KIND_NAMES: tuple[str, ...] = tuple(kind.name for kind in OBJECT_KINDS)


def object_kind_index(name: str) -> int:
    """Index of the kind called ``name`` in :data:`OBJECT_KINDS`.

    :raises ValueError: naming the allowed kinds when ``name`` is not one of them.
    """
    try:
        return OBJECT_KIND_NAMES.index(name)
    except ValueError:
        raise ValueError(
            f"object_kind must be one of {list(OBJECT_KIND_NAMES)} or None, got {name!r}"
        ) from None
