"""The paper's claims judged under each model's top tuned configurations: the study folders of
``study.py --tuned`` at ``--tuned-rank`` 1, 2 and 3 read together. ``--help`` lists the options.

    python examples/sensitivity.py runs/study_tuned runs/study_tuned_rank2 runs/study_tuned_rank3 \\
        --tuned results/tuning/tuned.yml --out runs/sensitivity

The command line of :func:`spacearm_lab.sensitivity.main`.
"""

import sys

from spacearm_lab.sensitivity import main

if __name__ == "__main__":
    sys.exit(main())
