"""Print the cmeel prefixes that hold the C++ dependencies, ';'-separated for CMake.

cmeel wheels (libpinocchio, cmeel-eigen, cmeel-boost, ...) install a Unix
prefix at <site-packages>/cmeel.prefix (include/, lib/, lib/cmake/, share/).
Each distribution is located on its own (they may sit in different
site-packages, e.g. with --no-build-isolation), then every cmeel.prefix on
sys.path is added, like `python -m cmeel cmake` does. Standard library only.
"""

import importlib.metadata as md
import os
import sys

found = []


def add(path):
    path = os.path.realpath(path)
    if os.path.isdir(path) and path not in found:
        found.append(path)


for dist in ("libpinocchio", "cmeel-eigen", "cmeel-boost"):
    try:
        add(str(md.distribution(dist).locate_file("cmeel.prefix")))
    except md.PackageNotFoundError:
        pass
for entry in sys.path:
    add(os.path.join(entry or os.getcwd(), "cmeel.prefix"))

sys.stdout.write(";".join(p.replace("\\", "/") for p in found))
