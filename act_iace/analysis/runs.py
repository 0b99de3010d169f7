"""Find and load run directories (docs/interfaces.md, "Run directories") without guessing.

A run directory is any directory holding ``run.json`` or ``eval/eval_results[_<mode>].json``. Broken or
incomplete runs are reported as problems (one line each), never raised and never patched up.

Execution modes: ``eval/eval_results.json`` is a run's primary evaluation; a run evaluated in several
modes keeps each as ``eval/eval_results_<mode>.json`` (``mode`` a tag such as ``chunk25`` or
``ensemble``; experiments/cells.py and experiments/learn.py write them). ``mode=None`` reads the primary.
"""

from __future__ import annotations

import dataclasses
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from act_iace.user_errors import UserError

RESULT_KEYS = ("model", "task", "seed", "episodes", "stages", "stage_successes", "successes")
MODE_TAG = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


def results_name(mode: str | None = None) -> str:
    """The results file of an execution mode, relative to the run directory (None: the primary one)."""
    if mode is None:
        return "eval/eval_results.json"
    if not MODE_TAG.fullmatch(mode):
        raise ValueError(f"{mode!r} is not a mode tag (letters, digits, '_', '-', '.'; e.g. chunk25)")
    return f"eval/eval_results_{mode}.json"


@dataclass
class EvalResult:
    """The parts of ``eval/eval_results.json`` the table needs, validated."""

    model: str
    task: str
    kind: str  # "async" | "sync" | "anchor" | "unknown"
    seed: int
    checkpoint: str
    episodes: int
    stages: list[str]
    stage_successes: dict[str, int]
    successes: int
    raw: dict[str, Any] = field(repr=False, default_factory=dict)


@dataclass
class RunRecord:
    path: Path
    run: dict[str, Any] | None = None  # run.json
    result: EvalResult | None = None  # eval/eval_results.json, or the file of the mode asked for
    problems: list[str] = field(default_factory=list)
    results_file: str = "eval/eval_results.json"

    @property
    def status(self) -> str | None:
        return None if self.run is None else self.run.get("status")

    @property
    def complete(self) -> bool:
        """Trained to the end and evaluated: what the experiment grid skips."""
        return self.status == "complete" and self.result is not None


def parse_eval_results(data: Any, source: str) -> EvalResult:
    """Validate one eval_results.json document; raises ValueError "<source>: <key>: <problem>"."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: top level: expected a JSON object")
    for key in RESULT_KEYS:
        if key not in data:
            raise ValueError(f"{source}: {key}: missing")
    n = data["episodes"]
    if not isinstance(n, int) or isinstance(n, bool) or n <= 0:
        raise ValueError(f"{source}: episodes: expected a positive integer, got {n!r}")
    stages = data["stages"]
    if not isinstance(stages, list) or not all(isinstance(s, str) for s in stages):
        raise ValueError(f"{source}: stages: expected a list of names")
    counts = data["stage_successes"]
    if not isinstance(counts, dict) or set(counts) != set(stages):
        raise ValueError(f"{source}: stage_successes: keys {sorted(counts)} differ from stages {stages}")
    for name, value in [*counts.items(), ("successes", data["successes"])]:
        if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= n:
            raise ValueError(f"{source}: {name}: expected an integer count in [0, {n}], got {value!r}")
    if not isinstance(data["seed"], int):
        raise ValueError(f"{source}: seed: expected an integer, got {data['seed']!r}")
    return EvalResult(
        model=str(data["model"]),
        task=str(data["task"]),
        kind=str(data.get("kind", "unknown")),
        seed=int(data["seed"]),
        checkpoint=str(data.get("checkpoint", "unknown")),
        episodes=n,
        stages=list(stages),
        stage_successes={k: int(v) for k, v in counts.items()},
        successes=int(data["successes"]),
        raw=data,
    )


def _read_json(path: Path, rec: RunRecord) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        rec.problems.append(f"{path}: unreadable JSON ({e})")
        return None


def load_run(path: str | Path, mode: str | None = None) -> RunRecord:
    """Load one run directory (its results of execution `mode`, see `results_name`); every defect lands
    in ``problems`` instead of raising."""
    path = Path(path)
    rec = RunRecord(path=path, results_file=results_name(mode))
    run_file, res_file = path / "run.json", path / rec.results_file
    if run_file.is_file():
        data = _read_json(run_file, rec)
        if data is not None and not isinstance(data, dict):
            rec.problems.append(f"{run_file}: top level: expected a JSON object")
        elif data is not None:
            rec.run = data
    elif not (path / "policy.json").is_file():  # a checkpoint evaluated on its own has no run.json
        rec.problems.append(f"{run_file}: missing")
    if res_file.is_file():
        data = _read_json(res_file, rec)
        if data is not None:
            try:
                rec.result = parse_eval_results(data, str(res_file))
            except ValueError as e:
                rec.problems.append(str(e))
    if rec.result is not None and rec.run is not None:
        for key in ("model", "task", "seed"):
            if key in rec.run and rec.run[key] != getattr(rec.result, key):
                ours = getattr(rec.result, key)
                rec.problems.append(f"{res_file}: {key}: {ours!r} disagrees with run.json's {rec.run[key]!r}")
                rec.result = None
                break
    return rec


def find_runs(root: str | Path, mode: str | None = None) -> list[RunRecord]:
    """All run directories under ``root`` (recursively), sorted by path, with their `mode` results."""
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: not a directory")
    dirs = {p.parent for p in root.rglob("run.json")}
    dirs |= {p.parent.parent for p in root.rglob("eval/eval_results*.json")}
    return [load_run(d, mode) for d in sorted(dirs)]


def parse_source(text: str) -> tuple[str | None, Path]:
    """A results directory on a command line: ``DIR`` or ``LABEL=DIR`` (a variant label, see `relabel`)."""
    label, sep, directory = text.partition("=")
    if not sep:
        return None, Path(text)
    if not MODE_TAG.fullmatch(label):
        raise ValueError(f"{text}: expected DIR or LABEL=DIR with a label of letters, digits, '_', '-'")
    return label, Path(directory)


def parse_sources(texts: Sequence[str], mode: str | None = None) -> list[tuple[str | None, Path]]:
    """A command line's ``[LABEL=]DIR`` arguments (and its --mode), checked: a UserError names the bad one."""
    try:
        results_name(mode)
    except ValueError as e:
        raise UserError(f"--mode: {e}") from None
    sources = []
    for text in texts:
        try:
            label, directory = parse_source(text)
        except ValueError as e:
            raise UserError(f"results directories: {e}") from None
        if not directory.is_dir():
            raise UserError(f"results directories: {directory}: not a directory")
        sources.append((label, directory))
    return sources


def variant_name(model: str, label: str | None) -> str:
    """The row name of `model` in a labelled results directory: ``iace_split[capmatch]``."""
    return model if label is None else f"{model}[{label}]"


def base_model(name: str) -> str:
    return name.split("[", 1)[0]


def parse_train_seeds(text: str | None) -> frozenset[int] | None:
    """A command line's ``--train-seeds 0,1`` (None: every seed); a UserError names a bad value."""
    if text is None:
        return None
    try:
        seeds = frozenset(int(t) for t in text.split(",") if t.strip())
    except ValueError:
        raise UserError(f"--train-seeds {text!r}: give training seeds as integers, e.g. 0 or 0,1") from None
    if not seeds:
        raise UserError(f"--train-seeds {text!r}: no seed named")
    return seeds


def training_seed(rec: RunRecord) -> int | None:
    """The training seed of a run: its evaluation's, else run.json's (None when neither says)."""
    if rec.result is not None:
        return rec.result.seed
    seed = (rec.run or {}).get("seed")
    return seed if isinstance(seed, int) else None


def load_sources(
    sources: Sequence[tuple[str | None, Path]],
    mode: str | None = None,
    train_seeds: frozenset[int] | None = None,
) -> list[RunRecord]:
    """The runs of several results directories; a labelled directory's models are renamed
    ``<model>[<label>]`` so that a variant (e.g. the capacity-matched IACE) is its own row, not a
    duplicate of the default run of the same (model, task, seed). `train_seeds` keeps only the runs of
    those training seeds (e.g. the seeds every cell has while a grid fills in the next one)."""
    records = []
    for label, root in sources:
        for rec in find_runs(root, mode):
            if train_seeds is not None and training_seed(rec) not in train_seeds:
                continue
            if label is not None and rec.result is not None:
                rec.result = dataclasses.replace(rec.result, model=variant_name(rec.result.model, label))
            records.append(rec)
    return records


def grid_cells(path: Path) -> set[tuple[str, str, int]]:
    """(model, task, seed) of every cell of a grid config's sweep (`hydra.sweeper.params`)."""
    try:
        doc = yaml.safe_load(path.read_text())
        params = doc["hydra"]["sweeper"]["params"]
        lists = [str(params[k]).split(",") for k in ("model", "task", "seed")]
    except (OSError, yaml.YAMLError, KeyError, TypeError) as err:
        raise UserError(
            f"{path}: not a grid config with hydra.sweeper.params model, task and seed ({err})"
        ) from None
    try:
        return {(m.strip(), t.strip(), int(s)) for m in lists[0] for t in lists[1] for s in lists[2]}
    except ValueError as err:
        raise UserError(f"{path}: hydra.sweeper.params.seed: {err}") from None
