snn:
  learning_rate: 2.7796258518939362e-05
  n_steps: 256
  batch_size: 512
  n_epochs: 7
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  target_kl: 0.05
  ent_coef: 3.0227321391357477e-06
  max_grad_norm: 0.5
  policy_kwargs:
    hidden_sizes:
    - 512
    num_steps: 1
    log_std_init: -0.9280302278012917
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
