"""Where the compiled step runs: on the host (numpy memory, CPU tensors' memory) or on a CUDA device
(torch tensors), with the launchers of each; :class:`~gym_spacearm.engine.GraspEngine` holds one.

Both run the world functions of :mod:`gym_spacearm.kernels`: :class:`HostLaunch` through the CPU
launchers there (a loop over the worlds), :class:`CudaLaunch` through
:mod:`gym_spacearm.cuda_launchers` (one thread per world). Every array a launcher takes lives where
it runs; :meth:`HostLaunch.array` and :meth:`CudaLaunch.array` put the engine's constants and state
there.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numba
import numpy as np

from gym_spacearm import kernels as K


class ResolvedKernel:
    """A compiled launcher of :mod:`gym_spacearm.kernels` called through the overload its first call
    chose.

    numba's dispatcher types every argument of every call to choose the compiled overload: about
    0.1 us per argument, 3-5 us for a step's 30-50 arrays. An engine's arrays keep their types for
    its life (they are allocated once and written in place), so after the first call this calls
    that overload's compiled entry point directly. One instance serves one engine's calls (an
    engine makes its own through :meth:`HostLaunch.kernels`): a call with other types would be
    read as the first call's.
    """

    def __init__(self, dispatcher) -> None:
        self._dispatcher = dispatcher
        self._entry = None

    def __call__(self, *args):
        if self._entry is not None:
            return self._entry(*args)
        result = self._dispatcher(*args)
        overload = self._dispatcher.overloads.get(tuple(numba.typeof(a) for a in args))
        if overload is not None:
            self._entry = overload.entry_point
        return result


class HostLaunch:
    """The compiled step on host memory: numpy arrays, and CPU tensors read in place.

    :param tensors: whether the engine's users see tensors (a backend whose arrays are CPU tensors):
        every array handed out is then ``torch.from_numpy`` of the host one.
    """

    on_device = False

    def __init__(self, tensors: bool = False) -> None:
        self._from_numpy = None
        if tensors:
            import torch

            self._from_numpy = torch.from_numpy

    def view(self, values) -> np.ndarray:
        """A backend array's memory as a numpy array (a CPU tensor's own memory); a ``ValueError``
        for memory the host cannot address."""
        if type(values) is np.ndarray:
            return values
        device = getattr(values, "device", None)
        if getattr(device, "type", "cpu") != "cpu":
            raise ValueError(f"host memory is needed here; these arrays are on {device}")
        return values.detach().numpy()

    def array(self, values, dtype=None) -> np.ndarray:
        """Host ``values`` as a new array of the step (C-contiguous)."""
        return np.array(values, dtype=dtype, order="C")

    def empty(self, shape: tuple[int, ...], dtype=np.float64) -> np.ndarray:
        return np.empty(shape, dtype=dtype)

    def copy(self, values: np.ndarray) -> np.ndarray:
        return values.copy()

    def to_host(self, values) -> np.ndarray:
        """A host copy."""
        return np.array(values)

    def public(self, values: np.ndarray):
        """An array of the step as the engine's users see it (a tensor over the same memory for a
        tensor backend)."""
        return values if self._from_numpy is None else self._from_numpy(values)

    def actions(self, actions) -> np.ndarray:
        """``actions`` as C-contiguous float64 host memory."""
        if type(actions) is not np.ndarray:
            actions = actions.detach().cpu().numpy() if hasattr(actions, "detach") else np.asarray(actions)
        if actions.dtype != np.float64 or not actions.flags.c_contiguous:
            actions = np.ascontiguousarray(actions, dtype=np.float64)
        return actions

    def kernels(self) -> SimpleNamespace:
        """One engine's launchers (``control``, ``observe``, ``settle``, ``jacobian``): the CPU
        launchers of :mod:`gym_spacearm.kernels`, each a :class:`ResolvedKernel` of its own."""
        return SimpleNamespace(control=ResolvedKernel(K.control_worlds), observe=ResolvedKernel(K.observe_worlds),
                               settle=ResolvedKernel(K.settle_worlds), jacobian=ResolvedKernel(K.jacobian_worlds))


class _CudaKernels:
    """The CUDA launchers of :mod:`gym_spacearm.cuda_launchers`, one thread per world."""

    def _load_kernels(self) -> None:
        from gym_spacearm import cuda_launchers

        self._blocks = cuda_launchers.blocks
        self._threads = cuda_launchers.THREADS_PER_BLOCK
        self._control, self._observe, self._settle, self._jacobian = cuda_launchers.launchers()

    def _launch(self, kernel, n: int, args) -> None:
        kernel[self._blocks(n), self._threads](*args)

    def control(self, *args) -> None:
        self._launch(self._control, args[0].shape[0], args)

    def observe(self, *args) -> None:
        self._launch(self._observe, args[0].shape[0], args)

    def settle(self, *args) -> int:
        self._launch(self._settle, args[2].shape[0], args)
        return int(args[-1][:, K.B_DIVERGED].sum())

    def jacobian(self, *args) -> None:
        self._launch(self._jacobian, args[-1].shape[0], args)

    def kernels(self) -> SimpleNamespace:
        """The launchers (``control``, ``observe``, ``settle``, ``jacobian``), one CUDA thread per world."""
        return SimpleNamespace(control=self.control, observe=self.observe, settle=self.settle, jacobian=self.jacobian)


class CudaLaunch(_CudaKernels):
    """The compiled step on a CUDA device: torch tensors on ``device``, the CUDA launchers of
    :mod:`gym_spacearm.cuda_launchers` (numba's CUDA target: the ``gpu`` extra's ``numba-cuda``)."""

    on_device = True

    def __init__(self, device: Any) -> None:
        import torch

        self.torch, self.device = torch, device
        self._load_kernels()

    def view(self, values):
        return values

    def array(self, values, dtype=None):
        array = np.asarray(values, dtype=dtype)
        return self.torch.as_tensor(np.ascontiguousarray(array), device=self.device)

    def empty(self, shape: tuple[int, ...], dtype=np.float64):
        return self.torch.empty(shape, dtype=self.torch.from_numpy(np.zeros(0, dtype)).dtype, device=self.device)

    def copy(self, values):
        return values.clone()

    def to_host(self, values) -> np.ndarray:
        return values.detach().cpu().numpy().copy() if hasattr(values, "detach") else np.array(values)

    def public(self, values):
        return values

    def actions(self, actions):
        return self.torch.as_tensor(actions, dtype=self.torch.float64, device=self.device).contiguous()


class CudaSimulatorLaunch(_CudaKernels, HostLaunch):
    """Host memory stepped by the CUDA launchers under numba's CUDA simulator (the process must
    start with ``NUMBA_ENABLE_CUDASIM=1``): the GPU path's own kernels, checked on a CPU. The
    simulator runs every thread as Python, so this is for checks, not for speed."""

    def __init__(self) -> None:
        HostLaunch.__init__(self)
        self._load_kernels()

    def _launch(self, kernel, n: int, args) -> None:
        # The simulator moves whole buffers in and back: a strided view (mujoco.batch's per-world
        # fields) goes in as a contiguous copy, and what the kernel wrote there is copied back; a
        # read-only one (MuJoCo's outputs) as a copy the kernel only reads.
        strided = {k: a for k, a in enumerate(args)
                   if isinstance(a, np.ndarray) and not (a.flags.c_contiguous and a.flags.writeable)}
        copies = list(args)
        for k, a in strided.items():
            copies[k] = np.array(a, order="C")
        super()._launch(kernel, n, copies)
        for k, a in strided.items():
            if a.flags.writeable:
                a[...] = copies[k]


def launch_for(array) -> HostLaunch | CudaLaunch:
    """Where the compiled step runs for a backend whose arrays are like ``array``."""
    if isinstance(array, np.ndarray):
        return HostLaunch()
    device = getattr(array, "device", None)
    if getattr(device, "type", "cpu") == "cuda":
        return CudaLaunch(device)
    if getattr(device, "type", "cpu") != "cpu":
        raise ValueError(f"the step engine runs on host memory or a CUDA device; this backend's arrays are on {device}")
    return HostLaunch(tensors=True)
