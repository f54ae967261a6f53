"""Send-on-delta coding of a policy's observation across control steps (event-driven input).

A network's first layer computes ``W x + b`` on every inference although most of an observation
barely moves from one control step to the next (the cube's kind and variant, the tactile channels
off contact, a slow drift). Delta coding keeps, per environment, the value ``x_hat`` last *sent*
to the layer and, on each inference, sends only the inputs that moved by more than ``threshold``
since (``|x - x_hat| > threshold``, then ``x_hat = x`` for those). The layer keeps its sum
``W x_hat + b`` and adds ``W[:, i] (x_i - x_hat_i)`` for each sent input ``i``: a multiply-accumulate
per sent input and target instead of one per input (the charges: :data:`sb3_snn.energy.INPUT_CODINGS`).

The network then sees ``x_hat``, within ``threshold`` of ``x`` in every entry (in the units of the
observation it is given: standard deviations for a ``VecNormalize``-d one); ``threshold=0`` sends
every input that changed at all and the network sees ``x`` exactly. The idea is the delta network
of Neil et al. (ICML 2017, "Delta Networks for Optimized Recurrent Network Computation") and the
sigma-delta coding of O'Connor and Welling (arXiv 1611.02024), which Loihi 2's graded spikes
implement; it needs no retraining and applies to a spiking network and its ANN twin alike.

:class:`DeltaEncoder` codes a batch of observations ``(n_envs, N0)``, one row per environment, and
counts what it sent; :meth:`DeltaEncoder.wrap` turns a ``predict(obs)`` function into its delta-coded
twin for :func:`spacearm_lab.evaluation.evaluate_success` or any SB3 ``VecEnv`` loop.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable

import numpy as np


class DeltaEncoder:
    """
    Send-on-delta coding of observation batches ``(n_envs, N0)``, one held value per env and input.

    The first call sends every input (nothing is held yet); after it an input is sent when it moved
    by more than ``threshold`` from the value last sent. Environments keep their rows across
    episode boundaries: a reset observation is coded like any other (whatever it does not send is
    within ``threshold`` of the truth, as always).

    :param threshold: the largest difference ``|x - x_hat|`` left unsent, in the observation's units
        (>= 0; 0 sends every change)
    """

    def __init__(self, threshold: float):
        if (isinstance(threshold, bool) or not isinstance(threshold, numbers.Real)
                or not (math.isfinite(threshold) and threshold >= 0)):
            raise ValueError(f"threshold must be a finite number >= 0 (observation units), got {threshold!r}")
        self.threshold = float(threshold)
        self.held: np.ndarray | None = None
        #: inputs sent and inputs seen so far (over every env and call)
        self.sent = 0
        self.seen = 0

    def reset(self) -> None:
        """Forget the held values and the counts."""
        self.held, self.sent, self.seen = None, 0, 0

    @property
    def sent_rate(self) -> float:
        """The fraction of inputs sent per inference so far (NaN before the first call)."""
        return self.sent / self.seen if self.seen else float("nan")

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """
        :param obs: observations ``(n_envs, N0)`` (or ``(N0,)`` for one env), finite
        :return: ``x_hat`` of the same shape: the values the network receives
        """
        dtype = np.asarray(obs).dtype
        x = np.asarray(obs, dtype=np.float64)
        flat = x.reshape(1, -1) if x.ndim == 1 else x.reshape(x.shape[0], -1)
        if not np.isfinite(flat).all():
            raise ValueError("obs must be finite: a NaN or inf cannot be delta-coded")
        if self.held is None or self.held.shape != flat.shape:
            if self.held is not None:
                raise ValueError(f"obs must keep its shape {self.held.shape} between calls, got {flat.shape}")
            self.held = flat.copy()
            send = np.ones(flat.shape, dtype=bool)
        else:
            send = np.abs(flat - self.held) > self.threshold
            self.held[send] = flat[send]
        self.sent += int(send.sum())
        self.seen += send.size
        return self.held.reshape(x.shape).astype(dtype, copy=True)

    def wrap(self, predict: Callable[[np.ndarray], np.ndarray]) -> Callable[[np.ndarray], np.ndarray]:
        """``predict`` fed with the delta-coded observation: ``lambda obs: predict(self(obs))``."""
        return lambda obs: predict(self(obs))
