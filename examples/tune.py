"""Tune the four models with the same budget: Optuna studies whose trials run as Ray tasks.
``--help`` lists the options.

The command line of :mod:`spacearm_lab.tuning` (``python -m spacearm_lab.tuning`` runs the same).
"""

import sys

from spacearm_lab.tuning import main

if __name__ == "__main__":
    sys.exit(main())
