"""What the recipe owes to its demonstrations and its curriculum: four cells, each on or off.
``--help`` lists the options.

The command line of :mod:`spacearm_lab.ablation` (``python -m spacearm_lab.ablation`` runs the same).
"""

import sys

from spacearm_lab.ablation import main

if __name__ == "__main__":
    sys.exit(main())
