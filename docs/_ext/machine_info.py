"""``.. build-machine::``: one paragraph naming the machine and versions the site was built
with, so that every figure the gallery prints carries where and when it was measured."""

from __future__ import annotations

import datetime
import os
import platform
from pathlib import Path

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (the platform's processor elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def describe() -> str:
    import numpy
    import pinocchio

    import smcvel_pin
    from smcvel_pin.sim import native

    loop = "on" if native.available() else "off"
    return (
        f"Built on {datetime.date.today().isoformat()} on {cpu_model()} "
        f"({os.cpu_count()} cores), Python {platform.python_version()}, "
        f"smcvel-pin {smcvel_pin.__version__}, pinocchio {pinocchio.__version__}, "
        f"NumPy {numpy.__version__}; native loop {loop}. Every figure and time printed on "
        "the gallery's pages was measured during that build."
    )


class BuildMachine(SphinxDirective):
    has_content = False

    def run(self) -> list[nodes.Node]:
        return [nodes.paragraph(text=describe())]


def setup(app: Sphinx) -> dict[str, object]:
    app.add_directive("build-machine", BuildMachine)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
