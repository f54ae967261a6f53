"""Task success of a trained SpaceArmGrasp-v1 policy after int8 post-training quantization, against its float self.
``--help`` lists the options.

The command line of :mod:`spacearm_lab.quantize` (``python -m spacearm_lab.quantize`` runs the same).
"""

import sys

from spacearm_lab.quantize import main

if __name__ == "__main__":
    sys.exit(main())
