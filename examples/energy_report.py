"""The energy table for trained SpaceArmGrasp-v1 models, on scripted evaluation states.
``--help`` lists the options.

The command line of :mod:`spacearm_lab.energy_report` (``python -m spacearm_lab.energy_report`` runs the same).
"""

import sys

from spacearm_lab.energy_report import main

if __name__ == "__main__":
    sys.exit(main())
