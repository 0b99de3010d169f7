import json

import pytest

from act_iace.atomic import atomic_write, atomic_write_json, atomic_write_text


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
