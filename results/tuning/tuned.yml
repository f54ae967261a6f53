snn_multimodal:
  trial: 0
  objective: 0.9
  values: &id001
    learning_rate: 0.00012520653814999459
    target_kl: 0.01
    n_epochs: 10
    batch_size: 64
    gamma: 0.97
    ent_coef: 0.0014557916623227794
    log_std: -0.5546081226253738
    demo_weight: 1.7400242964936383
    demo_half_life: 9062263
    hidden_width: 64
    num_steps: 4
  hyperparams: &id002
    learning_rate: 0.00012520653814999459
    n_steps: 256
    batch_size: 64
    n_epochs: 10
    gamma: 0.97
    gae_lambda: 0.95
    clip_range: 0.2
    target_kl: 0.01
    ent_coef: 0.0014557916623227794
    max_grad_norm: 0.5
    policy_kwargs:
      hidden_sizes:
      - 64
      num_steps: 4
      log_std_init: -0.5546081226253738
  train: &id003
    demo_half_life: 9062263
    demo_log_std: -0.5546081226253738
    demo_weight: 1.7400242964936383
  command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
    results/tuning/snn_multimodal/trial_000/hyperparams.yml --demo-half-life 9062263
    --demo-log-std -0.5546081226253738 --demo-weight 1.7400242964936383
  top:
  - trial: 0
    objective: 0.9
    values: *id001
    hyperparams: *id002
    train: *id003
    command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
      results/tuning/snn_multimodal/trial_000/hyperparams.yml --demo-half-life 9062263
      --demo-log-std -0.5546081226253738 --demo-weight 1.7400242964936383
ann_multimodal:
  trial: 0
  objective: 0.88
  values: &id004
    learning_rate: 0.00012520653814999459
    target_kl: 0.01
    n_epochs: 10
    batch_size: 64
    gamma: 0.97
    ent_coef: 0.0014557916623227794
    log_std: -0.5546081226253738
    demo_weight: 1.7400242964936383
    demo_half_life: 9062263
    hidden_width: 64
  hyperparams: &id005
    learning_rate: 0.00012520653814999459
    n_steps: 256
    batch_size: 64
    n_epochs: 10
    gamma: 0.97
    gae_lambda: 0.95
    clip_range: 0.2
    target_kl: 0.01
    ent_coef: 0.0014557916623227794
    max_grad_norm: 0.5
    policy_kwargs:
      hidden_sizes:
      - 64
      log_std_init: -0.5546081226253738
  train: &id006
    demo_half_life: 9062263
    demo_log_std: -0.5546081226253738
    demo_weight: 1.7400242964936383
  command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
    results/tuning/ann_multimodal/trial_000/hyperparams.yml --demo-half-life 9062263
    --demo-log-std -0.5546081226253738 --demo-weight 1.7400242964936383
  top:
  - trial: 0
    objective: 0.88
    values: *id004
    hyperparams: *id005
    train: *id006
    command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
      results/tuning/ann_multimodal/trial_000/hyperparams.yml --demo-half-life 9062263
      --demo-log-std -0.5546081226253738 --demo-weight 1.7400242964936383
