"""The paper's four-model study (SNN and ANN, multimodal and unimodal, many seeds) with statistics.
``--help`` lists the options.

The command line of :mod:`spacearm_lab.study` (``python -m spacearm_lab.study`` runs the same).
"""

import sys

from spacearm_lab.study import main

if __name__ == "__main__":
    sys.exit(main())
