"""Lift rate against the executed energy of one inference: the energy-accuracy front of trained models.

    python examples/energy_front.py snn/0=results/microgravity/final_model.zip --out runs/front_check

See :mod:`spacearm_lab.energy_front` (``--help``) and ``docs/energy.md``.
"""

import sys

from spacearm_lab.energy_front import main

if __name__ == "__main__":
    sys.exit(main())
