"""Execution: the one type of the execution mode, its one spelling, its labels and its JSON record."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from act_iace.policy import PAPER_EXECUTION, Execution, check_execution
from act_iace.user_errors import UserError

ROOT = Path(__file__).resolve().parents[2]
# spelling (grid eval_modes, learn.py --final-modes) -> the type, its tag (eval_results_<tag>.json), the
# JSON record results hold, and the words of a table's caption: written out by hand
SPELLINGS = [
    ("chunk:25", Execution("chunk", chunk_steps=25), "chunk25", {"mode": "chunk", "chunk_steps": 25},
     "chunked, a new chunk every 25 steps"),
    ("chunk:1", Execution("chunk", chunk_steps=1), "chunk1", {"mode": "chunk", "chunk_steps": 1},
     "chunked, a new chunk every 1 steps"),
    ("chunk", Execution("chunk"), "chunk", {"mode": "chunk", "chunk_steps": None}, "chunked, whole chunks"),
    ("ensemble", Execution("ensemble", k=0.01), "ensemble", {"mode": "ensemble", "k": 0.01},
     "temporal ensembling (k=0.01)"),
]  # fmt: skip


@pytest.mark.parametrize("text, execution, tag, record, label", SPELLINGS)
def test_every_spelling_parses_tags_and_round_trips(text, execution, tag, record, label):
    parsed = Execution.parse(text)
    assert parsed == execution and parsed.tag == tag and parsed.label == label
    assert str(parsed) == text and Execution.parse(str(parsed)) == parsed
    assert parsed.to_dict() == record
    assert Execution.from_dict(json.loads(json.dumps(parsed.to_dict()))) == parsed
    assert Execution.parse(f" {text} ") == parsed  # a YAML list item may keep its spaces


@pytest.mark.parametrize(
    "text, message",
    [("chunky", "'chunky' is not chunk[:steps] or ensemble"),
     ("chunk25", "'chunk25' is not chunk[:steps] or ensemble"),  # the tag is a label, not a spelling
     ("ensemble:3", "'ensemble:3' is not chunk[:steps] or ensemble"),
     ("chunk:x", "'chunk:x': chunk steps must be a positive integer"),
     ("chunk:", "'chunk:': chunk steps must be a positive integer"),
     ("chunk:-2", "'chunk:-2': chunk steps must be a positive integer"),
     ("chunk:0", "'chunk:0': chunk_steps: must be null or a positive integer, got 0")],
)  # fmt: skip
def test_bad_spellings_are_one_line(text, message):
    with pytest.raises(UserError) as err:
        Execution.parse(text)
    assert str(err.value) == message


@pytest.mark.parametrize(
    "kw, message",
    [({"mode": "chunked"}, "mode: unknown 'chunked'; known: chunk, ensemble"),
     ({"mode": "chunk", "chunk_steps": 0}, "chunk_steps: must be null or a positive integer, got 0"),
     ({"mode": "chunk", "chunk_steps": 2.5}, "chunk_steps: must be null or a positive integer, got 2.5"),
     ({"mode": "chunk", "chunk_steps": True}, "chunk_steps: must be null or a positive integer, got True"),
     ({"mode": "ensemble", "k": -0.1}, "k: must be a number >= 0, got -0.1"),
     ({"mode": "ensemble", "k": float("nan")}, "k: must be a number >= 0, got nan"),
     ({"mode": "ensemble", "chunk_steps": 25}, "chunk_steps: 25 is for mode chunk; mode ensemble queries "
                                               "every step")],
)  # fmt: skip
def test_each_bad_field_is_named(kw, message):
    with pytest.raises(UserError) as err:
        Execution(**kw)
    assert str(err.value) == message


def test_steps_per_query_refuses_a_chunk_steps_longer_than_the_chunk():
    assert Execution("ensemble").steps_per_query(8) == 1
    assert Execution("chunk").steps_per_query(8) == 8
    assert Execution("chunk", chunk_steps=8).steps_per_query(8) == 8
    with pytest.raises(UserError) as err:
        Execution("chunk", chunk_steps=25).steps_per_query(8)
    assert str(err.value) == (
        "chunk_steps: 25 is longer than the model's chunk_size 8; give chunk_steps <= 8, or null to play "
        "whole chunks"
    )


def test_records_written_before_the_type_still_read():
    """policy.json by ExecutionConfig: every field, `n_steps`; eval_results.json: mode only, or a k."""
    assert Execution.from_dict({"mode": "ensemble", "k": 0.01, "n_steps": None}) == PAPER_EXECUTION
    assert Execution.from_dict({"mode": "chunk", "k": 0.01, "n_steps": 25}) == Execution("chunk", 0.01, 25)
    assert Execution.from_dict({"mode": "ensemble", "k": 0.01, "n_steps": 25}) == PAPER_EXECUTION  # unused
    assert Execution.from_dict({"mode": "chunk"}) == Execution("chunk")
    bad_records = [
        ({"mode": "chunk", "steps": 3}, "unknown keys ['steps']"),
        (None, "with a mode"),
        ({"k": 0.01}, "with a mode"),
        ({"mode": "chunk", "n_steps": 0}, "chunk_steps"),
    ]
    for bad, message in bad_records:
        with pytest.raises(UserError, match=re.escape(message)):
            Execution.from_dict(bad)


def test_the_shipped_policy_says_ensemble_in_the_old_spelling_and_fits_chunk_25():
    shipped = ROOT / "policies" / "act_transfer_cube"
    record = json.loads((shipped / "policy.json").read_text())["execution"]
    assert record == {"mode": "ensemble", "k": 0.01, "n_steps": None}  # as committed, before this type
    assert Execution.from_dict(record) == PAPER_EXECUTION
    check_execution(shipped, Execution.parse("chunk:25"))  # its chunk is 50
    with pytest.raises(UserError, match="chunk_steps: 51 is longer than the model's chunk_size 50"):
        check_execution(shipped, Execution("chunk", chunk_steps=51))


def test_the_type_loads_no_torch():
    """What only reads results (act_iace.analysis, the grid driver) can use it on any machine."""
    code = "import sys; import act_iace.policy.execution; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "False", out.stderr[-2000:]
