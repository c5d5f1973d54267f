"""``python -m smcvel_pin.cli``: the same as the ``smcvel-pin`` command."""

import sys

from . import main

sys.exit(main())
