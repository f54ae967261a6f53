"""Leaky integrate-and-fire neurons with explicit state, in snnTorch's vocabulary.

:class:`LIF` is a spiking leaky integrate-and-fire neuron (snnTorch ``Leaky``):

.. code-block:: text

    reset[t] = H(mem[t-1] - threshold)                  # previous step's spike, detached
    mem[t]   = beta * mem[t-1] + input[t] - reset[t] * threshold       # "subtract"
    mem[t]   = beta * (1 - reset[t]) * mem[t-1] + input[t]             # "zero"
    spk[t]   = H(mem[t] - threshold)                    # surrogate gradient in backward

This is snnTorch's default convention (``reset_delay=True``): the reset applied
at step ``t`` is computed from the membrane of step ``t-1``, i.e. it is the
spike emitted at ``t-1``, and it is detached from the graph.  For ``"zero"``
snnTorch's code zeroes the *previous* membrane before decay and integration
(its docstring's formula differs; we follow the code).  ``mem[-1] = 0`` when no
state is given, so ``mem[0] = input[0]``.

:class:`NonSpikingLIF` ("N-LIF") is the same leaky integrator without threshold
or reset, whose membrane potential is the output: ``mem[t] = beta * mem[t-1] +
input[t]``, read out over the time steps by ``"last"``, ``"mean"`` or ``"max"``.

State is explicit (``spk, mem = lif(cur, mem)``); nothing is stored on the
module or shared across instances.  :meth:`LIF.forward_sequence` /
:meth:`LIF.spike_train` run a whole time loop in one fused
:class:`torch.autograd.Function` with a hand-written backward pass through time
that gives the same values and gradients as chaining :meth:`LIF.forward`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch as th
from torch import nn

from sb3_snn.surrogate import get_surrogate, heaviside

#: Default membrane decay per time step of the hidden LIF neurons and the N-LIF readout.
DEFAULT_BETA = 0.9
#: Default firing threshold.
DEFAULT_THRESHOLD = 1.0
#: Default surrogate gradient (see :data:`sb3_snn.surrogate.SURROGATES`).
DEFAULT_SPIKE_GRAD = "atan"
#: Allowed reset mechanisms of :class:`LIF`.
RESET_MECHANISMS = ("subtract", "zero")
#: Default reset mechanism.
DEFAULT_RESET_MECHANISM = "subtract"
#: Allowed readouts of :class:`NonSpikingLIF`.
READOUTS = ("last", "mean", "max")
#: Default readout of :class:`NonSpikingLIF`.
DEFAULT_READOUT = "last"

BetaLike = float | Sequence[float] | th.Tensor


def check_choice(name: str, value: object, allowed: Sequence[str]) -> str:
    """:raises ValueError: naming ``name`` and ``allowed`` when ``value`` is not in ``allowed``."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {list(allowed)}, got {value!r}")
    return value


def check_num_steps(num_steps: object, name: str = "num_steps") -> int:
    """:raises ValueError: unless ``num_steps`` is an integer >= 1."""
    if isinstance(num_steps, bool) or not isinstance(num_steps, int) or num_steps < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {num_steps!r}")
    return num_steps


def check_beta(beta: BetaLike, name: str = "beta") -> th.Tensor:
    """
    :param beta: membrane decay per time step, a scalar or a per-neuron sequence/tensor
    :return: ``beta`` as a float32 tensor (detached copy)
    :raises ValueError: unless every value lies in [0, 1]
    """
    tensor = th.as_tensor(beta, dtype=th.float32).detach().clone()
    if tensor.numel() == 0 or not bool(((tensor >= 0.0) & (tensor <= 1.0)).all()):
        raise ValueError(f"{name} must lie in [0, 1] (membrane decay per time step), got {beta!r}")
    return tensor


def check_threshold(threshold: BetaLike, name: str = "threshold") -> th.Tensor:
    """:raises ValueError: unless every value of ``threshold`` is finite and > 0."""
    tensor = th.as_tensor(threshold, dtype=th.float32).detach().clone()
    if tensor.numel() == 0 or not bool((th.isfinite(tensor) & (tensor > 0.0)).all()):
        raise ValueError(f"{name} must be finite and > 0, got {threshold!r}")
    return tensor


def _register(module: nn.Module, name: str, value: th.Tensor, learn: bool) -> None:
    if learn:
        setattr(module, name, nn.Parameter(value))
    else:
        module.register_buffer(name, value)


def _reduce_to(x: th.Tensor, shape: th.Size) -> th.Tensor:
    """Sum a broadcast gradient back to ``shape``."""
    return x.sum() if len(shape) == 0 else x.sum_to_size(shape)


def _lif_loop(
    cur: th.Tensor,
    beta: th.Tensor,
    thr: th.Tensor,
    mem0: th.Tensor | None,
    num_steps: int,
    constant: bool,
    zero_reset: bool,
    keep_v: bool,
) -> tuple[th.Tensor, th.Tensor | None]:
    """
    LIF time loop on ``v = mem - thr`` without recording a graph.

    Per step (``"subtract"``): ``v[t] = beta * v[t-1] + (cur - thr * (1 - beta)) - thr * s[t-1]``
    and ``s[t] = H(v[t])``: 4 elementwise kernels, all writing into preallocated memory.

    :param keep_v: keep the whole ``v`` sequence (needed for the backward pass); otherwise
        ``v`` is updated in place and ``None`` is returned for it
    :return: ``(s_seq, v_seq or None)``, shape ``(T, *state)``
    """
    state_shape = cur.shape if constant else cur.shape[1:]
    s_seq = cur.new_empty((num_steps, *state_shape))
    v_seq = cur.new_empty((num_steps, *state_shape)) if keep_v else None
    s = s_seq.unbind(0)
    v_out = v_seq.unbind(0) if keep_v else (None,) * num_steps
    # constant drive per step in v-coordinates (not needed by a single step from rest)
    if num_steps > 1 or mem0 is not None:
        drive = cur - thr if zero_reset else th.addcmul(cur, thr, beta - 1.0)  # cur - thr * (1 - beta)
        drives = (drive,) * num_steps if constant else drive.unbind(0)
    if mem0 is None:
        v = th.sub(cur if constant else cur[0], thr, out=v_out[0])
    else:
        s0 = heaviside(mem0 - thr)
        if zero_reset:
            v = th.addcmul(drives[0], th.addcmul(mem0, mem0, s0, value=-1.0), beta, out=v_out[0])
        else:
            v = th.addcmul(drives[0], mem0 - thr, beta, out=v_out[0])
            v.addcmul_(s0, thr, value=-1.0)
    th.sign(v, out=s[0]).relu_()
    for t in range(1, num_steps):
        out = v_out[t] if keep_v else v
        if zero_reset:
            m = v + thr
            m.addcmul_(m, s[t - 1], value=-1.0)  # (1 - s) * mem
            v = th.addcmul(drives[t], m, beta, out=out)
        else:
            v = th.addcmul(drives[t], v, beta, out=out)
            v.addcmul_(s[t - 1], thr, value=-1.0)
        th.sign(v, out=s[t]).relu_()
    return s_seq, v_seq


class _LIFSequence(th.autograd.Function):
    """
    Fused LIF time loop (:func:`_lif_loop`) with backpropagation through time written out by hand.

    With ``g[t] = dL/ds[t] * sg'(v[t]) + dL/dv[t]`` the recursion is
    ``dL/dmem[t] = g[t] + beta * (1 - z * s[t]) * dL/dmem[t+1]`` (``z = 1`` for the zero reset),
    because the reset is detached.  Returns ``(spk_seq, v_seq)``, both ``(T, *state)``.
    """

    @staticmethod
    def forward(  # type: ignore[override]
        ctx,
        cur: th.Tensor,
        beta: th.Tensor,
        thr: th.Tensor,
        mem0: th.Tensor | None,
        num_steps: int,
        constant: bool,
        surrogate: type,
        slope: float,
        zero_reset: bool,
    ) -> tuple[th.Tensor, th.Tensor]:
        ctx.set_materialize_grads(False)
        s, v = _lif_loop(cur, beta, thr, mem0, num_steps, constant, zero_reset, keep_v=True)
        ctx.save_for_backward(s, v, beta, thr, mem0)
        ctx.constant = constant
        ctx.surrogate = surrogate
        ctx.slope = slope
        ctx.zero_reset = zero_reset
        return s, v

    @staticmethod
    def backward(ctx, d_spk: th.Tensor | None, d_v: th.Tensor | None):  # type: ignore[override]
        s, v, beta, thr, mem0 = ctx.saved_tensors
        nones = (None,) * 5
        if d_spk is None and d_v is None:
            return (None, None, None, None) + nones
        g = _output_grad(ctx, d_spk, d_v, v)
        zero_reset = ctx.zero_reset
        need_cur, need_beta, need_thr, need_mem0 = ctx.needs_input_grad[:4]
        # threshold enters v = mem - thr directly (spike and output paths)
        d_thr = -_reduce_to(g, thr.shape) if need_thr else None

        if ctx.constant and not zero_reset and not (need_beta or need_thr or need_mem0):
            # only sum_t dL/dmem[t] = sum_t g[t] (1 + beta + ... + beta^t) is needed
            if not need_cur:
                return (None, None, None, None) + nones
            return (_constant_current_grad(g, beta), None, None, None) + nones
        d_mem = _through_time(g, s, beta, zero_reset)  # dL/dmem[t]

        d_cur = None
        if need_cur:
            d_cur = d_mem.sum(0) if ctx.constant else d_mem

        s0 = heaviside(mem0 - thr) if mem0 is not None else None
        d_beta = _beta_grad(d_mem, s, v, thr, beta, mem0, s0, zero_reset) if need_beta else None
        if need_thr and not zero_reset:
            d_thr = _subtract_reset_thr_grad(d_thr, d_mem, s, thr, mem0, s0)
        d_mem0 = None
        if mem0 is not None and need_mem0:
            carried = th.addcmul(d_mem[0], d_mem[0], s0, value=-1.0) if zero_reset else d_mem[0]
            d_mem0 = _reduce_to(carried * beta, mem0.shape)
        return (d_cur, d_beta, d_thr, d_mem0) + nones


def _output_grad(ctx, d_spk: th.Tensor | None, d_v: th.Tensor | None, v: th.Tensor) -> th.Tensor:
    """``g[t] = dL/ds[t] * sg'(v[t]) + dL/dv[t]``, ``(T, *state)`` (either incoming gradient may be absent)."""
    if d_spk is None:
        return d_v.clone()
    g = ctx.surrogate.scale_grad(d_spk, v, ctx.slope)
    if d_v is not None:
        g.add_(d_v)
    return g


def _constant_current_grad(g: th.Tensor, beta: th.Tensor) -> th.Tensor:
    """``dL/dcur`` of a constant current with the subtract reset: ``sum_t g[t] (1 + beta + ... + beta^t)``."""
    num_steps = g.shape[0]
    if num_steps == 1:
        return g[0]  # the one weight is beta^0 = 1: (g * 1).sum(0) is g[0], bit for bit
    powers = th.arange(num_steps, dtype=g.dtype, device=g.device).reshape(num_steps, *([1] * beta.dim()))
    weights = (beta**powers).cumsum(0)  # weights[t] = sum_{j <= t} beta^j
    weights = weights.reshape(num_steps, *([1] * (g.dim() - 1 - beta.dim())), *beta.shape)
    return (g * weights).sum(0)


def _through_time(g: th.Tensor, s: th.Tensor, beta: th.Tensor, zero_reset: bool) -> th.Tensor:
    """``dL/dmem[t] = g[t] + beta (1 - z s[t]) dL/dmem[t+1]``, in place in ``g``, which it returns."""
    gs = g.unbind(0)
    for t in range(g.shape[0] - 2, -1, -1):
        if zero_reset:
            carried = th.addcmul(gs[t + 1], gs[t + 1], s[t], value=-1.0)  # (1 - s[t]) * dmem[t+1]
            gs[t].addcmul_(carried, beta)
        else:
            gs[t].addcmul_(gs[t + 1], beta)
    return g


def _beta_grad(d_mem: th.Tensor, s: th.Tensor, v: th.Tensor, thr: th.Tensor, beta: th.Tensor,
               mem0: th.Tensor | None, s0: th.Tensor | None, zero_reset: bool) -> th.Tensor:
    """``dL/dbeta``: each step's decay multiplies the previous membrane (after its reset)."""
    if d_mem.shape[0] > 1:
        prev = v[:-1] + thr  # mem[t-1] for t >= 1
        if zero_reset:
            prev.addcmul_(prev, s[:-1], value=-1.0)
        d_beta = _reduce_to(d_mem[1:] * prev, beta.shape)
    else:
        d_beta = th.zeros_like(beta)
    if mem0 is not None:
        m0 = th.addcmul(mem0, mem0, s0, value=-1.0) if zero_reset else mem0
        d_beta = d_beta + _reduce_to(d_mem[0] * m0, beta.shape)
    return d_beta


def _subtract_reset_thr_grad(d_thr: th.Tensor, d_mem: th.Tensor, s: th.Tensor, thr: th.Tensor,
                             mem0: th.Tensor | None, s0: th.Tensor | None) -> th.Tensor:
    """``d_thr`` with the threshold's gradient through the subtract reset (``mem[t] -= thr * s[t-1]``) added."""
    if d_mem.shape[0] > 1:
        d_thr = d_thr - _reduce_to(d_mem[1:] * s[:-1], thr.shape)
    if mem0 is not None:
        d_thr = d_thr - _reduce_to(d_mem[0] * s0, thr.shape)
    return d_thr


class LIF(nn.Module):
    """
    Spiking leaky integrate-and-fire neuron layer (snnTorch ``Leaky`` semantics, see module doc).

    :param beta: membrane decay per time step in [0, 1]; a scalar or one value per neuron
    :param threshold: firing threshold (> 0, same units as the input current); scalar or per neuron
    :param spike_grad: surrogate gradient name, one of :data:`sb3_snn.surrogate.SURROGATES`
    :param slope: slope of the surrogate (``None``: the surrogate's default, 2.0 for
        ``"atan"``, 25.0 for ``"fast_sigmoid"``)
    :param reset_mechanism: ``"subtract"`` (subtract ``threshold`` after a spike) or
        ``"zero"`` (zero the membrane after a spike)
    :param learn_beta: make ``beta`` a trainable ``nn.Parameter`` (clamped to [0, 1] in use)
    :param learn_threshold: make ``threshold`` a trainable ``nn.Parameter``
    """

    def __init__(
        self,
        beta: BetaLike = DEFAULT_BETA,
        threshold: BetaLike = DEFAULT_THRESHOLD,
        spike_grad: str = DEFAULT_SPIKE_GRAD,
        slope: float | None = None,
        reset_mechanism: str = DEFAULT_RESET_MECHANISM,
        learn_beta: bool = False,
        learn_threshold: bool = False,
    ):
        super().__init__()
        self.surrogate = get_surrogate(spike_grad)
        self.spike_grad = spike_grad
        slope = self.surrogate.default_slope if slope is None else slope
        if isinstance(slope, bool) or not isinstance(slope, (int, float)) or not slope > 0:
            raise ValueError(f"slope must be a number > 0, got {slope!r}")
        self.slope = float(slope)
        self.reset_mechanism = check_choice("reset_mechanism", reset_mechanism, RESET_MECHANISMS)
        self.learn_beta = bool(learn_beta)
        self.learn_threshold = bool(learn_threshold)
        _register(self, "beta", check_beta(beta), self.learn_beta)
        _register(self, "threshold", check_threshold(threshold), self.learn_threshold)

    def effective_beta(self) -> th.Tensor:
        """``beta`` as used in the dynamics (a learnable beta is clamped to [0, 1])."""
        return self.beta.clamp(0.0, 1.0) if self.learn_beta else self.beta

    def forward(self, input_: th.Tensor, mem: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        """
        One time step.

        :param input_: input current, shape ``(..., N)``
        :param mem: membrane potential of the previous step (``None``: at rest, zeros)
        :return: ``(spk, mem)``, spikes in {0, 1} and the new membrane potential, both ``input_``'s shape
        """
        beta = self.effective_beta().to(input_.dtype)
        thr = self.threshold.to(input_.dtype)
        if mem is None:
            mem = th.zeros_like(input_)
        reset = heaviside(mem.detach() - thr.detach())
        if self.reset_mechanism == "subtract":
            mem = beta * mem + input_ - reset * thr
        else:
            mem = beta * (1.0 - reset) * mem + input_
        spk = self.surrogate.apply(mem - thr, self.slope)
        return spk, mem

    def _run(
        self, cur: th.Tensor, num_steps: int | None, mem: th.Tensor | None, keep_v: bool = True
    ) -> tuple[th.Tensor, th.Tensor | None]:
        if num_steps is None:
            if cur.dim() < 1:
                raise ValueError("cur must have a leading time dimension when num_steps is None")
            steps, constant = cur.shape[0], False
        else:
            steps, constant = check_num_steps(num_steps), True
        beta, thr = self.effective_beta(), self.threshold
        if beta.dtype != cur.dtype:
            beta = beta.to(cur.dtype)
        if thr.dtype != cur.dtype:
            thr = thr.to(cur.dtype)
        zero_reset = self.reset_mechanism == "zero"
        if not keep_v and not (
            th.is_grad_enabled()
            and (cur.requires_grad or beta.requires_grad or thr.requires_grad or (mem is not None and mem.requires_grad))
        ):
            return _lif_loop(cur, beta, thr, mem, steps, constant, zero_reset, keep_v=False)
        return _LIFSequence.apply(cur, beta, thr, mem, steps, constant, self.surrogate, self.slope, zero_reset)

    def forward_sequence(
        self, cur: th.Tensor, num_steps: int | None = None, mem: th.Tensor | None = None
    ) -> tuple[th.Tensor, th.Tensor]:
        """
        Run the whole time loop (fused; same values and gradients as chaining :meth:`forward`).

        :param cur: input current; with ``num_steps=None`` a sequence of shape ``(T, ..., N)``,
            otherwise a constant current of shape ``(..., N)`` applied at each of ``num_steps`` steps
        :param num_steps: number of time steps for a constant current
        :param mem: initial membrane potential, shape ``(..., N)`` (``None``: zeros)
        :return: ``(spk_seq, mem_seq)``, both of shape ``(T, ..., N)``
        """
        spk, v = self._run(cur, num_steps, mem)
        return spk, v + self.threshold.to(cur.dtype)

    def spike_train(self, cur: th.Tensor, num_steps: int | None = None, mem: th.Tensor | None = None) -> th.Tensor:
        """Like :meth:`forward_sequence` but returns only the spikes ``(T, ..., N)`` (saves one kernel)."""
        return self._run(cur, num_steps, mem, keep_v=False)[0]

    def extra_repr(self) -> str:
        return (
            f"spike_grad={self.spike_grad!r}, slope={self.slope}, reset_mechanism={self.reset_mechanism!r}, "
            f"learn_beta={self.learn_beta}, learn_threshold={self.learn_threshold}"
        )


class NonSpikingLIF(nn.Module):
    """
    Non-spiking leaky integrator ("N-LIF"): ``mem[t] = beta * mem[t-1] + input[t]``; the membrane is the output.

    :param beta: membrane decay per time step in [0, 1]; scalar or per neuron
    :param learn_beta: make ``beta`` a trainable ``nn.Parameter`` (clamped to [0, 1] in use)
    :param readout: how a membrane sequence is reduced over time: ``"last"`` (``mem[T-1]``),
        ``"mean"`` (average over the T steps) or ``"max"`` (maximum over the T steps)
    """

    def __init__(self, beta: BetaLike = DEFAULT_BETA, learn_beta: bool = False, readout: str = DEFAULT_READOUT):
        super().__init__()
        self.readout = check_choice("readout", readout, READOUTS)
        self.learn_beta = bool(learn_beta)
        _register(self, "beta", check_beta(beta), self.learn_beta)
        # (key, decay matrix) of the last fixed beta; not state, not saved
        self._decay_cache: tuple[tuple[Any, ...], tuple[th.Tensor, th.Tensor, th.Tensor]] | None = None

    def effective_beta(self) -> th.Tensor:
        """``beta`` as used in the dynamics (a learnable beta is clamped to [0, 1])."""
        return self.beta.clamp(0.0, 1.0) if self.learn_beta else self.beta

    def forward(self, input_: th.Tensor, mem: th.Tensor | None = None) -> th.Tensor:
        """
        One time step.

        :param input_: input current, shape ``(..., N)``
        :param mem: previous membrane potential (``None``: zeros)
        :return: the new membrane potential
        """
        if mem is None:
            return input_ + 0.0
        return th.addcmul(input_, mem, self.effective_beta().to(input_.dtype))

    def integrate(self, cur_seq: th.Tensor, mem: th.Tensor | None = None) -> th.Tensor:
        """
        Membrane sequence for an input current sequence (same values as chaining :meth:`forward`).

        With a scalar ``beta`` this is one matrix product with the decay matrix
        ``D[t, k] = beta ** (t - k)`` for ``k <= t`` (0 otherwise): ``mem = D @ cur``.

        :param cur_seq: input current sequence, shape ``(T, ..., N)``
        :param mem: initial membrane potential ``(..., N)`` (``None``: zeros)
        :return: membrane sequence ``(T, ..., N)``
        """
        beta = self.effective_beta().to(cur_seq.dtype)
        num_steps = cur_seq.shape[0]
        if beta.dim() > 0 and beta.numel() > 1:
            m = cur_seq[0] if mem is None else th.addcmul(cur_seq[0], mem, beta)
            mems = [m]
            for t in range(1, num_steps):
                m = th.addcmul(cur_seq[t], m, beta)
                mems.append(m)
            return th.stack(mems)
        decay = self.decay_matrix(num_steps, cur_seq.dtype)
        mem_seq = (decay @ cur_seq.reshape(num_steps, -1)).reshape(cur_seq.shape)
        if mem is not None:
            powers = th.arange(1, num_steps + 1, device=cur_seq.device, dtype=cur_seq.dtype)
            carry = (beta.reshape(()) ** powers).reshape(num_steps, *([1] * mem.dim()))
            mem_seq = mem_seq + carry * mem
        return mem_seq

    def decay_matrix(self, num_steps: int, dtype: th.dtype = th.float32) -> th.Tensor:
        """
        ``D[t, k] = beta ** (t - k)`` for ``k <= t``, else 0, shape ``(T, T)`` (scalar ``beta`` only).

        Differentiable for a learnable ``beta``; otherwise cached until ``beta`` changes.
        """
        return self._decay_terms(num_steps, dtype)[0]

    def readout_weights(self, num_steps: int, dtype: th.dtype = th.float32) -> tuple[th.Tensor, th.Tensor] | None:
        """
        Time weights ``w`` with ``read(integrate(cur)) == sum_t w[t] cur[t]`` and their sum, or ``None``.

        Exists for the linear readouts ("last": the last row of :meth:`decay_matrix`; "mean": its
        column means) with a scalar ``beta``; ``None`` for "max" or a per-neuron ``beta``.
        """
        if self.readout == "max" or self.beta.numel() > 1:
            return None
        _, weights, total = self._decay_terms(num_steps, dtype)
        return weights, total

    def _decay_terms(self, num_steps: int, dtype: th.dtype) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        raw = self.beta
        key = (num_steps, dtype, raw._version, raw.data_ptr())
        cache = self._decay_cache
        if cache is not None and cache[0] == key and not self.learn_beta:
            return cache[1]
        beta = self.effective_beta().to(dtype).reshape(())
        steps = th.arange(num_steps, device=beta.device, dtype=dtype)
        lag = steps[:, None] - steps[None, :]
        decay = th.where(lag >= 0, beta ** lag.clamp(min=0.0), th.zeros((), dtype=dtype, device=beta.device))
        weights = decay[-1] if self.readout == "last" else decay.mean(0)
        terms = (decay, weights, weights.sum())
        if not self.learn_beta:
            self._decay_cache = (key, terms)
        return terms

    def read(self, mem_seq: th.Tensor) -> th.Tensor:
        """Reduce a membrane sequence ``(T, ..., N)`` over time by :attr:`readout` to ``(..., N)``."""
        if self.readout == "last":
            return mem_seq[-1]
        if self.readout == "mean":
            return mem_seq.mean(0)
        return mem_seq.amax(0)

    def forward_sequence(self, cur_seq: th.Tensor, mem: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        """:return: ``(readout, mem_seq)`` for an input current sequence ``(T, ..., N)``."""
        mem_seq = self.integrate(cur_seq, mem)
        return self.read(mem_seq), mem_seq

    def constant_input_gain(self, num_steps: int) -> float:
        """Readout value for a unit constant input over ``num_steps`` steps from rest (e.g. ``sum_k beta^k`` for "last")."""
        beta = float(self.effective_beta().detach().mean())
        mem, seq = 0.0, []
        for _ in range(check_num_steps(num_steps)):
            mem = beta * mem + 1.0
            seq.append(mem)
        return float(self.read(th.tensor(seq, dtype=th.float64)))

    def extra_repr(self) -> str:
        return f"readout={self.readout!r}, learn_beta={self.learn_beta}"


def lif_rate(
    current: th.Tensor,
    num_steps: int,
    beta: float = DEFAULT_BETA,
    threshold: float = DEFAULT_THRESHOLD,
    reset_mechanism: str = DEFAULT_RESET_MECHANISM,
) -> th.Tensor:
    """
    Firing rate (spikes per time step, in [0, 1]) of a LIF neuron driven from rest by a constant current.

    :param current: constant input currents, any shape
    :param num_steps: number of time steps T
    :return: tensor of ``current``'s shape
    """
    neuron = LIF(beta=beta, threshold=threshold, reset_mechanism=reset_mechanism)
    with th.no_grad():
        return neuron.spike_train(current, num_steps).mean(0)
