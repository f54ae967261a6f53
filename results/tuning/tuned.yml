snn_multimodal:
  trial: 2
  objective: 0.97
  values: &id001
    learning_rate: 7.44714490408307e-05
    target_kl: 0.02
    n_epochs: 7
    batch_size: 256
    gamma: 0.995
    ent_coef: 2.959267243543139e-05
    log_std: -0.38359628660633005
    demo_weight: 0.159290954018122
    demo_half_life: 1024451
    hidden_width: 128
    num_steps: 3
  hyperparams: &id002
    learning_rate: 7.44714490408307e-05
    n_steps: 256
    batch_size: 256
    n_epochs: 7
    gamma: 0.995
    gae_lambda: 0.95
    clip_range: 0.2
    target_kl: 0.02
    ent_coef: 2.959267243543139e-05
    max_grad_norm: 0.5
    policy_kwargs:
      hidden_sizes:
      - 128
      num_steps: 3
      log_std_init: -0.38359628660633005
  train: &id003
    demo_half_life: 1024451
    demo_log_std: -0.38359628660633005
    demo_weight: 0.159290954018122
  command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
    results/tuning/snn_multimodal/trial_002/hyperparams.yml --demo-half-life 1024451
    --demo-log-std -0.38359628660633005 --demo-weight 0.159290954018122
  top:
  - trial: 2
    objective: 0.97
    values: *id001
    hyperparams: *id002
    train: *id003
    command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
      results/tuning/snn_multimodal/trial_002/hyperparams.yml --demo-half-life 1024451
      --demo-log-std -0.38359628660633005 --demo-weight 0.159290954018122
  - trial: 0
    objective: 0.9
    values:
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
    hyperparams:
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
    train:
      demo_half_life: 9062263
      demo_log_std: -0.5546081226253738
      demo_weight: 1.7400242964936383
    command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
      results/tuning/snn_multimodal/trial_000/hyperparams.yml --demo-half-life 9062263
      --demo-log-std -0.5546081226253738 --demo-weight 1.7400242964936383
  - trial: 1
    objective: 0.74
    values:
      learning_rate: 6.82407842709883e-05
      target_kl: 0.01
      n_epochs: 5
      batch_size: 512
      gamma: 0.97
      ent_coef: 6.215114617976122e-05
      log_std: -2.1490326535119157
      demo_weight: 0.3962029781697576
      demo_half_life: 3994742
      hidden_width: 64
      num_steps: 5
    hyperparams:
      learning_rate: 6.82407842709883e-05
      n_steps: 256
      batch_size: 512
      n_epochs: 5
      gamma: 0.97
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 6.215114617976122e-05
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 64
        num_steps: 5
        log_std_init: -2.1490326535119157
    train:
      demo_half_life: 3994742
      demo_log_std: -2.1490326535119157
      demo_weight: 0.3962029781697576
    command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
      results/tuning/snn_multimodal/trial_001/hyperparams.yml --demo-half-life 3994742
      --demo-log-std -2.1490326535119157 --demo-weight 0.3962029781697576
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
  - trial: 2
    objective: 0.62
    values:
      learning_rate: 7.44714490408307e-05
      target_kl: 0.02
      n_epochs: 7
      batch_size: 256
      gamma: 0.995
      ent_coef: 2.959267243543139e-05
      log_std: -0.38359628660633005
      demo_weight: 0.159290954018122
      demo_half_life: 1024451
      hidden_width: 128
    hyperparams:
      learning_rate: 7.44714490408307e-05
      n_steps: 256
      batch_size: 256
      n_epochs: 7
      gamma: 0.995
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.02
      ent_coef: 2.959267243543139e-05
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 128
        log_std_init: -0.38359628660633005
    train:
      demo_half_life: 1024451
      demo_log_std: -0.38359628660633005
      demo_weight: 0.159290954018122
    command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
      results/tuning/ann_multimodal/trial_002/hyperparams.yml --demo-half-life 1024451
      --demo-log-std -0.38359628660633005 --demo-weight 0.159290954018122
  - trial: 1
    objective: 0.41
    values:
      learning_rate: 6.82407842709883e-05
      target_kl: 0.01
      n_epochs: 5
      batch_size: 512
      gamma: 0.97
      ent_coef: 6.215114617976122e-05
      log_std: -2.1490326535119157
      demo_weight: 0.3962029781697576
      demo_half_life: 3994742
      hidden_width: 64
    hyperparams:
      learning_rate: 6.82407842709883e-05
      n_steps: 256
      batch_size: 512
      n_epochs: 5
      gamma: 0.97
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 6.215114617976122e-05
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 64
        log_std_init: -2.1490326535119157
    train:
      demo_half_life: 3994742
      demo_log_std: -2.1490326535119157
      demo_weight: 0.3962029781697576
    command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
      results/tuning/ann_multimodal/trial_001/hyperparams.yml --demo-half-life 3994742
      --demo-log-std -2.1490326535119157 --demo-weight 0.3962029781697576
snn_unimodal:
  trial: 1
  objective: 0.93
  values: &id007
    learning_rate: 6.82407842709883e-05
    target_kl: 0.01
    n_epochs: 5
    batch_size: 512
    gamma: 0.97
    ent_coef: 6.215114617976122e-05
    log_std: -2.1490326535119157
    demo_weight: 0.3962029781697576
    demo_half_life: 3994742
    hidden_width: 64
    num_steps: 5
  hyperparams: &id008
    learning_rate: 6.82407842709883e-05
    n_steps: 256
    batch_size: 512
    n_epochs: 5
    gamma: 0.97
    gae_lambda: 0.95
    clip_range: 0.2
    target_kl: 0.01
    ent_coef: 6.215114617976122e-05
    max_grad_norm: 0.5
    policy_kwargs:
      hidden_sizes:
      - 64
      num_steps: 5
      log_std_init: -2.1490326535119157
  train: &id009
    demo_half_life: 3994742
    demo_log_std: -2.1490326535119157
    demo_weight: 0.3962029781697576
  command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
    results/tuning/snn_unimodal/trial_001/hyperparams.yml --demo-half-life 3994742
    --demo-log-std -2.1490326535119157 --demo-weight 0.3962029781697576
  top:
  - trial: 1
    objective: 0.93
    values: *id007
    hyperparams: *id008
    train: *id009
    command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
      results/tuning/snn_unimodal/trial_001/hyperparams.yml --demo-half-life 3994742
      --demo-log-std -2.1490326535119157 --demo-weight 0.3962029781697576
  - trial: 2
    objective: 0.91
    values:
      learning_rate: 7.44714490408307e-05
      target_kl: 0.02
      n_epochs: 7
      batch_size: 256
      gamma: 0.995
      ent_coef: 2.959267243543139e-05
      log_std: -0.38359628660633005
      demo_weight: 0.159290954018122
      demo_half_life: 1024451
      hidden_width: 128
      num_steps: 3
    hyperparams:
      learning_rate: 7.44714490408307e-05
      n_steps: 256
      batch_size: 256
      n_epochs: 7
      gamma: 0.995
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.02
      ent_coef: 2.959267243543139e-05
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 128
        num_steps: 3
        log_std_init: -0.38359628660633005
    train:
      demo_half_life: 1024451
      demo_log_std: -0.38359628660633005
      demo_weight: 0.159290954018122
    command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
      results/tuning/snn_unimodal/trial_002/hyperparams.yml --demo-half-life 1024451
      --demo-log-std -0.38359628660633005 --demo-weight 0.159290954018122
  - trial: 0
    objective: 0.65
    values:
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
    hyperparams:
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
    train:
      demo_half_life: 9062263
      demo_log_std: -0.5546081226253738
      demo_weight: 1.7400242964936383
    command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
      results/tuning/snn_unimodal/trial_000/hyperparams.yml --demo-half-life 9062263
      --demo-log-std -0.5546081226253738 --demo-weight 1.7400242964936383
ann_unimodal:
  trial: 0
  objective: 0.94
  values: &id010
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
  hyperparams: &id011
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
  train: &id012
    demo_half_life: 9062263
    demo_log_std: -0.5546081226253738
    demo_weight: 1.7400242964936383
  command: python examples/train.py --policy ann --obs-mode unimodal --hyperparams
    results/tuning/ann_unimodal/trial_000/hyperparams.yml --demo-half-life 9062263
    --demo-log-std -0.5546081226253738 --demo-weight 1.7400242964936383
  top:
  - trial: 0
    objective: 0.94
    values: *id010
    hyperparams: *id011
    train: *id012
    command: python examples/train.py --policy ann --obs-mode unimodal --hyperparams
      results/tuning/ann_unimodal/trial_000/hyperparams.yml --demo-half-life 9062263
      --demo-log-std -0.5546081226253738 --demo-weight 1.7400242964936383
  - trial: 2
    objective: 0.87
    values:
      learning_rate: 7.44714490408307e-05
      target_kl: 0.02
      n_epochs: 7
      batch_size: 256
      gamma: 0.995
      ent_coef: 2.959267243543139e-05
      log_std: -0.38359628660633005
      demo_weight: 0.159290954018122
      demo_half_life: 1024451
      hidden_width: 128
    hyperparams:
      learning_rate: 7.44714490408307e-05
      n_steps: 256
      batch_size: 256
      n_epochs: 7
      gamma: 0.995
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.02
      ent_coef: 2.959267243543139e-05
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 128
        log_std_init: -0.38359628660633005
    train:
      demo_half_life: 1024451
      demo_log_std: -0.38359628660633005
      demo_weight: 0.159290954018122
    command: python examples/train.py --policy ann --obs-mode unimodal --hyperparams
      results/tuning/ann_unimodal/trial_002/hyperparams.yml --demo-half-life 1024451
      --demo-log-std -0.38359628660633005 --demo-weight 0.159290954018122
  - trial: 1
    objective: 0.33
    values:
      learning_rate: 6.82407842709883e-05
      target_kl: 0.01
      n_epochs: 5
      batch_size: 512
      gamma: 0.97
      ent_coef: 6.215114617976122e-05
      log_std: -2.1490326535119157
      demo_weight: 0.3962029781697576
      demo_half_life: 3994742
      hidden_width: 64
    hyperparams:
      learning_rate: 6.82407842709883e-05
      n_steps: 256
      batch_size: 512
      n_epochs: 5
      gamma: 0.97
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 6.215114617976122e-05
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 64
        log_std_init: -2.1490326535119157
    train:
      demo_half_life: 3994742
      demo_log_std: -2.1490326535119157
      demo_weight: 0.3962029781697576
    command: python examples/train.py --policy ann --obs-mode unimodal --hyperparams
      results/tuning/ann_unimodal/trial_001/hyperparams.yml --demo-half-life 3994742
      --demo-log-std -2.1490326535119157 --demo-weight 0.3962029781697576
