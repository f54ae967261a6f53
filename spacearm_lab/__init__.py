"""The experiment layer over ``gym_spacearm`` and ``sb3_snn``: how this project trains, evaluates and studies.

``gym_spacearm`` (the task) and ``sb3_snn`` (the spiking policies for Stable-Baselines3) know
nothing of each other; this package imports both, as the RL Zoo (``rl_zoo3``) sits beside SB3:

* :mod:`spacearm_lab.recipe`: the main job's recipe (hyperparameters, environments, the scripted
  expert's warm start, the seeds), shared by every trainer;
* :mod:`spacearm_lab.run_folder`: a run's folder (identity, resume, overwrite);
* :mod:`spacearm_lab.train`: training with SB3's PPO (``python examples/train.py``);
* :mod:`spacearm_lab.train_torch`: training with PPO on device tensors (``examples/train_torch.py``);
* :mod:`spacearm_lab.evaluate`: the paper's evaluation protocol (``examples/evaluate.py``);
* :mod:`spacearm_lab.study`: the four-model study (``examples/study.py``) and
  :mod:`spacearm_lab.stats`, its statistics (rliable);
* :mod:`spacearm_lab.energy_front`: lift rate against executed energy per inference, dense,
  delta-coded and int8 (``examples/energy_front.py``).

The scripts in ``examples/`` are the command lines of these modules; ``python -m
spacearm_lab.<module>`` runs the same.
"""
