import json
import os
import subprocess
import sys

import pytest

from act_iace.atomic import atomic_write, atomic_write_json, atomic_write_text, remove_stale_temporaries


def test_text_and_json_are_written_whole(tmp_path):
    atomic_write_text(tmp_path / "a" / "x.txt", "hello\n")
    assert (tmp_path / "a" / "x.txt").read_text() == "hello\n"
    atomic_write_json(tmp_path / "r.json", {"b": 1, "a": [2]})
    assert json.loads((tmp_path / "r.json").read_text()) == {"a": [2], "b": 1}


def test_a_failing_writer_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "state.json"
    target.write_text("old")

    def broken(tmp):
        tmp.write_text("half")
        raise RuntimeError("killed mid-write")

    with pytest.raises(RuntimeError, match="killed mid-write"):
        atomic_write(target, broken)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["state.json"]


def test_the_temporary_keeps_the_suffix(tmp_path):
    seen = []
    atomic_write(tmp_path / "clip.mp4", lambda tmp: (seen.append(tmp.suffix), tmp.write_bytes(b"x")))
    assert seen == [".mp4"] and (tmp_path / "clip.mp4").read_bytes() == b"x"


def test_stale_temporaries_of_dead_writers_are_removed(tmp_path):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    dead_pid = int(dead.stdout)
    stale = tmp_path / f".run.tmp{dead_pid}.json"
    mine = tmp_path / f".run.tmp{os.getpid()}.json"  # a live writer's: kept
    for p in (stale, mine, tmp_path / "run.json"):
        p.write_text("{}")
    assert remove_stale_temporaries(tmp_path) == [stale]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([mine.name, "run.json"])
