"""One cell of a grid (model x task x seed): demos, train, evaluate, export, skipping what is done.

Each cell has a fixed run directory ``<outputs>/<model>_<task>_s<seed>`` so that a rerun finds it without
guessing. The steps run the repository's own entry points (``record.py``, ``train.py``, ``eval.py``) as
subprocesses, which is why this lives in `experiments/` and not in the library (CONTRIBUTING.md §1).

Two kinds of cell:

* ``modes=None`` (`make demo`): train, then one ``eval.py`` call with ``eval_overrides``; done when
  ``run.json`` says complete and ``eval/eval_results.json`` exists.
* ``modes=[...]`` (experiments/grid.py): record the demos if ``demos`` lacks some, train, evaluate
  ``checkpoint`` on ``episodes`` seeds in every execution mode (kept as ``eval/eval_results_<tag>.json``;
  ``eval/eval_results.json`` is the first mode's), of the checkpoint's raw weights and, where asked, of
  their EMA too (``weights=ema``, kept as ``eval/eval_results_<tag>_ema.json``), then copy the small
  outputs (`RESULT_FILES`) to ``<results>/<cell>/``. Done when that holds a valid file of every mode, of
  this cell, of at least ``episodes`` episodes (the layout experiments/learn.py writes too). A trained run
  missing some modes only evaluates those. ``<results>/<cell>/`` always describes one training run: when
  the run here is a different one (run.json's start time and host differ), it is evaluated in every mode
  and replaces it. ``snapshots`` names checkpoints kept along the way (``train.keep_every_steps``:
  ``step_003400``, ...) that are evaluated in every mode too, each kept as
  ``eval/snapshots/<checkpoint>/eval_results_<tag>.json`` (the tables read only ``eval/``'s own files).
  Snapshots need the run's weights: a cell whose results came from another machine keeps what it has.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from act_iace.analysis.runs import load_run, parse_eval_results, results_name
from act_iace.policy.execution import Execution
from act_iace.user_errors import Stopped, UserError

ACTIONS = ("skip", "export", "eval", "resume", "train")
RECORD, TRAIN, EVAL = "record.py", "train.py", "eval.py"  # the entry points a cell runs
# the small outputs a results directory keeps (DESIGN: results are data in the repository; never weights)
RESULT_FILES = ("run.json", "config.yaml", "split.json", "norm_stats.json", "metrics.jsonl", "learn.json",
                "learn.png", "eval/eval_results.json", "eval/eval_results_*.json",
                "eval/snapshots/*/eval_results_*.json")  # fmt: skip


def snapshot_results_name(checkpoint: str, tag: str) -> str:
    """Where a cell keeps a snapshot's results in a mode, relative to its run (or results) directory."""
    return f"eval/snapshots/{checkpoint}/" + results_name(tag).removeprefix("eval/")


def export_results(run: Path, dest: Path) -> list[Path]:
    """Copy the run's small outputs (RESULT_FILES) to `dest`, keeping their relative paths."""
    copied = []
    for pattern in RESULT_FILES:
        for src in sorted(run.glob(pattern)):
            target = dest / src.relative_to(run)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, target)
            copied.append(target)
    return copied


@dataclass(frozen=True)
class EvalMode:
    """One evaluation of eval.py: an `Execution` (``chunk`` with a new chunk every `chunk_steps`, or
    ``ensemble``) of the checkpoint's `weights`: ``raw``, or ``ema``, their average (tag ``<mode>_ema``)."""

    execution: Execution
    weights: str = "raw"

    @classmethod
    def parse(cls, text: str) -> EvalMode:
        """`Execution.parse`: ``chunk:25`` | ``chunk`` (whole chunks) | ``ensemble`` (the profile's k)."""
        try:
            return cls(Execution.parse(text))
        except UserError as e:
            raise UserError(f"eval_modes: {e}") from None

    @property
    def tag(self) -> str:
        tag = self.execution.tag
        return tag if self.weights == "raw" else f"{tag}_{self.weights}"

    def overrides(self) -> list[str]:
        """eval.py's keys for this evaluation; an ensemble keeps the eval profile's k."""
        weights = [] if self.weights == "raw" else [f"weights={self.weights}"]
        if self.execution.mode == "chunk":
            return ["mode=chunk", f"chunk_steps={self.execution.chunk_steps or 'null'}", *weights]
        return ["mode=ensemble", *weights]

    def matches(self, doc: dict[str, Any]) -> bool:
        """Whether an eval_results.json document was executed in this mode (its execution's tag: an
        ensemble of any k), of these weights (a document older than the `weights` field is of the raw
        weights)."""
        if doc.get("weights", "raw") != self.weights:
            return False
        try:
            return Execution.from_dict(doc.get("execution")).tag == self.execution.tag
        except UserError:
            return False


@dataclass(frozen=True)
class Demos:
    """The scripted demonstrations a cell trains on: `episodes` of them in `directory` (record.py)."""

    directory: Path  # as record.py and train.py are given it: relative to `root`, where they run
    episodes: int
    record_args: tuple[str, ...] = ()  # extra record.py overrides, e.g. render_size=[240,320]
    root: Path = Path(".")

    def missing(self) -> int:
        from act_iace.recording import episode_path  # the file name record.py writes

        return sum(not episode_path(self.root / self.directory, i).is_file() for i in range(self.episodes))

    @property
    def summary(self) -> Path:
        """What record.py wrote of them: seeds, demonstrator success, attempts, its config."""
        return self.root / self.directory / "record_summary.json"


@dataclass
class Cell:
    model: str
    task: str
    seed: int
    outputs: Path
    train_overrides: list[str] = field(default_factory=list)  # e.g. ["train=cpu"]
    eval_overrides: list[str] = field(default_factory=list)  # e.g. ["eval=quick"]
    modes: list[EvalMode] | None = None  # None: one eval.py call with eval_overrides (make demo)
    episodes: int = 50  # evaluation episodes per mode (modes only)
    checkpoint: str = "last"  # what each mode evaluates (modes only)
    results: Path | None = None  # export to <results>/<name> (modes only)
    demos: Demos | None = None  # record these first when some are missing; train on them
    commit: bool = False  # git-commit <results>/<name> once it is complete
    # other checkpoints evaluated in every mode (modes only), e.g. step_003400
    snapshots: tuple[str, ...] = ()
    refresh: tuple[str, ...] = ()  # with commit: markdown files whose generated blocks go into that commit

    @property
    def name(self) -> str:
        return f"{self.model}_{self.task}_s{self.seed}"

    @property
    def run_dir(self) -> Path:
        return self.outputs / self.name

    @property
    def results_dir(self) -> Path | None:
        return None if self.results is None else self.results / self.name

    @property
    def snapshot_evals(self) -> list[tuple[str, EvalMode]]:
        """Every (snapshot, mode) evaluation the cell asks for."""
        return [(s, m) for s in self.snapshots for m in self.modes or []]

    @property
    def demos_summary(self) -> Path | None:
        """Where the results keep the record summary of the task's demos: <results>/demos/<task>/."""
        return None if self.results is None else self.results / "demos" / self.task / "record_summary.json"


@dataclass
class Plan:
    action: str  # one of ACTIONS
    record: bool = False  # record the missing demos first
    evaluate: list[EvalMode] = field(default_factory=list)  # modes to evaluate (grid cells)
    snapshots: list[tuple[str, EvalMode]] = field(default_factory=list)  # (checkpoint, mode) evaluated after
    replace: bool = False  # the results directory holds another training run: clear it before export
    restart: bool = False  # a started run with no checkpoint to resume (killed early): clear it, train
    note: str = ""


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def evaluated(directory: Path | None, cell: Cell, snapshot: str | None = None) -> list[str]:
    """Tags of the cell's modes with a valid results file in `directory`: this cell's model, task and
    seed, the checkpoint asked for (`snapshot`'s, when given), executed in that mode, at least
    `cell.episodes` episodes."""
    if directory is None or cell.modes is None:
        return []
    checkpoint = cell.checkpoint if snapshot is None else snapshot
    done = []
    for m in cell.modes:
        name = results_name(m.tag) if snapshot is None else snapshot_results_name(snapshot, m.tag)
        path = directory / name
        doc = _read_json(path)
        try:
            r = parse_eval_results(doc, str(path)) if doc is not None else None
        except ValueError:
            r = None
        if r is None or (r.model, r.task, r.seed) != (cell.model, cell.task, cell.seed):
            continue
        if r.episodes >= cell.episodes and r.checkpoint == checkpoint and m.matches(doc):
            done.append(m.tag)
    return done


def same_training(a: Path, b: Path | None) -> bool:
    """Whether two directories' run.json describe the same training run (start time and host)."""
    ra, rb = _read_json(a / "run.json"), None if b is None else _read_json(b / "run.json")
    if ra is None or rb is None or ra.get("started") is None:
        return False
    return (ra.get("started"), ra.get("host")) == (rb.get("started"), rb.get("host"))


# Overrides that pick how a run computes, not what it trains: `train.amp` only says whether bf16 units are
# used where the CPU has them, so on a CPU without them both values train the same run, and every run.json
# records the precision that ran ("precision"), which the tables and claims show per run. Such a key is
# not a variant: a cell trained with either value stays the cell.
NOT_A_VARIANT = frozenset({"train.amp"})


def override_conflicts(config: dict[str, Any], overrides: Sequence[str]) -> list[str]:
    """The `key=value` overrides whose key the resolved `config` holds with another value (group choices
    such as ``train=cpu``, ``+``/``~`` overrides and the keys of NOT_A_VARIANT are not checked)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    conflicts = []
    for text in overrides:
        ov = parser.parse_override(text)
        if ov.is_add() or ov.is_delete() or ov.is_sweep_override() or ov.key_or_group in NOT_A_VARIANT:
            continue
        node: Any = config
        for part in ov.key_or_group.split("."):
            node = node.get(part, KeyError) if isinstance(node, dict) else KeyError
        if node is KeyError or isinstance(node, dict):
            continue
        want = ov.value()
        if (list(node) if isinstance(node, tuple) else node) != want:
            conflicts.append(f"{ov.key_or_group}={node!r} (asked: {text})")
    return conflicts


def check_variant(cell: Cell, directory: Path) -> None:
    """Refuse a directory trained with other values of the cell's train overrides (e.g. a capacity-matched
    variant run with the default cells' outputs or results): its results are not this cell's."""
    import yaml

    path = directory / "config.yaml"
    if not path.is_file():
        return
    config = yaml.safe_load(path.read_text()) or {}
    conflicts = override_conflicts(config, cell.train_overrides)
    if conflicts:
        raise UserError(
            f"grid {cell.name}: {path} has {'; '.join(conflicts)}; give this variant its own outputs= and "
            "results= directories"
        )


def plan(cell: Cell) -> Plan:
    """What the cell still needs (see the module docstring)."""
    if cell.modes is None:
        return _plan_single(cell)
    res_dir = cell.results_dir
    for directory in (res_dir, cell.run_dir):
        if directory is not None:
            check_variant(cell, directory)
    tags = [m.tag for m in cell.modes]
    in_results = evaluated(res_dir, cell)
    run = _read_json(cell.run_dir / "run.json")
    complete = run is not None and run.get("status") == "complete"
    same = same_training(cell.run_dir, res_dir)
    if res_dir is not None and set(tags) <= set(in_results):
        snaps = _snapshots_todo(cell, res_dir if same else None)
        note = f"{res_dir} has {', '.join(tags)}"
        if not snaps:
            return Plan("skip", note=note)
        if not (same and complete):  # the weights of that training are not here
            missing = ", ".join(sorted({s for s, _ in snaps}))
            return Plan(
                "skip", note=f"{note}; snapshots {missing} not evaluated: that training's run is not here"
            )
        _check_checkpoints(cell, snaps)
        return Plan("eval", snapshots=snaps, note=note)
    replace = res_dir is not None and res_dir.is_dir() and not same  # never mix two trainings' results
    if not complete:
        record = cell.demos is not None and cell.demos.missing() > 0
        action, restart = _start_or_resume(cell, run is not None)
        return Plan(action, record=record, evaluate=list(cell.modes), snapshots=cell.snapshot_evals,
                    replace=replace, restart=restart)  # fmt: skip
    usable = set(evaluated(cell.run_dir, cell)) | (set(in_results) if same else set())
    todo = [m for m in cell.modes if m.tag not in usable]
    snaps = _snapshots_todo(cell, res_dir if same else None)
    if not todo and not snaps:
        return Plan("export" if res_dir is not None else "skip", replace=replace)
    _check_checkpoints(cell, [(cell.checkpoint, m) for m in todo] + snaps)
    return Plan("eval", evaluate=todo, snapshots=snaps, replace=replace)


def _snapshots_todo(cell: Cell, results: Path | None) -> list[tuple[str, EvalMode]]:
    """The (snapshot, mode) evaluations neither the run directory nor `results` (None: not this training's)
    holds yet."""
    todo = []
    for snap in cell.snapshots:
        usable = set(evaluated(cell.run_dir, cell, snap)) | set(evaluated(results, cell, snap))
        todo += [(s, m) for s, m in cell.snapshot_evals if s == snap and m.tag not in usable]
    return todo


def _check_checkpoints(cell: Cell, evals: Sequence[tuple[str, EvalMode]]) -> None:
    """Refuse (checkpoint, mode) evaluations whose checkpoint the trained run does not have."""
    for name in dict.fromkeys(c for c, _ in evals):
        modes = [m for c, m in evals if c == name]
        if not (cell.run_dir / "checkpoints" / name).is_dir():
            keep = " (train.keep_every_steps keeps snapshots)" if name != cell.checkpoint else ""
            raise UserError(
                f"grid {cell.name}: {cell.run_dir} is trained but has no checkpoints/{name}{keep} to "
                f"evaluate {', '.join(dict.fromkeys(m.tag for m in modes))}; remove the run directory to "
                "train the cell again"
            )


def _plan_single(cell: Cell) -> Plan:
    """`make demo`'s cell: skip (trained and evaluated), eval, resume (a started run), train."""
    if not (cell.run_dir / "run.json").is_file():
        return Plan("train", record=cell.demos is not None and cell.demos.missing() > 0)
    rec = load_run(cell.run_dir)
    if rec.complete:
        return Plan("skip")
    if rec.status == "complete":
        return Plan("eval")
    action, restart = _start_or_resume(cell, True)  # running (killed) or failed
    return Plan(action, restart=restart)


def _start_or_resume(cell: Cell, started: bool) -> tuple[str, bool]:
    """(action, restart) for an unfinished cell: resume from checkpoints/last; a run killed before its
    first checkpoint has nothing to resume (train.py would refuse), so it starts over."""
    if not started:
        return "train", False
    if (cell.run_dir / "checkpoints" / "last").is_dir():
        return "resume", False
    return "train", True


def clear_run_dir(run_dir: Path) -> None:
    """Empty a run directory that has no checkpoint, under its run lock (refused while a live process owns
    it); the lock file itself stays (act_iace.training.run_lock: it is never deleted)."""
    from act_iace.training.run_lock import LOCK_FILE, RunLock

    with RunLock(run_dir):
        for entry in run_dir.iterdir():
            if entry.name == LOCK_FILE:
                continue
            shutil.rmtree(entry) if entry.is_dir() and not entry.is_symlink() else entry.unlink()


def commands(cell: Cell, todo: str | Plan, python: str = sys.executable) -> list[list[str]]:
    """The subprocess command lines of a plan (or of an action, for every mode), run from the repo root."""
    if isinstance(todo, Plan):
        p = todo
    else:
        p = Plan(todo, evaluate=list(cell.modes or []), snapshots=cell.snapshot_evals)
    if p.action not in ACTIONS:
        raise ValueError(f"grid: unknown action {p.action!r}; known: {', '.join(ACTIONS)}")
    run_dir = str(cell.run_dir)
    cmds = []
    if p.record and cell.demos is not None:
        d = cell.demos
        cmds.append([python, RECORD, f"task={cell.task}", f"num_episodes={d.episodes}",
                     f"out_dir={d.directory}", *d.record_args])  # fmt: skip
    train = [python, TRAIN, f"model={cell.model}", f"task={cell.task}", f"seed={cell.seed}"]
    train += cell.train_overrides
    if cell.demos is not None:
        train.append(f"task.dataset_dir={cell.demos.directory}")
    train.append(f"hydra.run.dir={run_dir}")
    if p.action == "train":
        cmds.append(train)
    elif p.action == "resume":
        cmds.append([*train, f"resume={run_dir}"])
    if p.action in ("skip", "export"):
        return cmds
    if cell.modes is None:
        return [*cmds, [python, EVAL, f"run_dir={run_dir}", *cell.eval_overrides]]
    for checkpoint, m in [(cell.checkpoint, m) for m in p.evaluate] + p.snapshots:
        head = [
            python,
            EVAL,
            f"run_dir={run_dir}",
            f"checkpoint={checkpoint}",
            f"episodes={cell.episodes}",
        ]
        cmds.append([*head, *m.overrides(), "fresh=true", *cell.eval_overrides])
    return cmds


def keep_mode(run_dir: Path, mode: EvalMode, snapshot: str | None = None) -> Path:
    """After eval.py in `mode`: keep its eval_results.json as eval_results_<tag>.json, or a snapshot's
    as eval/snapshots/<snapshot>/eval_results_<tag>.json (eval.py overwrites eval_results.json and
    episodes.jsonl on every call)."""
    src = run_dir / results_name()
    kept = run_dir / (
        results_name(mode.tag) if snapshot is None else snapshot_results_name(snapshot, mode.tag)
    )
    doc = _read_json(src)
    if doc is None or not mode.matches(doc):
        found = None if doc is None else doc.get("execution")
        raise UserError(f"{src}: not the results of a {mode.tag} evaluation (execution: {found})")
    if snapshot is not None and doc.get("checkpoint") != snapshot:
        raise UserError(f"{src}: the results of checkpoint {doc.get('checkpoint')}, not of {snapshot}")
    kept.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(src, kept)
    return kept


def set_primary(directory: Path, cell: Cell) -> None:
    """eval/eval_results.json := the first mode's results (what the table reads without --mode)."""
    primary = directory / results_name(cell.modes[0].tag)
    if primary.is_file():
        shutil.copyfile(primary, directory / results_name())


def export(cell: Cell, replace: bool) -> list[Path]:
    """Copy the run's small outputs to the results directory; `replace` first removes what an earlier,
    different training run left there."""
    dest = cell.results_dir
    assert dest is not None
    if replace:
        for pattern in RESULT_FILES:
            for old in dest.glob(pattern):
                old.unlink()
    copied = export_results(cell.run_dir, dest)
    set_primary(dest, cell)
    kept = cell.demos_summary
    if cell.demos is not None and kept is not None and cell.demos.summary.is_file():
        kept.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(cell.demos.summary, kept)  # the same file for every cell of the task
        copied.append(kept)
    return copied


def _uncommitted(repo_root: Path, path: str) -> bool:
    git = ["git", "-C", str(repo_root), "status", "--porcelain", "--", path]
    return bool(subprocess.run(git, check=True, capture_output=True, text=True).stdout.strip())


def refresh_docs(cell: Cell, repo_root: Path, log: Callable[[str], None] = print) -> list[str]:
    """Rebuild the generated blocks of `cell.refresh` (act_iace/analysis/refresh.py) from the results as
    they are now; returns the files that changed. A file with uncommitted changes of its own is left alone
    (the cell's commit would take them too), and a file whose blocks cannot be rebuilt is logged, not
    raised: hours of training are not lost to a broken marker."""
    from act_iace.analysis.refresh import refresh_file

    changed = []
    for name in cell.refresh:
        if _uncommitted(repo_root, name):
            log(f"  {name} has uncommitted changes: its generated blocks are left as they are "
                f"(python -m act_iace.analysis.refresh {name})")  # fmt: skip
            continue
        try:
            with contextlib.chdir(repo_root):  # the blocks' commands name paths from the repository root
                stale = refresh_file(Path(name))
        except UserError as e:
            log(f"  {name}: generated blocks not rebuilt: {e}")
            continue
        if stale:
            changed.append(name)
            log(f"  rebuilt {len(stale)} generated block(s) of {name}")
    return changed


def commit_results(cell: Cell, repo_root: Path, log: Callable[[str], None] = print) -> bool:
    """git-commit the cell's results directory (``git commit -- <path>``), with the files of `cell.refresh`
    whose generated blocks it changed; False when the results are unchanged."""
    assert cell.results_dir is not None
    try:
        rel = cell.results_dir.resolve().relative_to(repo_root.resolve())
    except ValueError:
        raise UserError(
            f"commit=true: results {cell.results} is outside the repository {repo_root}"
        ) from None
    git = ["git", "-C", str(repo_root)]
    status = subprocess.run([*git, "status", "--porcelain", "--", str(rel)], check=True, capture_output=True,
                            text=True).stdout  # fmt: skip
    if not status.strip():
        return False
    tags = ", ".join(m.tag for m in cell.modes or [])
    paths = [str(rel)]
    if cell.demos_summary is not None and cell.demos_summary.is_file():
        summary = str(cell.demos_summary.resolve().relative_to(repo_root.resolve()))
        if _uncommitted(repo_root, summary):  # new (the task's first cell) or re-recorded
            paths.append(summary)
    docs = refresh_docs(cell, repo_root, log)
    paths += docs
    message = f"results: {rel} ({tags})" + (f"; rebuilt {', '.join(docs)}" if docs else "")
    subprocess.run([*git, "add", "--", *paths], check=True)
    subprocess.run([*git, "commit", "-q", "-m", message, "--", *paths], check=True)
    log(f"  committed {' '.join(paths)}")
    return True


class _DemoLock:
    """An exclusive flock on `<demos>.lock`, so that two cells of one task (a parallel launcher) do not
    record into the same directory at once; the second finds the episodes recorded when it gets it."""

    def __init__(self, directory: Path) -> None:
        self.path = directory.with_name(directory.name + ".lock")

    def __enter__(self) -> _DemoLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        fcntl.flock(self.fd, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc: object) -> None:
        os.close(self.fd)  # releases the lock


def describe(cell: Cell, p: Plan) -> str:
    parts = [p.note] if p.note else []
    if p.restart:
        parts.append(f"{cell.run_dir} stopped before its first checkpoint: cleared, trained from the start")
    if p.record and cell.demos is not None:
        parts.append(
            f"record {cell.demos.missing()} of {cell.demos.episodes} demos into {cell.demos.directory}"
        )
    if p.evaluate:
        parts.append(f"evaluate {', '.join(m.tag for m in p.evaluate)} on {cell.episodes} episodes")
    if p.snapshots:
        snaps = ", ".join(dict.fromkeys(s for s, _ in p.snapshots))
        parts.append(f"evaluate snapshots {snaps} ({len(p.snapshots)} evaluations)")
    if p.action in ("export", "eval", "resume", "train") and cell.results_dir is not None:
        parts.append(f"{'replace' if p.replace else 'export to'} {cell.results_dir}")
    detail = f" ({'; '.join(parts)})" if parts else f" ({cell.run_dir})"
    return f"grid {cell.model}/{cell.task}/s{cell.seed}: {p.action}{detail}"


# what a stop of the grid passes on to its step: a closed terminal (SIGHUP) stops it as a SIGTERM does
FORWARDED = {signal.SIGTERM: signal.SIGTERM, signal.SIGINT: signal.SIGINT, signal.SIGHUP: signal.SIGTERM}


def run_step(cmd: Sequence[str], cwd: Path) -> None:
    """`subprocess.run(cmd, cwd=cwd, check=True)`, but a SIGTERM, Ctrl-C or SIGHUP given to this process
    is passed on to the step and the step is waited for, so that `train.py` saves the step it is on
    (act_iace/training/stop.py) instead of being killed a moment later (what `subprocess.run` does on
    KeyboardInterrupt); then `Stopped` ends the sweep with 128 + the signal. The step runs in its own
    session, so a terminal's Ctrl-C reaches it once, through us; a second signal is passed on too (the
    step then stops at once). A signal this process ignores (`nohup`: SIGHUP) stays ignored."""
    proc = subprocess.Popen(list(cmd), cwd=cwd, start_new_session=True)
    received: list[int] = []

    def forward(signum: int, frame: object) -> None:
        received.append(signum)
        with contextlib.suppress(ProcessLookupError):
            proc.send_signal(FORWARDED[signum])

    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for s in FORWARDED:
            if signal.getsignal(s) is not signal.SIG_IGN:
                previous[s] = signal.signal(s, forward)
    try:
        code = proc.wait()
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)
        if proc.poll() is None:  # an error of our own while waiting: leave no step behind
            proc.kill()
            proc.wait()
    if received:
        name = signal.Signals(received[0]).name
        raise Stopped(
            f"stopped by {name} (passed on to {Path(cmd[1]).name}, which exited with {code}); rerun the "
            f"same command to continue",
            exit_code=128 + received[0],
        )
    if code != 0:
        raise subprocess.CalledProcessError(code, list(cmd))


def run_cell(cell: Cell, repo_root: Path, dry_run: bool = False, log: Callable[[str], None] = print) -> str:
    """Plan and run one cell; returns the action taken. A failing step raises CalledProcessError."""
    p = plan(cell)
    log(describe(cell, p))
    cmds = commands(cell, p)
    evals = iter([(m, None) for m in p.evaluate] + [(m, s) for s, m in p.snapshots])
    if p.restart and not dry_run:
        clear_run_dir(cell.run_dir)
    for cmd in cmds:
        log("  $ " + shlex.join(cmd))
        if dry_run:
            continue
        if cmd[1] == RECORD:
            with _DemoLock(cell.demos.root / cell.demos.directory):
                if cell.demos.missing():  # another cell may have recorded them meanwhile
                    run_step(cmd, repo_root)
            continue
        run_step(cmd, repo_root)
        if cmd[1] == EVAL and cell.modes is not None:
            keep_mode(cell.run_dir, *next(evals))
    if dry_run or cell.modes is None:
        return p.action
    if p.action != "skip":
        set_primary(cell.run_dir, cell)
        if cell.results_dir is not None:
            export(cell, p.replace)
            log(f"  exported to {cell.results_dir}")
    if cell.commit and cell.results_dir is not None:
        commit_results(cell, repo_root, log)
    return p.action


def parse_list(value: str | Sequence[str]) -> list[str]:
    """``"a,b"`` or ``["a", "b"]`` -> ``["a", "b"]``."""
    if isinstance(value, str):
        return [v.strip() for v in value.split(",") if v.strip()]
    return [str(v) for v in value]
