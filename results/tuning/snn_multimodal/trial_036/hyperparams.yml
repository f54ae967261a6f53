snn:
  learning_rate: 9.276056414097116e-05
  n_steps: 256
  batch_size: 256
  n_epochs: 8
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  target_kl: 0.02
  ent_coef: 0.0007452977698491386
  max_grad_norm: 0.5
  policy_kwargs:
    hidden_sizes:
    - 128
    num_steps: 3
    log_std_init: -0.45415633234299774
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
