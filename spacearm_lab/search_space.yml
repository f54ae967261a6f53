# The hyperparameter search of every model (examples/tune.py), declared before any trial ran.
#
# One Optuna study per model (snn/ann x multimodal/unimodal), each with the same number of trials,
# the same sampler and pruner and the same search space, except the architecture's own knobs
# (`policies:` names the networks a parameter applies to). A trial trains one run of
# `spacearm_lab.train` with the main recipe (spacearm_lab/hyperparams.yml) and the trial's values
# in place of the recipe's.
#
# Each parameter: `type` float | int | categorical; `low`/`high` (and `log: true` for a log-uniform
# draw) or `choices`; `targets`: where the value goes, each one of
#   ppo.<key>             the PPO block of the trial's network (SB3 PPO's keyword argument)
#   policy_kwargs.<key>   that block's policy_kwargs (`as_list: true` puts the value in a
#                         one-element list: hidden_sizes of one hidden layer)
#   train.<field>         a field of spacearm_lab.train.TrainArgs
# A categorical choice `null` means "off" (target_kl: no early stop of PPO's epochs).
parameters:
  learning_rate: {type: float, low: 1.0e-5, high: 1.0e-3, log: true, targets: [ppo.learning_rate]}
  target_kl: {type: categorical, choices: [0.01, 0.02, 0.05, 0.1, 0.2, null], targets: [ppo.target_kl]}
  n_epochs: {type: int, low: 3, high: 10, targets: [ppo.n_epochs]}
  batch_size: {type: categorical, choices: [64, 128, 256, 512], targets: [ppo.batch_size]}
  gamma: {type: categorical, choices: [0.95, 0.97, 0.98, 0.99, 0.995], targets: [ppo.gamma]}
  ent_coef: {type: float, low: 1.0e-7, high: 1.0e-2, log: true, targets: [ppo.ent_coef]}
  # The exploration noise's log-std: the policy's at initialisation and, after the warm start,
  # the one the behaviour-cloned policy explores with (train.py's --demo-log-std).
  log_std: {type: float, low: -2.5, high: 0.0, targets: [policy_kwargs.log_std_init, train.demo_log_std]}
  demo_weight: {type: float, low: 0.0, high: 2.0, targets: [train.demo_weight]}
  demo_half_life: {type: int, low: 100000, high: 10000000, log: true, targets: [train.demo_half_life]}
  # The architecture's own knobs.
  hidden_width: {type: categorical, choices: [64, 128, 256, 512], targets: [policy_kwargs.hidden_sizes], as_list: true}
  num_steps: {type: int, low: 1, high: 5, targets: [policy_kwargs.num_steps], policies: [snn]}

# The sampler: TPE (Bergstra et al. 2011) after `n_startup_trials` random trials, seeded.
sampler: {type: tpe, n_startup_trials: 10, seed: 0}

# Pruning on the success curve of evaluations during training: every `prune_eval_every` env steps
# (sweep block) a trial evaluates its current policy as the objective does (deterministic actions,
# the full task) on `prune_eval_episodes` episodes, the same unseen ones each time, and reports the
# lift rate; it stops when that rate is below the median of the earlier trials at the same step
# (Optuna's MedianPruner; RL Baselines3 Zoo's tuner also prunes on deterministic evaluations),
# once `n_startup_trials` trials have finished and after `n_warmup_steps` env steps. Not the
# training-time rate: with the exploration noise a trial draws, the training episodes can miss
# what the deterministic policy does (a trial whose final evaluation lifted 90 % lifted about 1 %
# of its training episodes at log-std -0.55). Other types: `threshold` (Optuna's ThresholdPruner:
# stop a trial below `lower`) and `none`.
pruner: {type: median, n_startup_trials: 5, n_warmup_steps: 100000, interval_steps: 1}

# The protocol, fixed before the runs.
sweep:
  trials: 40             # finished trials (completed or pruned) per model
  budget: 500000         # env steps per trial
  eval_episodes: 100     # the objective's episodes
  # Training seeds of trial k: seed_base + k (the study's seeds lie below seed_base, so tuning never
  # trains on, or evaluates on, a study run's seed; their evaluation seeds differ as well).
  seed_base: 1000
  # The evaluations during training the pruner reads: every 100k env steps (5 in a trial, the last
  # at its end), 24 episodes each (3 per env of 8; about 5 % of a trial's time).
  prune_eval_every: 100000
  prune_eval_episodes: 24
  # The objective a trial is ranked by: its final deterministic evaluation's lift rate over
  # `eval_episodes` episodes of the training distribution (train.py's final evaluation, on seeds
  # training never saw). The selection rule: the finished trial with the highest objective, ties to
  # the earlier trial; the `top` best of each model are kept for the study's sensitivity check.
  top: 3
