# PPO hyperparameters for SpaceArmGrasp-v1, one block per policy. The same block serves both
# observation modes. `train.py` passes these to stable_baselines3.PPO; `policy_kwargs` go to the
# policy class. Values are per env step unless said otherwise.
snn:
  learning_rate: 3.0e-4
  n_steps: 32            # per env: 64 envs x 32 = 2,048 transitions per rollout, as 8 x 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.98            # a horizon of ~50 steps (1 s) in 400-step episodes
  gae_lambda: 0.95
  clip_range: 0.2
  # PPO stops an update's epochs once the approx. KL to the rollout policy passes 1.5 x this. The
  # SNN's updates ran at approx_kl 0.2-0.8 without it, and a seed that had lifted in 97 % of its
  # episodes at 600k steps fell to 37 % by 1M; with 0.05 both seeds tried end at 94 % and 99 %
  # (docs/results.md). Why the SNN's steps move it further (its shared spiking encoder), and what
  # this costs it (0.66x the ANN's epochs per rollout): docs/policy.md, benchmarks/ppo_kl.py.
  target_kl: 0.05
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    hidden_sizes: [256]  # N1 = 256 LIF neurons, as in the paper
    # SNN time steps per inference (the paper leaves T unset). T = 1 lifted 96-97 % at the end of
    # training against 74-94 % at T = 5 (three seeds each), held up better off the training
    # conditions, and costs a fifth of T = 5's neuron updates (docs/results.md, docs/energy.md).
    num_steps: 1
    log_std_init: -0.5
ann:
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  target_kl: 0.05        # the twin's hyperparameters are the SNN's
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    hidden_sizes: [256]  # the SNN's twin: same sizes, ReLU
    log_std_init: -0.5
curriculum:
  success_thresholds: [0.6, 0.6]   # rolling success rate to leave stage 1 (approach), stage 2 (grasp); 0.8 plateaued at 0.69 in stage 1 (docs/results.md)
  window: 100                      # finished episodes in the rolling window
  min_steps: 30000                 # env steps at least spent in a stage: a floor; the success rate is what ends a stage
