"""Surrogate spike gradients.

The forward pass of every surrogate is the Heaviside step ``spk = H(x)``, with
``H(x) = 1`` for ``x > 0`` and ``0`` otherwise (snnTorch's convention: a
membrane exactly at threshold does not spike).  The backward pass replaces the
Dirac delta ``dH/dx`` by a smooth function of ``x = mem - threshold``:

* ``"atan"``: ``(slope / 2) / (1 + (pi / 2 * slope * x) ** 2)``, the derivative
  of ``arctan(pi / 2 * slope * x) / pi + 1 / 2`` (snnTorch ``surrogate.atan``,
  whose ``alpha`` is our ``slope``; default 2.0, peak gradient 1).
* ``"fast_sigmoid"``: ``1 / (slope * |x| + 1) ** 2`` (snnTorch
  ``surrogate.fast_sigmoid``, default slope 25, peak gradient 1).

Each surrogate is a :class:`torch.autograd.Function` (``ATan.apply(x, slope)``).
It also exposes its derivative as ``derivative(x, slope)`` (the reference formula)
and ``scale_grad(grad, x, slope) = grad * derivative(x, slope)`` in as few kernels
as possible, which the fused LIF time loop in :mod:`sb3_snn.neurons` uses for its
hand-written backward pass.
"""

from __future__ import annotations

import math

import torch as th

#: Default slope of the arctan surrogate (snnTorch's ``alpha``).
DEFAULT_ATAN_SLOPE = 2.0
#: Default slope of the fast-sigmoid surrogate (snnTorch's ``slope``).
DEFAULT_FAST_SIGMOID_SLOPE = 25.0


def heaviside(x: th.Tensor) -> th.Tensor:
    """
    Heaviside step ``1.0 where x > 0 else 0.0`` in the dtype of ``x``.

    Computed as ``relu(sign(x))``, which equals
    ``(x > 0).to(x.dtype)`` for every non-NaN input but avoids the bool
    intermediate; on the CPUs this package was tuned on, a comparison plus a
    bool-to-float cast costs about 10x an addition.  (NaN maps to NaN.)

    :param x: any tensor, e.g. ``mem - threshold``
    :return: tensor of the same shape and dtype with values in {0, 1}
    """
    return th.sign(x).relu_()


class ATan(th.autograd.Function):
    """Heaviside forward, arctan surrogate backward: ``ATan.apply(x, slope)``."""

    default_slope = DEFAULT_ATAN_SLOPE

    @staticmethod
    def forward(ctx, x: th.Tensor, slope: float) -> th.Tensor:  # type: ignore[override]
        ctx.save_for_backward(x)
        ctx.slope = slope
        return heaviside(x)

    @staticmethod
    def backward(ctx, grad_output: th.Tensor) -> tuple[th.Tensor, None]:  # type: ignore[override]
        (x,) = ctx.saved_tensors
        return ATan.scale_grad(grad_output, x, ctx.slope), None

    @staticmethod
    def derivative(x: th.Tensor, slope: float) -> th.Tensor:
        """Surrogate ``dH/dx = (slope / 2) / (1 + (pi / 2 * slope * x) ** 2)``."""
        return (slope / 2.0) / (1.0 + (math.pi / 2.0 * slope * x) ** 2)

    @staticmethod
    def scale_grad(grad: th.Tensor, x: th.Tensor, slope: float) -> th.Tensor:
        """``grad * derivative(x, slope)`` in two kernels: ``grad / (c0 + c1 * x**2)``."""
        c0 = 2.0 / slope
        c1 = c0 * (math.pi / 2.0 * slope) ** 2
        return grad / th.addcmul(th.full((), c0, dtype=x.dtype, device=x.device), x, x, value=c1)


class FastSigmoid(th.autograd.Function):
    """Heaviside forward, fast-sigmoid surrogate backward: ``FastSigmoid.apply(x, slope)``."""

    default_slope = DEFAULT_FAST_SIGMOID_SLOPE

    @staticmethod
    def forward(ctx, x: th.Tensor, slope: float) -> th.Tensor:  # type: ignore[override]
        ctx.save_for_backward(x)
        ctx.slope = slope
        return heaviside(x)

    @staticmethod
    def backward(ctx, grad_output: th.Tensor) -> tuple[th.Tensor, None]:  # type: ignore[override]
        (x,) = ctx.saved_tensors
        return FastSigmoid.scale_grad(grad_output, x, ctx.slope), None

    @staticmethod
    def derivative(x: th.Tensor, slope: float) -> th.Tensor:
        """Surrogate ``dH/dx = 1 / (slope * |x| + 1) ** 2``."""
        return 1.0 / (slope * x.abs() + 1.0) ** 2

    @staticmethod
    def scale_grad(grad: th.Tensor, x: th.Tensor, slope: float) -> th.Tensor:
        """``grad * derivative(x, slope)``."""
        return grad / x.abs().mul_(slope).add_(1.0).square_()


#: Surrogate gradients by name (the ``spike_grad`` argument of :class:`sb3_snn.neurons.LIF`).
SURROGATES: dict[str, type[ATan] | type[FastSigmoid]] = {
    "atan": ATan,
    "fast_sigmoid": FastSigmoid,
}


def get_surrogate(name: str) -> type[ATan] | type[FastSigmoid]:
    """
    Look up a surrogate gradient by name.

    :param name: one of ``SURROGATES`` (``"atan"``, ``"fast_sigmoid"``)
    :return: the :class:`torch.autograd.Function` subclass
    :raises ValueError: for an unknown name, listing the allowed values
    """
    try:
        return SURROGATES[name]
    except (KeyError, TypeError):
        raise ValueError(f"spike_grad must be one of {sorted(SURROGATES)}, got {name!r}") from None
