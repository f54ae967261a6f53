"""Array functions for numpy arrays and torch tensors alike: ``xp = namespace(array)``.

The env's array plumbing calls ``xp.<function>`` where it would call ``np.<function>``: a layout
packing named pieces, the vector env's action checks and copies, a reset writing its draws into a
backend's arrays, the cabin air's constants. (The task's arithmetic itself is compiled per world,
:mod:`gym_spacearm.kernels`.) :data:`NUMPY`'s entries *are* the numpy functions; :class:`TorchOps`
gives their torch equivalents, on the tensors' own device. Torch is imported only when a tensor is
seen: ``gym_spacearm`` itself needs numpy only.

Only what the package uses is here; each function keeps numpy's name and argument order.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class NumpyOps:
    """The numpy functions the package calls, under their own names."""

    name = "numpy"
    maximum = staticmethod(np.maximum)
    minimum = staticmethod(np.minimum)
    sqrt = staticmethod(np.sqrt)
    isfinite = staticmethod(np.isfinite)
    where = staticmethod(np.where)
    concatenate = staticmethod(np.concatenate)
    copy = staticmethod(np.copy)

    @staticmethod
    def stack(arrays: Any, axis: int = 0) -> np.ndarray:
        """``np.stack`` (the same array) as one ``concatenate`` of the arrays with a new axis."""
        if axis < 0:
            axis += np.ndim(arrays[0]) + 1
        index = (slice(None),) * axis + (None,)
        return np.concatenate([np.asarray(a)[index] for a in arrays], axis=axis)

    @staticmethod
    def to_numpy(x: Any) -> np.ndarray:
        """A host copy (numpy: a copy)."""
        return np.array(x)

    @staticmethod
    def as_float(x: np.ndarray) -> np.ndarray:
        """Booleans (or numbers) as float64."""
        return np.asarray(x, dtype=float)

    @staticmethod
    def asarray(x: Any, like: Any) -> np.ndarray:
        """``x`` as an array of this namespace (for numpy: itself, unconverted)."""
        return np.asarray(x)


class TorchOps:
    """The same functions on torch tensors (numpy-like arguments: ``axis``, scalars broadcast)."""

    name = "torch"

    def __init__(self) -> None:
        import torch

        self.torch = torch
        self.sqrt, self.isfinite = torch.sqrt, torch.isfinite

    def _pair(self, a: Any, b: Any) -> tuple[Any, Any]:
        t = self.torch
        if not t.is_tensor(a):
            a = t.as_tensor(a, dtype=b.dtype if b.is_floating_point() else None, device=b.device)
        if not t.is_tensor(b):
            b = t.as_tensor(b, dtype=a.dtype if a.is_floating_point() else None, device=a.device)
        return a, b

    def maximum(self, a, b):
        return self.torch.maximum(*self._pair(a, b))

    def minimum(self, a, b):
        return self.torch.minimum(*self._pair(a, b))

    def where(self, condition, a, b):
        t = self.torch
        if t.is_tensor(a) or t.is_tensor(b):
            a, b = self._pair(a, b)
        return t.where(condition, a, b)

    def concatenate(self, arrays, axis: int = 0):
        return self.torch.cat(list(arrays), dim=axis)

    def stack(self, arrays, axis: int = 0):
        return self.torch.stack(list(arrays), dim=axis)

    def copy(self, x):
        return x.clone()

    def to_numpy(self, x):
        return x.detach().cpu().numpy().copy()

    def as_float(self, x):
        return x.to(self.torch.get_default_dtype()) if self.torch.is_tensor(x) else self.torch.as_tensor(x).float()

    def asarray(self, x: Any, like: Any):
        """``x`` (a number, list or numpy array) as a tensor on ``like``'s device: float64 values in
        ``like``'s float dtype, float32 ones in float32, integers and booleans as they are."""
        t = self.torch
        if t.is_tensor(x):
            return x.to(like.device)
        x = np.asarray(x)
        dtype = like.dtype if x.dtype == np.float64 else None
        return t.as_tensor(x, dtype=dtype, device=like.device)


#: The numpy namespace (what every numpy caller gets).
NUMPY = NumpyOps()
_TORCH: TorchOps | None = None


def is_tensor(x: Any) -> bool:
    """Whether ``x`` is a torch tensor (without importing torch)."""
    return type(x).__module__.startswith("torch")


#: Types that are never tensors: the engine's numpy arrays and scalars take the fast exit of
#: :func:`namespace` (it runs dozens of times per step, where a call's overhead counts).
_NUMPY_TYPES = (np.ndarray, np.float64, np.float32, np.bool_, float, int, bool)


def namespace(*arrays: Any) -> NumpyOps | TorchOps:
    """:class:`TorchOps` if any of ``arrays`` is a torch tensor, else :data:`NUMPY`."""
    global _TORCH
    for a in arrays:
        if type(a) in _NUMPY_TYPES:
            continue
        if is_tensor(a):
            if _TORCH is None:
                _TORCH = TorchOps()
            return _TORCH
    return NUMPY
