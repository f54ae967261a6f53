"""Train a PPO policy (spiking or its ANN twin) on SpaceArmGrasp-v1 with the paper's curriculum:
the README's main job with no arguments. ``--help`` lists the options.

The command line of :mod:`spacearm_lab.train` (``python -m spacearm_lab.train`` runs the same).
"""

import sys

from spacearm_lab.train import main

if __name__ == "__main__":
    sys.exit(main())
