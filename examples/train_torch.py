"""Train on SpaceArmGrasp-v1 with PPO on device tensors (the path for GPU engines).
``--help`` lists the options.

The command line of :mod:`spacearm_lab.train_torch` (``python -m spacearm_lab.train_torch`` runs the same).
"""

import sys

from spacearm_lab.train_torch import main

if __name__ == "__main__":
    sys.exit(main())
