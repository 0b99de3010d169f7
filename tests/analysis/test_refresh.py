import shutil
from pathlib import Path

import pytest

from act_iace.analysis import refresh
from act_iace.analysis.table import main as table_main
from act_iace.user_errors import UserError

REPO = Path(__file__).resolve().parents[2]


def test_the_committed_docs_hold_what_the_committed_results_rebuild(monkeypatch, capsys):
    """README.md's table and docs/results.md's generated tables are the tools' output on results/cpu: a
    grid cell committed without `refresh` (or a hand edit inside a block) fails here."""
    monkeypatch.chdir(REPO)
    files = ["README.md", "docs/results.md"]
    assert all(refresh.find_blocks(Path(f), Path(f).read_text().splitlines()) for f in files)
    assert refresh.main([*files, "--check"]) == 0, capsys.readouterr()


def _run(root: Path, make_run) -> None:
    """One evaluated run with a chunk25 results file (what `--summary chunk25` reads): 5 of 10 episodes."""
    d = make_run(root, "act", "transfer_cube", 0, {"touch": 8, "lift": 6, "transfer": 5}, episodes=10)
    shutil.copy(d / "eval" / "eval_results.json", d / "eval" / "eval_results_chunk25.json")


def _doc(tmp_path, body: str) -> Path:
    doc = tmp_path / "doc.md"
    doc.write_text(body)
    return doc


def test_a_stale_block_is_rebuilt_and_the_prose_around_it_kept(tmp_path, make_run, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _run(tmp_path / "res", make_run)
    command = "python -m act_iace.analysis.table res --summary chunk25 --no-caption"
    doc = _doc(
        tmp_path,
        f"# Results\n\nprose above\n<!-- generated: {command} -->\n| old |\n{refresh.END}\nprose below\n",
    )
    assert refresh.main([str(doc), "--check"]) == 1
    out = capsys.readouterr().out
    assert "doc.md:4: stale: " + command in out
    assert "\n-| old |\n" in out and "\n+| `act` | 50.0 [" in out  # what would change, as a diff
    assert "| old |" in doc.read_text()  # --check changes nothing

    assert refresh.main([str(doc)]) == 0
    assert "doc.md: 1 of 1 generated blocks rebuilt" in capsys.readouterr().out
    text = doc.read_text()
    assert text.startswith("# Results\n\nprose above\n<!-- generated: ")
    assert text.endswith("\n\n<!-- end generated -->\nprose below\n")
    assert "| old |" not in text
    assert table_main(["res", "--summary", "chunk25", "--no-caption"]) == 0
    assert capsys.readouterr().out in text  # the block is what the command prints
    assert "| `act` | 50.0 [" in text

    assert refresh.main([str(doc), "--check"]) == 0  # rebuilt: current now
    assert refresh.refresh_file(doc) == []


def test_the_summary_without_its_caption_is_the_table_alone(tmp_path, make_run, capsys):
    _run(tmp_path, make_run)
    assert table_main([str(tmp_path), "--summary", "chunk25"]) == 0
    full = capsys.readouterr().out
    assert table_main([str(tmp_path), "--summary", "chunk25", "--no-caption"]) == 0
    bare = capsys.readouterr().out
    assert full.startswith(bare) and "Success (%)" in full and "Success" not in bare
    assert all(line.startswith("|") for line in bare.splitlines())
    with pytest.raises(UserError, match="--no-caption: only with --summary"):
        table_main([str(tmp_path), "--no-caption"])


@pytest.mark.parametrize(
    "body, message",
    [
        (
            "<!-- generated: python -m act_iace.analysis.costs res -->\n| x |\n",
            r"doc.md:1: generated block not closed",
        ),
        ("<!-- end generated -->\n", r"doc.md:1: '<!-- end generated -->' without"),
        (
            "<!-- generated: python -m act_iace.analysis.costs a -->\n"
            "<!-- generated: python -m act_iace.analysis.costs b -->\n<!-- end generated -->\n",
            r"doc.md:2: a generated block begins inside the one of line 1",
        ),
        (
            "<!-- generated: rm -rf / -->\n<!-- end generated -->\n",
            r"doc.md:1: a generated block's command is",
        ),
        (
            "<!-- generated: python -m act_iace.analysis.video x -->\n<!-- end generated -->\n",
            r"doc.md:1: act_iace.analysis.video is not a results tool",
        ),
        (
            "<!-- generated: python -m act_iace.analysis.curves r --out x -->\n<!-- end generated -->\n",
            r"doc.md:1: a generated block is what its command prints; drop --out",
        ),
        (
            "<!-- generated: python -m act_iace.analysis.costs nowhere -->\n<!-- end generated -->\n",
            r"doc.md:1: python -m act_iace.analysis.costs nowhere: ",
        ),
        (
            "<!-- generated: python -m act_iace.analysis.costs --bogus -->\n<!-- end generated -->\n",
            r"doc.md:1: .*the tool rejected its arguments",
        ),
    ],
)
def test_a_bad_block_is_one_error_naming_its_line(tmp_path, monkeypatch, body, message):
    monkeypatch.chdir(tmp_path)
    doc = _doc(tmp_path, body)
    with pytest.raises(UserError, match=message):
        refresh.main([str(doc)])
    assert doc.read_text() == body  # nothing half-written


def test_a_missing_file_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="nope.md: no such file"):
        refresh.main([str(tmp_path / "nope.md")])
