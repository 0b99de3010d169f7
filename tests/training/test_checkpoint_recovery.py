"""What a kill mid-checkpoint leaves behind is put right before a resume reads it."""

from __future__ import annotations

from act_iace.training.checkpoint import recover_interrupted_swaps, resolve_checkpoint


def test_interrupted_swaps_are_undone(tmp_path):
    (tmp_path / ".last.old").mkdir()  # killed between the renames: only the old copy
    (tmp_path / ".last.old" / "policy.json").write_text("old")
    (tmp_path / "best").mkdir()  # killed before the old copy was removed
    (tmp_path / ".best.old").mkdir()
    (tmp_path / ".last.tmp4242").mkdir()  # killed while writing
    assert resolve_checkpoint(tmp_path / "last") == tmp_path / ".last.old"
    recover_interrupted_swaps(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["best", "last"]
    assert (tmp_path / "last" / "policy.json").read_text() == "old"
    recover_interrupted_swaps(tmp_path / "missing")  # no checkpoints yet: nothing to do
