"""The study's statistics (rliable) recomputed from its runs.csv and curves.csv.
``--help`` lists the options.

The command line of :func:`spacearm_lab.study.stats_main` over :mod:`spacearm_lab.stats`.
"""

import sys

from spacearm_lab.study import stats_main as main

if __name__ == "__main__":
    sys.exit(main())
