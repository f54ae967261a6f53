snn_multimodal:
  trial: 5
  objective: 1.0
  values: &id001
    learning_rate: 2.7796258518939362e-05
    target_kl: 0.05
    n_epochs: 7
    batch_size: 512
    gamma: 0.98
    ent_coef: 3.0227321391357477e-06
    log_std: -0.9280302278012917
    demo_weight: 1.15967562037909
    demo_half_life: 1584373
    hidden_width: 512
    num_steps: 1
  hyperparams: &id002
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
  train: &id003
    demo_half_life: 1584373
    demo_log_std: -0.9280302278012917
    demo_weight: 1.15967562037909
  command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
    results/tuning/snn_multimodal/trial_005/hyperparams.yml --demo-half-life 1584373
    --demo-log-std -0.9280302278012917 --demo-weight 1.15967562037909
  top:
  - trial: 5
    objective: 1.0
    values: *id001
    hyperparams: *id002
    train: *id003
    command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
      results/tuning/snn_multimodal/trial_005/hyperparams.yml --demo-half-life 1584373
      --demo-log-std -0.9280302278012917 --demo-weight 1.15967562037909
  - trial: 8
    objective: 0.98
    values:
      learning_rate: 0.0005582886587978198
      target_kl: 0.01
      n_epochs: 6
      batch_size: 256
      gamma: 0.95
      ent_coef: 0.007400758046169229
      log_std: -1.665564886223324
      demo_weight: 0.43760212163965595
      demo_half_life: 135399
      hidden_width: 64
      num_steps: 2
    hyperparams:
      learning_rate: 0.0005582886587978198
      n_steps: 256
      batch_size: 256
      n_epochs: 6
      gamma: 0.95
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 0.007400758046169229
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 64
        num_steps: 2
        log_std_init: -1.665564886223324
    train:
      demo_half_life: 135399
      demo_log_std: -1.665564886223324
      demo_weight: 0.43760212163965595
    command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
      results/tuning/snn_multimodal/trial_008/hyperparams.yml --demo-half-life 135399
      --demo-log-std -1.665564886223324 --demo-weight 0.43760212163965595
  - trial: 2
    objective: 0.97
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
    command: python examples/train.py --policy snn --obs-mode multimodal --hyperparams
      results/tuning/snn_multimodal/trial_002/hyperparams.yml --demo-half-life 1024451
      --demo-log-std -0.38359628660633005 --demo-weight 0.159290954018122
ann_multimodal:
  trial: 37
  objective: 0.95
  values: &id004
    learning_rate: 0.0002763319232277246
    target_kl: null
    n_epochs: 4
    batch_size: 256
    gamma: 0.97
    ent_coef: 3.2082238084733543e-07
    log_std: -1.3593795011962748
    demo_weight: 1.374084846588028
    demo_half_life: 352759
    hidden_width: 64
  hyperparams: &id005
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
  train: &id006
    demo_half_life: 352759
    demo_log_std: -1.3593795011962748
    demo_weight: 1.374084846588028
  command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
    results/tuning/ann_multimodal/trial_037/hyperparams.yml --demo-half-life 352759
    --demo-log-std -1.3593795011962748 --demo-weight 1.374084846588028
  top:
  - trial: 37
    objective: 0.95
    values: *id004
    hyperparams: *id005
    train: *id006
    command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
      results/tuning/ann_multimodal/trial_037/hyperparams.yml --demo-half-life 352759
      --demo-log-std -1.3593795011962748 --demo-weight 1.374084846588028
  - trial: 5
    objective: 0.93
    values:
      learning_rate: 2.7796258518939362e-05
      target_kl: 0.05
      n_epochs: 7
      batch_size: 512
      gamma: 0.98
      ent_coef: 3.0227321391357477e-06
      log_std: -0.9280302278012917
      demo_weight: 1.15967562037909
      demo_half_life: 1584373
      hidden_width: 512
    hyperparams:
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
        log_std_init: -0.9280302278012917
    train:
      demo_half_life: 1584373
      demo_log_std: -0.9280302278012917
      demo_weight: 1.15967562037909
    command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
      results/tuning/ann_multimodal/trial_005/hyperparams.yml --demo-half-life 1584373
      --demo-log-std -0.9280302278012917 --demo-weight 1.15967562037909
  - trial: 33
    objective: 0.93
    values:
      learning_rate: 0.0003962435897561445
      target_kl: null
      n_epochs: 4
      batch_size: 256
      gamma: 0.97
      ent_coef: 2.2125310762946422e-07
      log_std: -1.3576362800232271
      demo_weight: 1.8998881729027635
      demo_half_life: 643983
      hidden_width: 64
    hyperparams:
      learning_rate: 0.0003962435897561445
      n_steps: 256
      batch_size: 256
      n_epochs: 4
      gamma: 0.97
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: null
      ent_coef: 2.2125310762946422e-07
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 64
        log_std_init: -1.3576362800232271
    train:
      demo_half_life: 643983
      demo_log_std: -1.3576362800232271
      demo_weight: 1.8998881729027635
    command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
      results/tuning/ann_multimodal/trial_033/hyperparams.yml --demo-half-life 643983
      --demo-log-std -1.3576362800232271 --demo-weight 1.8998881729027635
snn_unimodal:
  trial: 17
  objective: 0.98
  values: &id007
    learning_rate: 0.00010727107254853559
    target_kl: 0.01
    n_epochs: 5
    batch_size: 512
    gamma: 0.95
    ent_coef: 0.006663234250277321
    log_std: -1.3075111235030286
    demo_weight: 1.990320651618969
    demo_half_life: 630277
    hidden_width: 512
    num_steps: 5
  hyperparams: &id008
    learning_rate: 0.00010727107254853559
    n_steps: 256
    batch_size: 512
    n_epochs: 5
    gamma: 0.95
    gae_lambda: 0.95
    clip_range: 0.2
    target_kl: 0.01
    ent_coef: 0.006663234250277321
    max_grad_norm: 0.5
    policy_kwargs:
      hidden_sizes:
      - 512
      num_steps: 5
      log_std_init: -1.3075111235030286
  train: &id009
    demo_half_life: 630277
    demo_log_std: -1.3075111235030286
    demo_weight: 1.990320651618969
  command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
    results/tuning/snn_unimodal/trial_017/hyperparams.yml --demo-half-life 630277
    --demo-log-std -1.3075111235030286 --demo-weight 1.990320651618969
  top:
  - trial: 17
    objective: 0.98
    values: *id007
    hyperparams: *id008
    train: *id009
    command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
      results/tuning/snn_unimodal/trial_017/hyperparams.yml --demo-half-life 630277
      --demo-log-std -1.3075111235030286 --demo-weight 1.990320651618969
  - trial: 20
    objective: 0.97
    values:
      learning_rate: 0.00010111569713868178
      target_kl: 0.01
      n_epochs: 5
      batch_size: 256
      gamma: 0.95
      ent_coef: 0.0031127108313852157
      log_std: -1.5437462817730636
      demo_weight: 1.927287449320731
      demo_half_life: 113193
      hidden_width: 512
      num_steps: 4
    hyperparams:
      learning_rate: 0.00010111569713868178
      n_steps: 256
      batch_size: 256
      n_epochs: 5
      gamma: 0.95
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 0.0031127108313852157
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 512
        num_steps: 4
        log_std_init: -1.5437462817730636
    train:
      demo_half_life: 113193
      demo_log_std: -1.5437462817730636
      demo_weight: 1.927287449320731
    command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
      results/tuning/snn_unimodal/trial_020/hyperparams.yml --demo-half-life 113193
      --demo-log-std -1.5437462817730636 --demo-weight 1.927287449320731
  - trial: 23
    objective: 0.96
    values:
      learning_rate: 0.00010233130605942659
      target_kl: 0.01
      n_epochs: 4
      batch_size: 256
      gamma: 0.95
      ent_coef: 0.0006140396955792137
      log_std: -1.34344697359364
      demo_weight: 1.8868723025395613
      demo_half_life: 532127
      hidden_width: 512
      num_steps: 4
    hyperparams:
      learning_rate: 0.00010233130605942659
      n_steps: 256
      batch_size: 256
      n_epochs: 4
      gamma: 0.95
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 0.0006140396955792137
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 512
        num_steps: 4
        log_std_init: -1.34344697359364
    train:
      demo_half_life: 532127
      demo_log_std: -1.34344697359364
      demo_weight: 1.8868723025395613
    command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
      results/tuning/snn_unimodal/trial_023/hyperparams.yml --demo-half-life 532127
      --demo-log-std -1.34344697359364 --demo-weight 1.8868723025395613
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
  - trial: 22
    objective: 0.94
    values:
      learning_rate: 1.7088331074276826e-05
      target_kl: 0.01
      n_epochs: 4
      batch_size: 512
      gamma: 0.95
      ent_coef: 2.4805508244538148e-05
      log_std: -1.2792684843685016
      demo_weight: 1.3784361667401348
      demo_half_life: 3069069
      hidden_width: 512
    hyperparams:
      learning_rate: 1.7088331074276826e-05
      n_steps: 256
      batch_size: 512
      n_epochs: 4
      gamma: 0.95
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 2.4805508244538148e-05
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 512
        log_std_init: -1.2792684843685016
    train:
      demo_half_life: 3069069
      demo_log_std: -1.2792684843685016
      demo_weight: 1.3784361667401348
    command: python examples/train.py --policy ann --obs-mode unimodal --hyperparams
      results/tuning/ann_unimodal/trial_022/hyperparams.yml --demo-half-life 3069069
      --demo-log-std -1.2792684843685016 --demo-weight 1.3784361667401348
  - trial: 25
    objective: 0.92
    values:
      learning_rate: 1.2362600568526787e-05
      target_kl: 0.01
      n_epochs: 7
      batch_size: 512
      gamma: 0.95
      ent_coef: 8.92682744790459e-05
      log_std: -1.115543828241786
      demo_weight: 0.911642203497776
      demo_half_life: 4975548
      hidden_width: 512
    hyperparams:
      learning_rate: 1.2362600568526787e-05
      n_steps: 256
      batch_size: 512
      n_epochs: 7
      gamma: 0.95
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 8.92682744790459e-05
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 512
        log_std_init: -1.115543828241786
    train:
      demo_half_life: 4975548
      demo_log_std: -1.115543828241786
      demo_weight: 0.911642203497776
    command: python examples/train.py --policy ann --obs-mode unimodal --hyperparams
      results/tuning/ann_unimodal/trial_025/hyperparams.yml --demo-half-life 4975548
      --demo-log-std -1.115543828241786 --demo-weight 0.911642203497776
