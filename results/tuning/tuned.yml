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
  trial: 5
  objective: 0.93
  values: &id004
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
  hyperparams: &id005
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
  train: &id006
    demo_half_life: 1584373
    demo_log_std: -0.9280302278012917
    demo_weight: 1.15967562037909
  command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
    results/tuning/ann_multimodal/trial_005/hyperparams.yml --demo-half-life 1584373
    --demo-log-std -0.9280302278012917 --demo-weight 1.15967562037909
  top:
  - trial: 5
    objective: 0.93
    values: *id004
    hyperparams: *id005
    train: *id006
    command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
      results/tuning/ann_multimodal/trial_005/hyperparams.yml --demo-half-life 1584373
      --demo-log-std -0.9280302278012917 --demo-weight 1.15967562037909
  - trial: 9
    objective: 0.9
    values:
      learning_rate: 1.0489343501429863e-05
      target_kl: 0.01
      n_epochs: 4
      batch_size: 512
      gamma: 0.95
      ent_coef: 0.0002160204490854392
      log_std: -1.1304055423837962
      demo_weight: 1.4048548481361105
      demo_half_life: 592861
      hidden_width: 512
    hyperparams:
      learning_rate: 1.0489343501429863e-05
      n_steps: 256
      batch_size: 512
      n_epochs: 4
      gamma: 0.95
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 0.0002160204490854392
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 512
        log_std_init: -1.1304055423837962
    train:
      demo_half_life: 592861
      demo_log_std: -1.1304055423837962
      demo_weight: 1.4048548481361105
    command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
      results/tuning/ann_multimodal/trial_009/hyperparams.yml --demo-half-life 592861
      --demo-log-std -1.1304055423837962 --demo-weight 1.4048548481361105
  - trial: 4
    objective: 0.89
    values:
      learning_rate: 0.0008591315698733484
      target_kl: null
      n_epochs: 3
      batch_size: 256
      gamma: 0.97
      ent_coef: 8.567545375428215e-06
      log_std: -2.389599855171251
      demo_weight: 1.9133059354284718
      demo_half_life: 745233
      hidden_width: 64
    hyperparams:
      learning_rate: 0.0008591315698733484
      n_steps: 256
      batch_size: 256
      n_epochs: 3
      gamma: 0.97
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: null
      ent_coef: 8.567545375428215e-06
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 64
        log_std_init: -2.389599855171251
    train:
      demo_half_life: 745233
      demo_log_std: -2.389599855171251
      demo_weight: 1.9133059354284718
    command: python examples/train.py --policy ann --obs-mode multimodal --hyperparams
      results/tuning/ann_multimodal/trial_004/hyperparams.yml --demo-half-life 745233
      --demo-log-std -2.389599855171251 --demo-weight 1.9133059354284718
snn_unimodal:
  trial: 11
  objective: 0.95
  values: &id007
    learning_rate: 2.8354370589293648e-05
    target_kl: 0.01
    n_epochs: 5
    batch_size: 512
    gamma: 0.95
    ent_coef: 0.0049383147474072
    log_std: -1.22191721911426
    demo_weight: 1.9355169734400572
    demo_half_life: 921029
    hidden_width: 512
    num_steps: 5
  hyperparams: &id008
    learning_rate: 2.8354370589293648e-05
    n_steps: 256
    batch_size: 512
    n_epochs: 5
    gamma: 0.95
    gae_lambda: 0.95
    clip_range: 0.2
    target_kl: 0.01
    ent_coef: 0.0049383147474072
    max_grad_norm: 0.5
    policy_kwargs:
      hidden_sizes:
      - 512
      num_steps: 5
      log_std_init: -1.22191721911426
  train: &id009
    demo_half_life: 921029
    demo_log_std: -1.22191721911426
    demo_weight: 1.9355169734400572
  command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
    results/tuning/snn_unimodal/trial_011/hyperparams.yml --demo-half-life 921029
    --demo-log-std -1.22191721911426 --demo-weight 1.9355169734400572
  top:
  - trial: 11
    objective: 0.95
    values: *id007
    hyperparams: *id008
    train: *id009
    command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
      results/tuning/snn_unimodal/trial_011/hyperparams.yml --demo-half-life 921029
      --demo-log-std -1.22191721911426 --demo-weight 1.9355169734400572
  - trial: 9
    objective: 0.94
    values:
      learning_rate: 1.0489343501429863e-05
      target_kl: 0.01
      n_epochs: 4
      batch_size: 512
      gamma: 0.95
      ent_coef: 0.0002160204490854392
      log_std: -1.1304055423837962
      demo_weight: 1.4048548481361105
      demo_half_life: 592861
      hidden_width: 512
      num_steps: 5
    hyperparams:
      learning_rate: 1.0489343501429863e-05
      n_steps: 256
      batch_size: 512
      n_epochs: 4
      gamma: 0.95
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 0.0002160204490854392
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 512
        num_steps: 5
        log_std_init: -1.1304055423837962
    train:
      demo_half_life: 592861
      demo_log_std: -1.1304055423837962
      demo_weight: 1.4048548481361105
    command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
      results/tuning/snn_unimodal/trial_009/hyperparams.yml --demo-half-life 592861
      --demo-log-std -1.1304055423837962 --demo-weight 1.4048548481361105
  - trial: 1
    objective: 0.93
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
    command: python examples/train.py --policy snn --obs-mode unimodal --hyperparams
      results/tuning/snn_unimodal/trial_001/hyperparams.yml --demo-half-life 3994742
      --demo-log-std -2.1490326535119157 --demo-weight 0.3962029781697576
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
  - trial: 9
    objective: 0.91
    values:
      learning_rate: 1.0489343501429863e-05
      target_kl: 0.01
      n_epochs: 4
      batch_size: 512
      gamma: 0.95
      ent_coef: 0.0002160204490854392
      log_std: -1.1304055423837962
      demo_weight: 1.4048548481361105
      demo_half_life: 592861
      hidden_width: 512
    hyperparams:
      learning_rate: 1.0489343501429863e-05
      n_steps: 256
      batch_size: 512
      n_epochs: 4
      gamma: 0.95
      gae_lambda: 0.95
      clip_range: 0.2
      target_kl: 0.01
      ent_coef: 0.0002160204490854392
      max_grad_norm: 0.5
      policy_kwargs:
        hidden_sizes:
        - 512
        log_std_init: -1.1304055423837962
    train:
      demo_half_life: 592861
      demo_log_std: -1.1304055423837962
      demo_weight: 1.4048548481361105
    command: python examples/train.py --policy ann --obs-mode unimodal --hyperparams
      results/tuning/ann_unimodal/trial_009/hyperparams.yml --demo-half-life 592861
      --demo-log-std -1.1304055423837962 --demo-weight 1.4048548481361105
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
