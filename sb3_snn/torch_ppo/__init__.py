"""PPO whose rollouts stay on the device: ``SNNPolicy`` (or any SB3 actor-critic policy) trained on tensors.

Stable-Baselines3's rollout buffer holds numpy arrays, so a GPU-batched environment would copy
every step's observations to the host and back. :class:`TorchPPO` keeps the whole loop in torch on
one device: the environment's observations, the running normalisation of observations and rewards
(SB3's ``VecNormalize``, in torch), the rollout buffer, generalized advantage estimation, the
minibatch updates and the episode statistics. What leaves the device is once per rollout: the
logged figures and the finished episodes' success flags for the curriculum.

It is SB3's PPO, rewritten for tensors, not a new algorithm: the same hyperparameter names
(:class:`PPOConfig` takes the ``snn`` / ``ann`` blocks of ``spacearm_lab/hyperparams.yml`` as they are),
the same loss (clipped surrogate, unclipped value loss, entropy bonus, per-minibatch advantage
normalisation), the same ``target_kl`` early stop, the same bootstrap of time-limit truncations from
the final observation's value, and the same policy classes, so a trained network is an SB3 policy
(``TorchPPO.policy``) that ``sb3_snn.energy``, ``sb3_snn.activity`` and ``sb3_snn.export`` read as
they read one trained by SB3. Why not an existing torch PPO library: the ones that keep rollouts on
the GPU (rsl_rl, skrl, TorchRL) each bring their own actor-critic model classes, normalisers and
configuration systems; reusing SB3's policies and loss here keeps one definition of the spiking
network and of its training objective for both paths (``tests/test_torch_ppo.py`` checks that one
update on the same batch moves the policy exactly as SB3's ``PPO.train`` does).

The environment protocol (:class:`TorchVecEnv`) is Gymnasium's vector API on tensors with
same-step autoreset: ``reset(seed=) -> (obs, info)`` and ``step(actions) -> (obs, reward, terminated,
truncated, info)``, where ``info["final_obs"]`` holds each finished env's last observation and
``info[key]`` each flag (``is_success``, ``stage``, ...) of every env at this step (a finished env's
of its final step). :class:`TorchVectorAdapter` gives any Gymnasium vector env with same-step
autoreset that interface, on numpy arrays or on torch tensors (``gym_spacearm.vector.SpaceArmGraspVectorEnv``
with or without a ``device``; its tensors stay on the device): the one translation of Gymnasium's
info contract for this loop. :class:`TorchPPO` applies it to a Gymnasium vector env it is given.

The curriculum (:class:`sb3_snn.curriculum.CurriculumSchedule`, the protocol of
:mod:`sb3_snn.curriculum`: ``env.set_stage(k)``, ``is_success`` of the current stage) is checked
once per rollout, and the energy figures (:class:`sb3_snn.activity.ActivityRecorder` on the
rollout's forward passes) are logged per rollout as ``EnergyCallback`` logs them. Checkpoints
(:meth:`TorchPPO.save`, every ``checkpoint_every`` steps in :meth:`TorchPPO.learn`) hold the
policy, the optimizer, the normalisers, the curriculum and the step count, written atomically;
:meth:`TorchPPO.load` continues a run.

The pieces, as rsl_rl splits its PPO: :mod:`~sb3_snn.torch_ppo.env` (the environment protocol and
the adapter), :mod:`~sb3_snn.torch_ppo.normalization`, :mod:`~sb3_snn.torch_ppo.storage` (the
rollout and GAE), :mod:`~sb3_snn.torch_ppo.algorithm` (the hyperparameters and the update) and
:mod:`~sb3_snn.torch_ppo.runner` (:class:`TorchPPO`: the loop around them).
"""

from sb3_snn.torch_ppo.algorithm import PPOConfig, ppo_update
from sb3_snn.torch_ppo.env import TorchVecEnv, TorchVectorAdapter
from sb3_snn.torch_ppo.normalization import Normalizer, RunningNorm
from sb3_snn.torch_ppo.runner import POLICY_CLASSES, STATS_WINDOW, TorchPPO
from sb3_snn.torch_ppo.storage import RolloutStorage

__all__ = ["POLICY_CLASSES", "STATS_WINDOW", "Normalizer", "PPOConfig", "RolloutStorage", "RunningNorm", "TorchPPO",
           "TorchVecEnv", "TorchVectorAdapter", "ppo_update"]
