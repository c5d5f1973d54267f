#!/usr/bin/env python3
"""Per-step compute time of the controllers, the plant and the closed loop.

    python benchmarks/step_time.py [--robots dd3dof ur5 panda] [--calls 100000]
                                   [--json FILE] [--compare OLD.json] [--quick]

The same as ``smcvel-pin bench``; the logic lives in :mod:`smcvel_pin.benchmarks`
(``--help`` lists every option, ``--list`` the scenarios). See benchmarks/README.md.
"""

from __future__ import annotations

import sys
from pathlib import Path

try:
    from smcvel_pin.benchmarks import main
except ImportError:  # run from a source tree without the package installed
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from smcvel_pin.benchmarks import main

if __name__ == "__main__":
    sys.exit(main())
