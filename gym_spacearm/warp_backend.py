"""A backend of the step engine on MuJoCo Warp (the optional ``gpu`` extra), on the CPU or a GPU.

:class:`WarpBackend` implements :class:`gym_spacearm.backend.SimulationBackend` over
``mujoco_warp``: ``put_model`` with the object's per-world fields batched, ``make_data(nworld=N)``,
``step``, ``reset_data`` by world, ``set_const`` and ``forward``. Every array the engine reads or
writes is a zero-copy view of a Warp array: a numpy view (``arrays="numpy"``, the CPU device
only) or a torch tensor on the Warp array's device (``arrays="torch"``, through ``wp.to_torch``),
with which :class:`~gym_spacearm.engine.GraspEngine` runs its compiled step where the arrays are
(one CUDA thread per world on a GPU, :mod:`gym_spacearm.launch`). On a CUDA device the ``nstep`` physics
substeps of a control step are captured once as a CUDA graph (after one eager call that compiles
the kernels) and launched as one; on the CPU they run directly. ``tests/test_warp_backend.py``
checks both array kinds against the C engine on the CPU. Differences from the C backends, by
design of MuJoCo Warp:

* float32 physics (the C engine is float64): states agree to about 1e-5 m over tens of steps;
* no warning counters: a divergence is seen through a non-finite state only;
* ``forward`` runs for every world (Warp has no per-world forward): after a reset, the other
  worlds' outputs are recomputed at their current state instead of lagging one substep.

    pip install -e ".[gpu]"     # mujoco-warp and warp-lang; Warp's first use compiles its kernels (about a minute)
"""

from __future__ import annotations

import contextlib
import os
from typing import Sequence

import mujoco
import numpy as np

from gym_spacearm.backend import ViewedArrays

#: Model fields the engine writes per world (the object's kind, scales and velcro force), batched
#: in the Warp model, with ``set_const``'s outputs that depend on them.
PER_WORLD_FIELDS: tuple[str, ...] = ("body_mass", "body_inertia", "geom_size", "geom_rbound", "geom_aabb",
                                     "geom_friction", "geom_rgba", "actuator_gainprm", "body_invweight0",
                                     "dof_invweight0", "body_subtreemass")
#: How each Warp array is viewed as the C engine's layout (a flat trailing axis where MuJoCo has one).
_FLAT = {"xquat": 4, "xiquat": 4, "site_xquat": 4, "geom_aabb": 6}


#: The environment variable that keeps Warp's own logging (its initialisation, each kernel module
#: it loads): ``SPACEARM_WARP_VERBOSE=1``. Unset, Warp is quiet.
WARP_VERBOSE_VARIABLE = "SPACEARM_WARP_VERBOSE"

#: The kinds of arrays a :class:`WarpBackend` hands the engine.
ARRAY_KINDS = ("numpy", "torch")


class WarpBackend(ViewedArrays):
    """``num_worlds`` worlds of ``model`` on MuJoCo Warp, on ``device`` (``"cpu"``, ``"cuda"``, ``"cuda:1"``).

    :param nconmax: contacts per world Warp allocates for (default: Warp's).
    :param njmax: constraint rows per world (default: Warp's).
    :param arrays: ``"numpy"`` (zero-copy numpy views; CPU only) or ``"torch"`` (``wp.to_torch``
        tensors on ``device``).
    """

    def __init__(self, model: mujoco.MjModel, num_worlds: int, device: str = "cpu",
                 nconmax: int | None = None, njmax: int | None = None, arrays: str = "numpy") -> None:
        try:
            import warp

            # Warp logs its initialisation and every kernel module it loads (about 60 lines per
            # process); quiet unless asked, set before mujoco_warp's import initialises it.
            if os.environ.get(WARP_VERBOSE_VARIABLE, "") in ("", "0"):
                warp.config.log_level = getattr(warp, "LOG_ERROR", 40)   # Warp >= 1.20
                warp.config.quiet = True                                 # earlier Warp
            import mujoco_warp
        except ImportError as error:  # pragma: no cover  (the optional extra)
            raise ImportError("WarpBackend needs the gpu extra: pip install -e \".[gpu]\" (mujoco-warp)") from error
        if arrays not in ARRAY_KINDS:
            raise ValueError(f"arrays must be one of {list(ARRAY_KINDS)}, got {arrays!r}")
        if arrays == "numpy" and device != "cpu":
            raise ValueError(f"device must be 'cpu' for arrays='numpy' (numpy views exist on the CPU only); "
                             f"use arrays='torch' on {device!r}")
        if isinstance(num_worlds, bool) or not isinstance(num_worlds, (int, np.integer)) or num_worlds < 1:
            raise ValueError(f"num_worlds must be an int >= 1, got {num_worlds!r}")
        try:
            warp.get_device(device)
        except (RuntimeError, ValueError) as error:
            raise ValueError(f"device must be a Warp device ('cpu', 'cuda', 'cuda:0', ...), got {device!r}: "
                             f"{error}") from None
        self._mjw, self._wp = mujoco_warp, warp
        self.model, self.num_worlds, self.device, self.arrays = model, int(num_worlds), device, arrays
        self._graphs: dict[int, object] = {}   # nstep -> the captured CUDA graph of that many substeps
        self._cuda = warp.get_device(device).is_cuda
        with warp.ScopedDevice(device):
            self.warp_model = mujoco_warp.put_model(model, batch_sizes={f: self.num_worlds for f in PER_WORLD_FIELDS})
            self.warp_data = mujoco_warp.make_data(model, nworld=self.num_worlds, nconmax=nconmax, njmax=njmax)
        self._data_source, self._model_source = self.warp_data, self.warp_model

    def _make_view(self, owner: object, name: str):
        source = getattr(owner, name)
        array = self._wp.to_torch(source) if self.arrays == "torch" else source.numpy()   # zero-copy both
        return array.reshape(tuple(array.shape[:2]) + (_FLAT[name],)) if name in _FLAT else array

    def time(self):
        if self.arrays == "torch":
            return self._wp.to_torch(self.warp_data.time).double()
        return self.warp_data.time.numpy().astype(float)

    def warnings(self):
        """Zeros: MuJoCo Warp keeps no warning counters (a divergence shows as a non-finite state)."""
        shape = (self.num_worlds, mujoco.mjtWarning.mjNWARNING)
        if self.arrays == "torch":
            import torch

            return torch.zeros(shape, dtype=torch.int32, device=self._wp.device_to_torch(self.device))
        return np.zeros(shape, dtype=np.int32)

    @contextlib.contextmanager
    def _on_device(self):
        """Warp calls on :attr:`device`. On CUDA with torch arrays they are ordered with torch's work:
        Warp's stream first waits for what torch queued (the engine's writes), and afterwards torch's
        stream waits for Warp's (the engine then reads the outputs)."""
        wp = self._wp
        ordered = self._cuda and self.arrays == "torch"
        if ordered:
            import torch

            torch_stream = wp.stream_from_torch(torch.cuda.current_stream(wp.device_to_torch(self.device)))
            wp.get_stream(self.device).wait_stream(torch_stream)
        with wp.ScopedDevice(self.device):
            yield
        if ordered:
            torch_stream.wait_stream(wp.get_stream(self.device))

    def step(self, nstep: int) -> None:
        wp = self._wp
        with self._on_device():
            if not self._cuda:
                for _ in range(nstep):
                    self._mjw.step(self.warp_model, self.warp_data)
                return
            graph = self._graphs.get(nstep)
            if graph is None:
                if nstep not in self._graphs:     # first call: run eagerly (compiles the kernels), capture next time
                    self._graphs[nstep] = None
                    for _ in range(nstep):
                        self._mjw.step(self.warp_model, self.warp_data)
                    return
                with wp.ScopedCapture() as capture:
                    for _ in range(nstep):
                        self._mjw.step(self.warp_model, self.warp_data)
                graph = self._graphs[nstep] = capture.graph
            wp.capture_launch(graph)

    def reset(self, ids: Sequence[int] | np.ndarray) -> None:
        mask = np.zeros(self.num_worlds, dtype=bool)
        mask[np.asarray(ids)] = True
        with self._on_device():
            self._mjw.reset_data(self.warp_model, self.warp_data, reset=self._wp.array(mask, dtype=bool))

    def set_const(self, ids: Sequence[int] | np.ndarray) -> None:
        with self._on_device():
            self._mjw.set_const(self.warp_model, self.warp_data)

    def forward(self, ids: Sequence[int] | np.ndarray) -> None:
        with self._on_device():
            self._mjw.forward(self.warp_model, self.warp_data)
