"""Campaign folders, run bookkeeping and the resume logic (no LAMMPS here).

Layout::

    <root>/
      campaign.json                 # optional: the spec the campaign was expanded from
      <id>/                         # one folder per state point, named by statepoint_id
        statepoint.json             # immutable parameters (never rewritten)
        progress.json               # status, attempts, last restart file, timestamps
        result.json                 # the runner's result record (written once, atomically)
        .lock                       # flock()ed while a process works on the run
        ...                         # whatever the runner writes (restart files, dumps)

Every file is written atomically (:mod:`dustagg.atomic`). The order on completion is
``result.json`` first, then ``progress.json`` with status ``done``; a run found with a valid
``result.json`` is finished whatever its progress says, so a kill at any moment loses no
finished result and never causes a finished run to be redone.

Runner interface
----------------
A runner is any callable ``runner(run_dir: Path, statepoint: dict, progress: Progress)``
returning the result record: a :class:`~dustagg.analysis.record.CollisionRecord` or a
JSON-able dict. It may be called on a run that was interrupted before: then
``progress.last_restart`` names the restart file it recorded with
:meth:`Progress.checkpoint` (relative to ``run_dir``), and it should continue from there
(LAMMPS: ``read_restart`` + ``run N upto``). It signals failure by raising; the campaign
records the error and moves on.
"""

from __future__ import annotations

import errno
import fcntl
import itertools
import json
import os
import socket
import sys
import time
import traceback
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from ..atomic import atomic_write_json
from .statepoint import StatePointError, statepoint_id, validate_statepoint

__all__ = ["CampaignError", "RunNotFoundError", "StatePointConflictError", "Progress",
           "RunDir", "Campaign", "expand_grid", "ProgressDisplay", "STATUSES", "RunSummary"]

STATUSES = ("pending", "running", "done", "failed")


class CampaignError(RuntimeError):
    """Campaign bookkeeping error (the message names the folder/file and the rule)."""


class RunNotFoundError(CampaignError, FileNotFoundError):
    """No run folder for the requested id."""


class StatePointConflictError(CampaignError):
    """A run folder holds a different parameter file than the one being written."""


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def _read_json(path: Path, what: str):
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CampaignError(f"{what} {path} is not valid JSON ({exc}); it was not written by "
                            "this code (writes are atomic) -- inspect or remove it") from None


class Progress:
    """The progress record of one run (``progress.json``), saved atomically on every change.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    attempts : int
        How many times a runner was started on this run.
    last_restart : str or None
        Restart file (relative to the run folder) recorded by the runner.
    step : int or None
        Simulation step of that restart.
    created, started, updated, finished : str or None
        ISO-8601 UTC timestamps.
    error : str or None
        Last error message (for ``failed``).
    info : dict
        Free-form runner information.
    """

    FIELDS = ("status", "attempts", "last_restart", "step", "created", "started", "updated",
              "finished", "error", "host", "pid", "info")

    def __init__(self, path: Path, data: Mapping[str, Any] | None = None):
        self.path = Path(path)
        d = dict(data or {})
        self.status = d.get("status", "pending")
        if self.status not in STATUSES:
            raise CampaignError(f"Progress: {self.path} has status {self.status!r}; allowed "
                                f"{list(STATUSES)}")
        self.attempts = int(d.get("attempts", 0))
        self.last_restart = d.get("last_restart")
        self.step = d.get("step")
        self.created = d.get("created") or _now()
        self.started = d.get("started")
        self.updated = d.get("updated")
        self.finished = d.get("finished")
        self.error = d.get("error")
        self.host = d.get("host")
        self.pid = d.get("pid")
        self.info = dict(d.get("info") or {})

    @classmethod
    def load(cls, path: Path) -> "Progress":
        """Read ``progress.json`` (a fresh ``pending`` record if it does not exist)."""
        path = Path(path)
        if not path.exists():
            return cls(path)
        return cls(path, _read_json(path, "progress record"))

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.FIELDS}

    def save(self, durable: bool = True, indent: int | None = 2) -> None:
        """Write the record atomically (updates the ``updated`` timestamp); ``durable=False``
        without the fsyncs (:func:`dustagg.atomic.atomic_write_bytes`); ``indent=None`` on
        one line (json's C encoder: ~10x faster than the indented form, which only the pure
        Python encoder writes)."""
        self.updated = _now()
        atomic_write_json(self.path, self.to_dict(), indent=indent, durable=durable)

    def checkpoint(self, restart_file, step: int | None = None, **info) -> None:
        """Record a restart file the runner has *completely written* (call after writing).

        Parameters
        ----------
        restart_file : path-like
            Relative to the run folder (absolute paths inside it are made relative).
        step : int, optional
            Simulation step of the restart.
        **info
            Extra JSON-able information merged into ``info``.

        Written atomically but not fsync-ed: a runner checkpoints every chunk (a few per
        second for small collisions, where two fsyncs per chunk cost a tenth of the run), and
        the restart files LAMMPS writes are not fsync-ed either; after a crash of the machine
        a resume starts from the checkpoint that reached the disk (or falls back to the
        previous kept chunk when the restart it names did not). On one line (the runner's
        state makes it ~20 kB; indented, its encoding cost ~4 ms per chunk).
        """
        p = Path(restart_file)
        if p.is_absolute():
            try:
                p = p.relative_to(self.path.parent)
            except ValueError:
                raise CampaignError(f"Progress.checkpoint: restart file {p} is outside the run "
                                    f"folder {self.path.parent}") from None
        if not (self.path.parent / p).exists():
            raise CampaignError(f"Progress.checkpoint: restart file {self.path.parent / p} does "
                                "not exist; write it before recording it")
        self.last_restart = str(p)
        self.step = None if step is None else int(step)
        self.info.update(info)
        self.save(durable=False, indent=None)

    def restart_path(self) -> Path | None:
        """Absolute path of :attr:`last_restart`, or None."""
        return None if self.last_restart is None else self.path.parent / self.last_restart


class RunDir:
    """One run folder of a campaign (see module docstring for its files)."""

    def __init__(self, path: Path, statepoint: Mapping[str, Any]):
        self.path = Path(path)
        self.statepoint = dict(statepoint)
        self.id = self.path.name

    @property
    def statepoint_file(self) -> Path:
        return self.path / "statepoint.json"

    @property
    def progress_file(self) -> Path:
        return self.path / "progress.json"

    @property
    def result_file(self) -> Path:
        return self.path / "result.json"

    def progress(self) -> Progress:
        """Current :class:`Progress` (read from disk)."""
        return Progress.load(self.progress_file)

    def has_result(self) -> bool:
        """True if a complete ``result.json`` exists."""
        if not self.result_file.is_file():
            return False
        _read_json(self.result_file, "result record")
        return True

    def result(self) -> dict:
        """The result record (dict)."""
        if not self.result_file.is_file():
            raise CampaignError(f"RunDir.result: run {self.id} has no result yet "
                                f"({self.result_file} missing; status "
                                f"{self.progress().status!r})")
        return _read_json(self.result_file, "result record")

    def status(self) -> str:
        """Status, with a present result counting as ``done``."""
        return "done" if self.has_result() else self.progress().status


def _set_path(d: dict, dotted: str, value):
    keys = dotted.split(".")
    for k in keys[:-1]:
        nxt = d.setdefault(k, {})
        if not isinstance(nxt, dict):
            raise CampaignError(f"expand_grid: cannot set {dotted!r}: {k!r} is not a dict")
        d = nxt
    d[keys[-1]] = value


def expand_grid(spec: Mapping[str, Any]) -> list[dict]:
    """Expand a campaign spec into validated state points.

    Parameters
    ----------
    spec : dict
        ``{"base": {...state point...}, "grid": {key: [values, ...], ...},
        "zip": {key: [values], ...}}``. ``grid`` keys form a Cartesian product, ``zip`` keys
        are varied together (equal lengths), crossed with the grid. Keys may be dotted paths
        into nested dicts (``"numerical.dt"``).

    Returns
    -------
    list of dict
        Validated state points, in a deterministic order, duplicates removed.

    Raises
    ------
    CampaignError, StatePointError
        Malformed spec or any invalid state point (nothing is created on disk).
    """
    if not isinstance(spec, Mapping) or "base" not in spec:
        raise CampaignError("expand_grid: spec must be a dict with a 'base' state point (and "
                            "optional 'grid' / 'zip')")
    unknown = set(spec) - {"base", "grid", "zip", "name", "description"}
    if unknown:
        raise CampaignError(f"expand_grid: unknown spec key(s) {sorted(unknown)}")
    grid = dict(spec.get("grid") or {})
    zipped = dict(spec.get("zip") or {})
    for name, table in (("grid", grid), ("zip", zipped)):
        for k, v in table.items():
            if not isinstance(v, list) or not v:
                raise CampaignError(f"expand_grid: {name}[{k!r}] must be a non-empty list, got "
                                    f"{v!r}")
    lengths = {len(v) for v in zipped.values()}
    if len(lengths) > 1:
        raise CampaignError(f"expand_grid: zip lists have different lengths "
                            f"{ {k: len(v) for k, v in zipped.items()} }")
    zrows = [dict(zip(zipped, vals)) for vals in zip(*zipped.values())] if zipped else [{}]
    gkeys = list(grid)
    out, seen = [], set()
    for gvals in itertools.product(*(grid[k] for k in gkeys)):
        for zr in zrows:
            sp = json.loads(json.dumps(spec["base"]))
            for k, v in itertools.chain(zip(gkeys, gvals), zr.items()):
                _set_path(sp, k, v)
            try:
                sp = validate_statepoint(sp)
            except StatePointError as exc:
                where = {**dict(zip(gkeys, gvals)), **zr}
                raise StatePointError(f"expand_grid: grid point {where}: {exc}") from None
            sid = statepoint_id(sp)
            if sid not in seen:
                seen.add(sid)
                out.append(sp)
    return out


@dataclass
class RunSummary:
    """What :meth:`Campaign.run` did."""

    ran: list = field(default_factory=list)
    resumed: list = field(default_factory=list)
    skipped_done: list = field(default_factory=list)
    skipped_failed: list = field(default_factory=list)
    skipped_locked: list = field(default_factory=list)
    failed: list = field(default_factory=list)

    @property
    def done(self) -> list:
        return [i for i in self.ran + self.resumed if i not in self.failed]


class ProgressDisplay:
    """Prints one line per run event (``stream``: default ``sys.stderr``) and, on a terminal, a
    tqdm bar of the runs finished (done, failed or skipped) below them."""

    _FINISHED = ("done", "FAILED", "skip (done)", "skip (locked)", "skip (failed)")

    def __init__(self, stream=None):
        self.stream = stream
        self.t0 = time.monotonic()
        self.bar = None

    def __call__(self, event: str, index: int, total: int, run_id: str, detail: str = ""):
        from tqdm import tqdm

        stream = self.stream or sys.stderr
        if self.bar is None:
            self.bar = tqdm(total=total, unit="run", file=stream, leave=False,
                            disable=not getattr(stream, "isatty", lambda: False)())
        el = time.monotonic() - self.t0
        self.bar.write(f"[{index + 1:>{len(str(total))}}/{total}] {run_id[:12]} {event:<14}"
                       f"{detail} ({el:.1f} s)", file=stream)
        stream.flush()
        if event in self._FINISHED:
            self.bar.update(1)
            if self.bar.n >= total:
                self.bar.close()


class Campaign:
    """A folder of runs, one per state point (see module docstring).

    Parameters
    ----------
    root : path-like
        Campaign folder (created if missing).
    """

    def __init__(self, root):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)

    # ------------------------------------------------------------------ runs
    def init_run(self, statepoint: Mapping[str, Any]) -> RunDir:
        """Create (or reopen) the run folder of ``statepoint``; returns its :class:`RunDir`.

        Raises
        ------
        StatePointConflictError
            The folder exists with a different ``statepoint.json`` (never overwritten).
        """
        sp = validate_statepoint(statepoint)
        sid = statepoint_id(sp)
        path = self.root / sid
        path.mkdir(exist_ok=True)
        spf = path / "statepoint.json"
        if spf.exists():
            old = _read_json(spf, "parameter file")
            if old != sp:
                raise StatePointConflictError(
                    f"Campaign.init_run: {spf} holds different parameters than state point "
                    f"{sid}; parameter files are immutable -- move the folder away if it is stale"
                )
        else:
            atomic_write_json(spf, sp)
        run = RunDir(path, sp)
        if not run.progress_file.exists():
            Progress(run.progress_file).save()
        return run

    def open_run(self, run_id: str) -> RunDir:
        """Existing run by id.

        Raises
        ------
        RunNotFoundError
            No such folder, or it has no ``statepoint.json``.
        """
        path = self.root / str(run_id)
        spf = path / "statepoint.json"
        if not path.is_dir():
            raise RunNotFoundError(f"Campaign.open_run: no run folder {path} (id {run_id!r}) in "
                                   f"campaign {self.root}")
        if not spf.is_file():
            raise RunNotFoundError(f"Campaign.open_run: run folder {path} has no statepoint.json")
        sp = _read_json(spf, "parameter file")
        if statepoint_id(sp) != path.name:
            raise CampaignError(f"Campaign.open_run: {spf} hashes to {statepoint_id(sp)}, not to "
                                f"its folder name {path.name} (edited by hand?)")
        return RunDir(path, sp)

    def runs(self) -> list[RunDir]:
        """All run folders (sorted by id)."""
        return [self.open_run(p.name) for p in sorted(self.root.iterdir())
                if p.is_dir() and (p / "statepoint.json").is_file()]

    def status_counts(self) -> dict[str, int]:
        """Number of runs per status (a run with a result counts as done)."""
        counts = dict.fromkeys(STATUSES, 0)
        for r in self.runs():
            try:
                counts[r.status()] += 1
            except CampaignError:  # a corrupt result or progress file
                counts["unreadable"] = counts.get("unreadable", 0) + 1
        return counts

    def outcome_counts(self) -> dict[str, int]:
        """Runs per outcome: ``settled`` (a settled outcome after contact), ``missed``
        (geometric or dynamic miss), ``capped`` (stopped at ``max_steps`` unsettled),
        ``failed``, ``unfinished`` (pending or running); a finished record that names no stop
        reason counts as settled unless its ``extra.settled`` is false. A result file that
        cannot be read counts as ``unreadable``."""
        counts = dict.fromkeys(("settled", "missed", "capped", "failed", "unfinished",
                                "unreadable"), 0)
        for r in self.runs():
            try:
                st = r.status()
                ex = (r.result().get("extra") or {}) if st == "done" else {}
            except CampaignError:
                counts["unreadable"] += 1
                continue
            if st == "done":
                stop = str(ex.get("stop") or "")
                if "miss" in stop:
                    counts["missed"] += 1
                elif stop == "cap" or ex.get("settled") is False:
                    counts["capped"] += 1
                else:
                    counts["settled"] += 1
            elif st == "failed":
                counts["failed"] += 1
            else:
                counts["unfinished"] += 1
        return counts

    def results(self) -> list[dict]:
        """Result records of all finished runs."""
        return [r.result() for r in self.runs() if r.has_result()]

    def records(self, errors: list | None = None):
        """Finished results as :class:`~dustagg.analysis.record.CollisionRecord`.

        With ``errors`` (a list), a run whose result cannot be read or is not a valid record
        is left out and ``(run_id, message)`` appended to it, instead of raising."""
        from ..analysis import AnalysisError
        from ..analysis.record import CollisionRecord

        if errors is None:
            return [CollisionRecord.from_dict(d) for d in self.results()]
        out = []
        for r in self.runs():
            try:
                if r.has_result():
                    out.append(CollisionRecord.from_dict(r.result()))
            except (CampaignError, AnalysisError, KeyError, TypeError, ValueError) as exc:
                errors.append((r.id, f"{type(exc).__name__}: {exc}"))
        return out

    # ------------------------------------------------------------------ execution
    def run(self, statepoints: Iterable[Mapping[str, Any]], runner: Callable,
            retry_failed: bool = False, display: Callable | None = None,
            stop_on_error: bool = False) -> RunSummary:
        """Run every state point not yet finished: skip finished, resume interrupted.

        All state points are validated before anything is run, so a bad parameter leaves the
        campaign untouched. Each run is locked with ``flock`` while being worked on, so two
        campaign processes on the same folder do not run the same state point (the lock
        disappears with its process, so a killed run is resumable at once).

        Parameters
        ----------
        statepoints : iterable of dict
            State points (e.g. from :func:`expand_grid`).
        runner : callable
            ``runner(run_dir, statepoint, progress) -> record`` (see module docstring).
        retry_failed : bool
            Re-run runs whose status is ``failed`` (default: skip them).
        display : callable, optional
            ``display(event, index, total, run_id, detail)``, e.g. :class:`ProgressDisplay`.
        stop_on_error : bool
            Re-raise the first runner exception instead of recording it and continuing.

        Returns
        -------
        RunSummary
        """
        sps = [validate_statepoint(sp) for sp in statepoints]
        if not callable(runner):
            raise CampaignError(f"Campaign.run: runner {runner!r} is not callable")
        summary = RunSummary()
        total = len(sps)
        show = display or (lambda *a, **k: None)
        for i, sp in enumerate(sps):
            run = self.init_run(sp)
            try:
                done = run.has_result()
            except CampaignError as exc:  # a corrupt result: report it, go on with the rest
                summary.failed.append(run.id)
                show("FAILED", i, total, run.id, str(exc))
                if stop_on_error:
                    raise
                continue
            if done:
                prog = run.progress()
                if prog.status != "done":  # killed between result and progress: repair
                    prog.status, prog.finished = "done", prog.finished or _now()
                    prog.save()
                summary.skipped_done.append(run.id)
                show("skip (done)", i, total, run.id)
                continue
            lock = _try_lock(run.path / ".lock")
            if lock is None:
                summary.skipped_locked.append(run.id)
                show("skip (locked)", i, total, run.id, "another process runs it")
                continue
            try:
                prog = run.progress()
                if prog.status == "failed" and not retry_failed:
                    summary.skipped_failed.append(run.id)
                    show("skip (failed)", i, total, run.id, prog.error or "")
                    continue
                resumed = prog.status == "running" or prog.last_restart is not None
                prog.status = "running"
                prog.attempts += 1
                prog.started = _now()
                prog.error = None
                prog.host, prog.pid = socket.gethostname(), os.getpid()
                prog.save()
                (summary.resumed if resumed else summary.ran).append(run.id)
                show("resume" if resumed else "start", i, total, run.id,
                     f"from {prog.last_restart}" if resumed and prog.last_restart else "")
                try:
                    result = runner(run.path, dict(sp), prog)
                    record = _as_record_dict(result, run.id)
                    json.dumps(record, allow_nan=False)  # NaN/inf: fail now, not at write
                except Exception as exc:  # the runner failed: record it, keep going
                    prog.status = "failed"
                    prog.error = f"{type(exc).__name__}: {exc}"
                    prog.info["traceback"] = traceback.format_exc(limit=20)
                    prog.save()
                    summary.failed.append(run.id)
                    show("FAILED", i, total, run.id, prog.error)
                    if stop_on_error:
                        raise
                    continue
                atomic_write_json(run.result_file, record)
                prog.status, prog.finished = "done", _now()
                prog.save()
                show("done", i, total, run.id)
            finally:
                _unlock(lock)
        return summary


def _as_record_dict(result, run_id) -> dict:
    if hasattr(result, "to_dict"):
        result = result.to_dict()
    if not isinstance(result, Mapping):
        raise CampaignError(f"Campaign.run: runner returned {type(result).__name__} for run "
                            f"{run_id}; it must return a CollisionRecord or a dict")
    d = dict(result)
    if d.get("run_id", run_id) != run_id:
        raise CampaignError(f"Campaign.run: runner returned a record for run {d['run_id']!r} "
                            f"while running {run_id!r}")
    d["run_id"] = run_id
    return d


def _try_lock(path: Path):
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return None
        raise
    return fd


def _unlock(fd):
    if fd is None:
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)
