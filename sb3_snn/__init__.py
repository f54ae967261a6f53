"""Spiking actor-critic policies for Stable-Baselines3.

Importing this package registers the policy aliases ``"SNNPolicy"`` and ``"ANNPolicy"``
with :class:`stable_baselines3.PPO` and :class:`stable_baselines3.A2C`, so that
``PPO("SNNPolicy", env)`` works; SB3's own aliases (``"MlpPolicy"`` ...) are kept.
"""

from __future__ import annotations

from stable_baselines3 import A2C, PPO
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

from sb3_snn.activity import ActivityRecorder, LayerActivity
from sb3_snn.energy import (
    FP32,
    INT8,
    EnergyBreakdown,
    EnergyCosts,
    EnergyEstimate,
    OpCounts,
    Precision,
    ann_breakdown,
    ann_energy,
    ann_estimate,
    ann_layer_ops,
    energy_saving,
    estimate_policy_energy,
    policy_breakdown,
    snn_breakdown,
    snn_energy,
    snn_estimate,
    snn_layer_ops,
)
from sb3_snn.neurons import LIF, NonSpikingLIF
from sb3_snn.policy import ANNPolicy, SNNPolicy

#: Aliases added to the on-policy algorithms.
POLICY_ALIASES = {"SNNPolicy": SNNPolicy, "ANNPolicy": ANNPolicy}


def register_policies(*algorithms: type[OnPolicyAlgorithm]) -> None:
    """
    Add :data:`POLICY_ALIASES` to the ``policy_aliases`` of ``algorithms`` (default: PPO and A2C).

    The class attribute is replaced by an extended copy, so SB3's own dictionary is not mutated.
    """
    for algorithm in algorithms or (PPO, A2C):
        algorithm.policy_aliases = {**algorithm.policy_aliases, **POLICY_ALIASES}


register_policies()

__all__ = [
    "ANNPolicy",
    "ActivityRecorder",
    "EnergyBreakdown",
    "EnergyCosts",
    "EnergyEstimate",
    "FP32",
    "INT8",
    "LIF",
    "LayerActivity",
    "NonSpikingLIF",
    "OpCounts",
    "POLICY_ALIASES",
    "Precision",
    "SNNPolicy",
    "ann_breakdown",
    "ann_energy",
    "ann_estimate",
    "ann_layer_ops",
    "energy_saving",
    "estimate_policy_energy",
    "policy_breakdown",
    "register_policies",
    "snn_breakdown",
    "snn_energy",
    "snn_estimate",
    "snn_layer_ops",
]
