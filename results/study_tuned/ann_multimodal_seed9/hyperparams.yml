snn:
  learning_rate: 0.0003
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  target_kl: 0.05
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    hidden_sizes:
    - 256
    num_steps: 1
    log_std_init: -0.5
ann:
  learning_rate: 0.0002763319232277246
  n_steps: 256
  batch_size: 256
  n_epochs: 4
  gamma: 0.97
  gae_lambda: 0.95
  clip_range: 0.2
  target_kl: null
  ent_coef: 3.2082238084733543e-07
  max_grad_norm: 0.5
  policy_kwargs:
    hidden_sizes:
    - 64
    log_std_init: -1.3593795011962748
curriculum:
  success_thresholds:
  - 0.6
  - 0.6
  window: 100
  min_steps: 30000
