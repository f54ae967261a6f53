ann:
  batch_size: 256
  clip_range: 0.2
  ent_coef: 0.0
  gae_lambda: 0.95
  gamma: 0.98
  learning_rate: 0.0003
  max_grad_norm: 0.5
  n_epochs: 5
  n_steps: 1024
  policy_kwargs:
    hidden_sizes:
    - 256
    log_std_init: -0.5
curriculum:
  min_steps: 50000
  success_thresholds:
  - 0.6
  - 0.6
  window: 100
snn:
  batch_size: 256
  clip_range: 0.2
  ent_coef: 0.0
  gae_lambda: 0.95
  gamma: 0.98
  learning_rate: 0.0003
  max_grad_norm: 0.5
  n_epochs: 5
  n_steps: 1024
  policy_kwargs:
    hidden_sizes:
    - 256
    log_std_init: -0.5
    num_steps: 5
