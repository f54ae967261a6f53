snn:
  learning_rate: 0.0006105486887627987
  n_steps: 256
  batch_size: 512
  n_epochs: 6
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  target_kl: 0.02
  ent_coef: 1.1641385583482319e-05
  max_grad_norm: 0.5
  policy_kwargs:
    hidden_sizes:
    - 128
    num_steps: 3
    log_std_init: -0.3093308619834314
ann:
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
    log_std_init: -0.5
curriculum:
  success_thresholds:
  - 0.6
  - 0.6
  window: 100
  min_steps: 30000
