"""The engine's array functions, for numpy arrays and torch tensors alike: ``xp = namespace(array)``.

The reward, tactile, measurement and control functions take arrays with a leading batch shape and
call ``xp.<function>`` where they used ``np.<function>``. :data:`NUMPY`'s entries *are* the numpy
functions (so the numpy engine computes the same bits it always did); :class:`TorchOps` gives their
torch equivalents, on the tensors' own device, so the same code runs on GPU tensors (MuJoCo Warp's
state through ``wp.to_torch``) without a copy to the host. Torch is imported only when a tensor
is seen: ``gym_spacearm`` itself needs numpy only.

Only what the engine uses is here; each function keeps numpy's name and argument order.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class NumpyOps:
    """The numpy functions the engine calls, under their own names."""

    name = "numpy"
    maximum = staticmethod(np.maximum)
    minimum = staticmethod(np.minimum)
    sqrt = staticmethod(np.sqrt)
    exp = staticmethod(np.exp)
    tanh = staticmethod(np.tanh)
    abs = staticmethod(np.abs)
    hypot = staticmethod(np.hypot)
    sin = staticmethod(np.sin)
    arccos = staticmethod(np.arccos)
    isnan = staticmethod(np.isnan)
    isfinite = staticmethod(np.isfinite)
    where = staticmethod(np.where)
    concatenate = staticmethod(np.concatenate)
    expand_dims = staticmethod(np.expand_dims)
    swapaxes = staticmethod(np.swapaxes)
    cumsum = staticmethod(np.cumsum)
    solve = staticmethod(np.linalg.solve)
    copy = staticmethod(np.copy)
    zeros_like = staticmethod(np.zeros_like)
    # ``np.amax`` / ``np.amin`` are these reductions behind a Python wrapper (the same values)
    amax = staticmethod(np.maximum.reduce)
    amin = staticmethod(np.minimum.reduce)
    ascontiguousarray = staticmethod(np.ascontiguousarray)
    errstate = staticmethod(np.errstate)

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

    _eyes: dict[int, np.ndarray] = {}

    @classmethod
    def eye(cls, n: int, like: Any) -> np.ndarray:
        """The ``(n, n)`` identity (one read-only array per ``n``, made once)."""
        eye = cls._eyes.get(n)
        if eye is None:
            eye = cls._eyes[n] = np.eye(n)
            eye.flags.writeable = False
        return eye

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
        # torch's own functions where they take numpy's arguments
        self.sqrt, self.exp, self.tanh, self.abs, self.sin = torch.sqrt, torch.exp, torch.tanh, torch.abs, torch.sin
        self.arccos, self.isnan, self.isfinite, self.solve = torch.arccos, torch.isnan, torch.isfinite, torch.linalg.solve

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

    def hypot(self, a, b):
        return self.torch.hypot(*self._pair(a, b))

    def where(self, condition, a, b):
        t = self.torch
        if t.is_tensor(a) or t.is_tensor(b):
            a, b = self._pair(a, b)
        return t.where(condition, a, b)

    def concatenate(self, arrays, axis: int = 0):
        return self.torch.cat(list(arrays), dim=axis)

    def stack(self, arrays, axis: int = 0):
        return self.torch.stack(list(arrays), dim=axis)

    def expand_dims(self, x, axis: int):
        return x.unsqueeze(axis)

    def swapaxes(self, x, a: int, b: int):
        return x.transpose(a, b)

    def cumsum(self, x, axis: int):
        return self.torch.cumsum(x, dim=axis)

    def copy(self, x):
        return x.clone()

    def zeros_like(self, x):
        return self.torch.zeros_like(x)

    def amax(self, x, axis: int):
        return self.torch.amax(x, dim=axis)

    def amin(self, x, axis: int):
        return self.torch.amin(x, dim=axis)

    def ascontiguousarray(self, x):
        return x.contiguous()

    def errstate(self, **kwargs):
        """No-op (torch does not warn on NaN or overflow)."""
        import contextlib

        return contextlib.nullcontext()

    def to_numpy(self, x):
        return x.detach().cpu().numpy().copy()

    def as_float(self, x):
        return x.to(self.torch.get_default_dtype()) if self.torch.is_tensor(x) else self.torch.as_tensor(x).float()

    def eye(self, n: int, like: Any):
        return self.torch.eye(n, dtype=like.dtype, device=like.device)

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
