"""Files of a study's folder that are not this study's, or not whole: parts of another
study, truncated parts, text named part-*.parquet, leftovers of a killed save; and SIGTERM
during a study (handled as Ctrl-C: rows kept, exit 143, the resume exact)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
from badutil import _command, assert_one_line_error, run_cli

from smcvel_pin._io import atomic_open, write_json
from smcvel_pin.exceptions import (
    DamagedFileError,
    DamagedFileWarning,
    ForeignFileError,
    StudyError,
    Terminated,
)
from smcvel_pin.studies import Study, StudySettings, read_rows, run_study
from smcvel_pin.studies.runner import VOLATILE_COLUMNS
from smcvel_pin.studies.store import PART_KEY


def small(n: int = 4, duration: float = 0.005, name: str = "small") -> Study:
    return Study(
        name=name,
        controllers={"smc": {"law": "reduced"}},
        grid={"payload": {"start": 0.0, "stop": 5.0, "num": n}},
        settings=StudySettings(duration=duration),
    )


def stable(out: Path) -> pd.DataFrame:
    return read_rows(out).drop(columns=list(VOLATILE_COLUMNS))


def parts(out: Path) -> list[Path]:
    return sorted((out / "rows").glob("part-*.parquet"))


def test_parts_carry_the_study_fingerprint(tmp_path: Path) -> None:
    run_study(small(), tmp_path / "a", executor="serial", batch_size=2)
    meta = json.loads((tmp_path / "a" / "study.json").read_text())
    for part in parts(tmp_path / "a"):
        mark = pq.read_schema(part).metadata[PART_KEY].decode()
        assert mark == meta["fingerprint"]
    assert meta["parts_fingerprinted"] is True


def test_a_part_of_another_study_is_refused(tmp_path: Path) -> None:
    """Same columns, another study (another payload range): refused, named, with its
    fingerprint and this study's, instead of being counted as already saved."""
    a, b = tmp_path / "a", tmp_path / "b"
    run_study(small(), a, executor="serial", limit=2)
    other = Study(
        name="small",
        controllers={"smc": {"law": "reduced"}},
        grid={"payload": {"start": 1.0, "stop": 9.0, "num": 4}},
        settings=StudySettings(duration=0.005),
    )
    run_study(other, b, executor="serial")
    stranger = parts(b)[0]
    shutil.copy(stranger, a / "rows" / "part-000099.parquet")
    with pytest.raises(ForeignFileError) as info:
        run_study(small(), a, executor="serial")
    assert isinstance(info.value, StudyError)
    text = str(info.value)
    theirs = pq.read_schema(stranger).metadata[PART_KEY].decode()
    assert "part-000099.parquet" in text and theirs in text
    assert json.loads((a / "study.json").read_text())["fingerprint"] in text
    assert "move it out" in text


def test_an_unmarked_part_in_a_new_folder_is_refused(tmp_path: Path) -> None:
    """A part with the right columns but no fingerprint (written by hand, or by pandas) in
    a folder whose parts are all marked."""
    out = tmp_path / "a"
    run_study(small(), out, executor="serial", limit=2)
    table = pq.read_table(parts(out)[0]).replace_schema_metadata(None)
    pq.write_table(table, out / "rows" / "part-000050.parquet")
    with pytest.raises(ForeignFileError, match=r"part-000050\.parquet.*no fingerprint"):
        run_study(small(), out, executor="serial")


def test_a_truncated_part_is_set_aside_and_its_runs_run_again(tmp_path: Path) -> None:
    out, whole = tmp_path / "a", tmp_path / "whole"
    run_study(small(), out, executor="serial", batch_size=1)
    victim = parts(out)[1]
    data = victim.read_bytes()
    victim.write_bytes(data[: len(data) // 2])
    with pytest.warns(DamagedFileWarning) as caught:
        again = run_study(small(), out, executor="serial")
    text = str(caught[0].message)
    assert victim.name in text and "damaged" in text and "rows/damaged" in text
    assert (out / "rows" / "damaged" / victim.name).is_file()
    assert (again.skipped, again.ran) == (3, 1)
    run_study(small(), whole, executor="serial")
    pd.testing.assert_frame_equal(stable(out), stable(whole), check_exact=True)


def test_a_text_file_named_as_a_part_is_set_aside(tmp_path: Path) -> None:
    out = tmp_path / "a"
    run_study(small(), out, executor="serial", limit=1)
    (out / "rows" / "part-000007.parquet").write_text("run,plant\n0,0\n")
    with pytest.warns(DamagedFileWarning, match=r"part-000007\.parquet is damaged"):
        again = run_study(small(), out, executor="serial")
    assert again.finished == 4


def test_a_damaged_part_in_a_report_is_named(tmp_path: Path) -> None:
    out = tmp_path / "a"
    run_study(small(), out, executor="serial", batch_size=2)
    (out / "rows" / "part-000000.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(DamagedFileError, match=r"part-000000\.parquet is damaged.*study run"):
        read_rows(out)


def test_cli_resume_with_a_damaged_part_warns_in_one_line(tmp_path: Path) -> None:
    toml = tmp_path / "s.toml"
    toml.write_text(
        '[study]\nname = "s"\n[settings]\nduration = 0.005\n[controllers.smc]\n'
        'law = "reduced"\n[uncertainty.grid]\npayload = [0.0, 1.0]\n'
    )
    out = tmp_path / "out"
    first = run_cli(
        "study",
        "run",
        str(toml),
        "--executor",
        "serial",
        "--quiet",
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert first.returncode == 0, first.stderr
    parts(out)[0].write_bytes(b"garbage")
    again = run_cli(
        "study",
        "run",
        str(toml),
        "--executor",
        "serial",
        "--quiet",
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert again.returncode == 0, again.stderr
    assert "Traceback" not in again.stderr
    warned = [x for x in again.stderr.splitlines() if x.startswith("smcvel-pin: warning: ")]
    assert len(warned) == 1 and "part-000000.parquet is damaged" in warned[0]
    report = run_cli("study", "report", str(out), "--no-figures", "--no-worst", cwd=tmp_path)
    assert report.returncode == 0, report.stderr


def test_a_killed_saves_leftover_is_cleaned_by_the_next_save(tmp_path: Path) -> None:
    """A save killed midway leaves .NAME.XXXXXXXX.tmp beside the intact file: the next save
    of that file removes it; a save in progress (its temporary locked) is left alone."""
    target = tmp_path / "summary.json"
    write_json(target, {"a": 1})
    code = (
        "import os, sys\n"
        "from smcvel_pin._io import atomic_open\n"
        "with atomic_open(sys.argv[1], 'w') as f:\n"
        "    f.write('half'); f.flush(); os.kill(os.getpid(), 9)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code, str(target)], timeout=60)
    assert proc.returncode == -9
    left = sorted(tmp_path.glob(".summary.json.*.tmp"))
    assert len(left) == 1 and json.loads(target.read_text()) == {"a": 1}
    with atomic_open(target, "w") as f:  # a save in progress: its temporary is locked
        busy = sorted(set(tmp_path.glob(".summary.json.*.tmp")) - set(left))
        assert len(busy) == 1
        assert not left[0].exists()  # the dead save's leftover was removed
        write_json(tmp_path / "other.json", {})
        f.write('{"b": 2}')
    assert json.loads(target.read_text()) == {"b": 2}
    assert sorted(tmp_path.glob(".*.tmp")) == []


def test_a_concurrent_save_keeps_its_temporary(tmp_path: Path) -> None:
    target = tmp_path / "x.json"
    with atomic_open(target, "w") as f:
        write_json(target, {"inner": True})  # another save of the same file meanwhile
        f.write('{"outer": true}')
    assert json.loads(target.read_text()) == {"outer": True}


def test_a_study_cleans_part_leftovers(tmp_path: Path) -> None:
    out = tmp_path / "a"
    run_study(small(), out, executor="serial", limit=1)
    leftover = out / "rows" / ".part-000001.parquet.abcd1234.tmp"
    leftover.write_bytes(b"half a part")
    run_study(small(), out, executor="serial")
    assert not leftover.exists()


def test_sigterm_is_handled_as_ctrl_c_in_a_study(tmp_path: Path) -> None:
    """A real `smcvel-pin study run` sent SIGTERM after some rows are saved: it saves the
    finished rows, stops its workers, exits 143; the resume completes exactly."""
    toml = tmp_path / "s.toml"
    toml.write_text(
        '[study]\nname = "s"\n[settings]\nduration = 0.01\n[controllers.smc]\n'
        'law = "reduced"\n[uncertainty.grid]\npayload = {start = 0.0, stop = 5.0, num = 400}\n'
    )
    out = tmp_path / "out"
    argv = [
        *_command(),
        "study",
        "run",
        str(toml),
        "--executor",
        "processes",
        "--workers",
        "2",
        "--flush-interval",
        "0.01",
        "--quiet",
        "--out",
        str(out),
    ]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(
        argv,
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not parts(out):
            time.sleep(0.05)
        assert parts(out), "no row was saved"
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 143, err
    assert "Traceback" not in err and err.startswith("terminated: "), err
    kept = read_rows(out)["run"].tolist()
    # 7 batches of 57-58 runs on 2 workers: at most two are running when the signal lands
    assert 1 <= len(kept) == len(set(kept)) < 400
    assert f"{len(kept)} finished run(s) saved" in err
    time.sleep(0.5)
    import psutil

    alive = [
        p
        for p in psutil.process_iter(["pid", "status"])
        if _in_group(p.pid, proc.pid) and p.info["status"] != psutil.STATUS_ZOMBIE
    ]
    assert alive == []  # the workers were stopped (exited: zombies not yet reaped count not)
    meta = json.loads((out / "study.json").read_text())
    assert meta["sessions"][-1]["interrupted"] is True
    again = run_cli(
        "study",
        "run",
        str(toml),
        "--executor",
        "serial",
        "--quiet",
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert again.returncode == 0, again.stderr
    whole = tmp_path / "whole"
    run_study(toml, whole, executor="serial")
    pd.testing.assert_frame_equal(stable(out), stable(whole), check_exact=True)
    on_disk = pd.read_parquet(out / "rows")["run"]
    assert sorted(on_disk) == list(range(400))  # none written twice


def _in_group(pid: int, pgid: int) -> bool:
    try:
        return os.getpgid(pid) == pgid
    except OSError:
        return False


def test_sigterm_in_process_raises_terminated(tmp_path: Path) -> None:
    """In Python: SIGTERM during run_study raises Terminated (a KeyboardInterrupt) after the
    finished rows are saved, as Ctrl-C does."""

    def kill_at(done: int, todo: int) -> None:
        if done == 2:
            os.kill(os.getpid(), signal.SIGTERM)

    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Terminated):
        run_study(small(), tmp_path / "a", executor="serial", batch_size=100, progress=kill_at)
    assert signal.getsignal(signal.SIGTERM) is before
    assert sorted(read_rows(tmp_path / "a")["run"]) == [0, 1]


def test_cli_study_with_a_foreign_part_is_one_line(tmp_path: Path) -> None:
    toml = tmp_path / "s.toml"
    toml.write_text(
        '[study]\nname = "s"\n[settings]\nduration = 0.005\n[controllers.smc]\n'
        'law = "reduced"\n[uncertainty.grid]\npayload = [0.0, 1.0]\n'
    )
    out = tmp_path / "out"
    run_study(toml, out, executor="serial", limit=1)
    run_study(small(), tmp_path / "other", executor="serial")
    shutil.copy(parts(tmp_path / "other")[0], out / "rows" / "part-000042.parquet")
    proc = run_cli(
        "study",
        "run",
        str(toml),
        "--executor",
        "serial",
        "--quiet",
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert_one_line_error(proc, "part-000042.parquet", "not a part of this study", "move it")


def test_a_damaged_study_json_is_named(tmp_path: Path) -> None:
    out = tmp_path / "a"
    run_study(small(), out, executor="serial", limit=1)
    meta = out / "study.json"
    meta.write_text(meta.read_text()[:100])
    with pytest.raises(DamagedFileError) as info:
        run_study(small(), out, executor="serial")
    assert "study.json is damaged" in str(info.value) and "another --out" in str(info.value)


def test_a_truncated_design_file_is_named_damaged(tmp_path: Path) -> None:
    from smcvel_pin.design import load_design

    path = tmp_path / "design.json"
    path.write_text('{\n  "format": "smcvel-pin design",\n  "version": 1,\n  "designs": [{"veloc')
    with pytest.raises(DamagedFileError) as info:
        load_design(path)
    text = str(info.value)
    assert "design.json' is damaged" in text and "truncated" in text and "line 4" in text
    proc = run_cli("paper", "--gains", str(path), "--quiet", cwd=tmp_path)
    assert_one_line_error(proc, "design.json' is damaged", "smcvel-pin design")
