"""Evaluate a trained SpaceArmGrasp-v1 policy: grasp and lift success, energy, figures and a video.
``--help`` lists the options.

The command line of :mod:`spacearm_lab.evaluate` (``python -m spacearm_lab.evaluate`` runs the same).
"""

import sys

from spacearm_lab.evaluate import main

if __name__ == "__main__":
    sys.exit(main())
