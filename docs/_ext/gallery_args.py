"""The command-line arguments each gallery example runs with during the build.

sphinx-gallery resets ``sys.argv`` for every example; the examples parse it with
argparse, so by default they run with their own defaults. The few whose defaults are the
full-length trip their docstrings quote get a shorter one here, to keep the build short.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: example file name -> its arguments in the gallery build
ARGS = {
    "plot_design_gains.py": ["--duration", "1.0"],
    "plot_custom_controller.py": ["--duration", "0.5"],
}


def reset_argv(gallery_conf: dict[str, Any], script_vars: dict[str, Any]) -> list[str]:
    return list(ARGS.get(Path(script_vars["src_file"]).name, []))
