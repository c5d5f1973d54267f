"""A script that runs a study at its top level, without ``if __name__ == "__main__":``:
its workers ("spawn") import it again. Each worker refuses at once, and the script ends
with one line that names the cause, instead of running its studies again in every worker
and a page of Dask tracebacks."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from studyutil import ps_session, stop_group, write_tiny

SCRIPT = """
from smcvel_pin.studies import run_study
print(run_study({study!r}, {serial!r}, executor="serial").ran, flush=True)
run_study({study!r}, {out!r}, executor={executor!r}, workers=1)
"""


@pytest.mark.parametrize("executor", ["dask", "processes"])
def test_a_script_without_the_main_guard_is_told_so(tmp_path: Path, executor: str) -> None:
    study = write_tiny(tmp_path / "tiny.toml", duration=0.002)
    script = tmp_path / "no_guard.py"
    serial, out = tmp_path / "serial", tmp_path / "out"
    script.write_text(
        SCRIPT.format(study=str(study), serial=str(serial), out=str(out), executor=executor)
    )
    proc = subprocess.Popen(
        [sys.executable, str(script)],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        stop_group(proc)
    assert ps_session(proc.pid) == []
    assert proc.returncode == 1
    assert stdout.split() == ["16"]  # the serial study ran once, in the script, not again
    last = stderr.strip().splitlines()[-1]
    assert 'a script that runs a study must call it under if __name__ == "__main__":' in last
    assert "worker process is importing your script" in stderr  # what each worker said
    assert "another session is writing" not in stderr


def test_under_the_guard_the_same_script_runs(tmp_path: Path) -> None:
    study = write_tiny(tmp_path / "tiny.toml", duration=0.002)
    script = tmp_path / "guarded.py"
    body = SCRIPT.format(
        study=str(study), serial=str(tmp_path / "s"), out=str(tmp_path / "o"), executor="processes"
    )
    guarded = "\n".join("    " + line for line in body.strip().splitlines()[1:])
    script.write_text(
        "from smcvel_pin.studies import run_study\n\n"
        f'if __name__ == "__main__":\n{guarded}\n    print("done")\n'
    )
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["16", "done"]
