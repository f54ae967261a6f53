"""The step engine's seam to the simulator: state arrays in, state arrays out.

:class:`~gym_spacearm.engine.GraspEngine` never calls MuJoCo itself. It reads and writes
``(N, ...)`` arrays through a backend and asks it to step, reset, recompute constants or run the
forward pass for some worlds. These backends implement it:

* :class:`BatchBackend`: N worlds on one ``mujoco.batch.Batch`` (mujoco >= 4.0), stepped on
  ``num_threads`` threads with the GIL released; bit-identical to a loop of ``mj_step`` at any
  thread count. Used by :class:`~gym_spacearm.vector.SpaceArmGraspVectorEnv`.
* :class:`DataBackend`: one world on one ``MjModel`` / ``MjData`` (the arrays are ``(1, ...)``
  views of them), so that :class:`~gym_spacearm.env.SpaceArmGraspEnv` keeps Gymnasium's live
  ``env.unwrapped.model`` / ``env.unwrapped.data`` for rendering and for users' own MuJoCo calls.

* :class:`~gym_spacearm.warp_backend.WarpBackend`: N worlds on MuJoCo Warp (the optional ``gpu``
  extra), the same methods over device arrays (torch tensors with ``arrays="torch"``).

Fields: *state* fields (``qpos``, ``qvel``, ``ctrl``, ``xfrc_applied``) are writable and are the
world's state at its next call; *output* fields (``site_xpos``, ``xquat``, ``cvel``, ``cdof``,
``sensordata``, ...) are what the last call computed, as with ``mj_step``: one substep behind the
state after a step. *Model* fields (``body_mass``, ``geom_size``, ...) are per world and
writable; after writing mass or inertia, call :meth:`set_const` for those worlds.
"""

from __future__ import annotations

import os
from typing import Any, Protocol, Sequence

import mujoco
import mujoco.batch
import numpy as np

#: The MjData fields the engine reads (outputs); the state fields it writes are ``qpos``, ``qvel``,
#: ``ctrl`` and ``xfrc_applied``.
#: Orientations are read as quaternions (``xquat``, ``site_xquat``), which MuJoCo and MuJoCo Warp both keep.
OUTPUT_FIELDS: tuple[str, ...] = ("xpos", "xquat", "xipos", "xiquat", "site_xpos", "site_xquat", "cvel", "cdof",
                                  "subtree_com", "sensordata")


class SimulationBackend(Protocol):
    """What the engine needs from a simulator of ``num_worlds`` copies of one model."""

    #: The model every world was made from (its structural fields are shared).
    model: mujoco.MjModel
    num_worlds: int

    def state(self, name: str) -> np.ndarray:
        """A live, writable ``(N, ...)`` view of state field ``name`` (``qpos``, ``qvel``, ``ctrl``, ``xfrc_applied``)."""

    def output(self, name: str) -> np.ndarray:
        """A live, read-only ``(N, ...)`` view of output field ``name`` (one of :data:`OUTPUT_FIELDS`)."""

    def model_field(self, name: str) -> np.ndarray:
        """A live, writable ``(N, ...)`` view of per-world model field ``name`` (e.g. ``body_mass``)."""

    def time(self) -> np.ndarray:
        """``(N,)`` each world's simulated time (s)."""

    def warnings(self) -> np.ndarray:
        """``(N, mjNWARNING)`` each world's warning counters since its last reset."""

    def step(self, nstep: int) -> None:
        """Advance every world by ``nstep`` calls of ``mj_step``."""

    def reset(self, ids: np.ndarray) -> None:
        """Reset worlds ``ids`` to the model's defaults (state and warnings), without a forward pass."""

    def set_const(self, ids: np.ndarray) -> None:
        """Recompute the mass-dependent model constants (``mj_setConst``) of worlds ``ids``."""

    def forward(self, ids: np.ndarray) -> None:
        """Run ``mj_forward`` for worlds ``ids`` (their outputs become current)."""


def check_num_threads(num_threads: int | None) -> int:
    """``num_threads`` (None: the machine's cores) as an int >= 1, else a ``ValueError`` naming it."""
    if num_threads is None:
        return os.cpu_count() or 1
    if isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer)) or num_threads < 1:
        raise ValueError(f"num_threads must be an int >= 1 or None (the machine's cores), got {num_threads!r}")
    return int(num_threads)


class BatchBackend:
    """``num_worlds`` worlds of ``model`` on a ``mujoco.batch.Batch`` with ``num_threads`` threads.

    The batch copies ``model``: set global options (``opt.density``, ...) before making it.
    """

    def __init__(self, model: mujoco.MjModel, num_worlds: int, num_threads: int | None = None) -> None:
        self.model = model
        self.num_worlds = int(num_worlds)
        self.num_threads = check_num_threads(num_threads)
        self.batch = mujoco.batch.Batch(model, self.num_worlds, self.num_threads)
        # Outputs are registered once, before the first call, so that every call copies them out.
        for name in OUTPUT_FIELDS:
            self.batch.bind(name)

    def state(self, name: str) -> np.ndarray:
        return self.batch.bind(name)

    def output(self, name: str) -> np.ndarray:
        return self.batch.bind(name)

    def model_field(self, name: str) -> np.ndarray:
        return self.batch.expand(name)

    def time(self) -> np.ndarray:
        return self.batch.bind("time")

    def warnings(self) -> np.ndarray:
        return self.batch.warning[..., 1]      # mjWarningStat is (lastinfo, number)

    def step(self, nstep: int) -> None:
        self.batch.step(None, nstep)

    def reset(self, ids: np.ndarray) -> None:
        self.batch.reset(_ids(ids, self.num_worlds), stage=mujoco.mjtStage.mjSTAGE_NONE)

    def set_const(self, ids: np.ndarray) -> None:
        self.batch.set_const(_ids(ids, self.num_worlds))

    def forward(self, ids: np.ndarray) -> None:
        self.batch.forward(_ids(ids, self.num_worlds))

    def world_data(self, world: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """World ``world``'s model and data, materialised (copies), with its forward pass run: to
        render it or to pass it to any MuJoCo function. Writes to them do not reach the batch."""
        model = self.batch.get_model(world)
        data = self.batch.get_data(world)
        mujoco.mj_forward(model, data)
        return model, data


class ViewedArrays:
    """The array side of a backend whose fields are views of a data object and a model object,
    made once per field by :meth:`_make_view` and cached (the objects never reallocate)."""

    _data_source: object
    _model_source: object

    def _make_view(self, owner: object, name: str) -> np.ndarray:  # pragma: no cover  (each backend's own)
        raise NotImplementedError

    def _view(self, owner: object, name: str) -> np.ndarray:
        views = self.__dict__.setdefault("_views", {})
        view = views.get(name)
        if view is None:
            view = views[name] = self._make_view(owner, name)
        return view

    def state(self, name: str) -> np.ndarray:
        return self._view(self._data_source, name)

    def output(self, name: str) -> np.ndarray:
        return self._view(self._data_source, name)

    def model_field(self, name: str) -> np.ndarray:
        return self._view(self._model_source, name)


class DataBackend(ViewedArrays):
    """One world on ``model`` / ``data`` themselves: every array is a ``(1, ...)`` view of them."""

    num_worlds = 1

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self._data_source, self._model_source = data, model
        self._warnings = data.warning.number[None]

    def _make_view(self, owner: object, name: str) -> np.ndarray:
        return getattr(owner, name)[None]

    def time(self) -> np.ndarray:
        return np.array([self.data.time])

    def warnings(self) -> np.ndarray:
        return self._warnings

    def step(self, nstep: int) -> None:
        mujoco.mj_step(self.model, self.data, nstep=nstep)

    def reset(self, ids: np.ndarray) -> None:
        mujoco.mj_resetData(self.model, self.data)

    def set_const(self, ids: np.ndarray) -> None:
        mujoco.mj_setConst(self.model, self.data)

    def forward(self, ids: np.ndarray) -> None:
        mujoco.mj_forward(self.model, self.data)


def _ids(ids: Sequence[int] | np.ndarray, n: int) -> np.ndarray | None:
    """``ids`` for a batch call: None (every world, the batch's fast path) when they are all."""
    ids = np.asarray(ids, dtype=np.int32)
    return None if len(ids) == n else ids


class TorchViews(ViewedArrays):
    """Another backend with its arrays seen as torch tensors that share their memory (``torch.from_numpy``).

    The engine then steps the tensors' own memory on the C engine's physics (on the CPU): the
    torch-tensor env on CPU and its check against the numpy one. Stepping, resets and
    ``set_const`` are the wrapped backend's.

    :param backend: a backend whose arrays are numpy (:class:`BatchBackend`, :class:`DataBackend`)
    """

    def __init__(self, backend: SimulationBackend) -> None:
        import torch

        self._torch, self.inner = torch, backend
        self.model, self.num_worlds = backend.model, backend.num_worlds
        # The sources are the wrapped backend's accessors (its state and outputs are the same arrays).
        self._data_source, self._model_source = backend.state, backend.model_field

    def _make_view(self, owner: Any, name: str):
        import warnings

        with warnings.catch_warnings():   # MuJoCo's outputs are read-only views; the engine only reads them
            warnings.filterwarnings("ignore", message="The given NumPy array is not writable")
            return self._torch.from_numpy(owner(name))

    def time(self):
        return self._torch.as_tensor(np.asarray(self.inner.time()))

    def warnings(self):
        return self._torch.as_tensor(np.asarray(self.inner.warnings()))

    def step(self, nstep: int) -> None:
        self.inner.step(nstep)

    def reset(self, ids: np.ndarray) -> None:
        self.inner.reset(ids)

    def set_const(self, ids: np.ndarray) -> None:
        self.inner.set_const(ids)

    def forward(self, ids: np.ndarray) -> None:
        self.inner.forward(ids)
