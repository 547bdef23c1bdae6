"""Launchers of a LAMMPS collision campaign: local, ``mpirun -np k``, mpi4py ensemble, SLURM.

All of them expand the same campaign spec (:func:`~dustagg.campaign.campaign.expand_grid`)
into the same state points and run them through :class:`~dustagg.campaign.campaign.Campaign`
with :class:`~dustagg.campaign.lammps_runner.LammpsRunner`, so finished runs are skipped and
interrupted ones resume from their last restart, whichever launcher started them.

* :func:`run_campaign` -- in this process, each chunk with the ``lammps`` Python module
  (``np=1``) or as ``mpirun -np k lmp`` (``np=k``); ``task_index``/``task_count`` select
  every ``task_count``-th state point (what a SLURM array task runs).
* :func:`run_ensemble` -- under ``mpirun -np P``: COMM_WORLD is split into groups of
  ``ranks_per_group`` ranks, each group runs its share of state points with one
  ``lammps(comm=sub)`` per chunk (closed before the communicator is freed).
* :func:`write_slurm_array` -- a SLURM array script, one array task per share.
"""

from __future__ import annotations

import json
import os
import shlex
import sys
from pathlib import Path

from ..atomic import atomic_write_json, atomic_write_text
from .campaign import Campaign, CampaignError, ProgressDisplay, expand_grid
from .lammps_runner import LammpsRunner, LocalEngine, MpirunEngine, numerical_parameters

__all__ = ["load_spec", "prepare_campaign", "run_campaign", "run_ensemble", "write_slurm_array",
           "select_share"]


def load_spec(spec) -> dict:
    """A campaign spec from a dict or a JSON file (errors name the file)."""
    if isinstance(spec, dict):
        return spec
    path = Path(spec)
    if not path.is_file():
        raise FileNotFoundError(f"campaign spec {path} does not exist")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise CampaignError(f"campaign spec {path} is not valid JSON ({exc})") from None


def prepare_campaign(spec, root) -> tuple[Campaign, list[dict]]:
    """Expand and check every state point (including the runner's numerical parameters)
    *before* anything runs, and save the spec as ``ROOT/campaign.json``."""
    spec = load_spec(spec)
    sps = expand_grid(spec)
    for sp in sps:
        numerical_parameters(sp)
    camp = Campaign(root)
    cfile = camp.root / "campaign.json"
    if not cfile.is_file() or json.loads(cfile.read_text()) != spec:
        atomic_write_json(cfile, spec)
    return camp, sps


def select_share(items, task_index: int = 0, task_count: int = 1) -> list:
    """Every ``task_count``-th item starting at ``task_index``."""
    if not (isinstance(task_count, int) and task_count >= 1):
        raise CampaignError(f"task_count = {task_count!r} must be an integer >= 1")
    if not (isinstance(task_index, int) and 0 <= task_index < task_count):
        raise CampaignError(f"task_index = {task_index!r} must be an integer in "
                            f"[0, {task_count - 1}]")
    return list(items)[task_index::task_count]


def run_campaign(spec, root, np: int = 1, task_index: int = 0, task_count: int = 1,
                 retry_failed: bool = False, verbose: bool = True, stream=None):
    """Run (or resume) a campaign in this process; returns the :class:`RunSummary`."""
    camp, sps = prepare_campaign(spec, root)
    share = select_share(sps, task_index, task_count)
    engine = LocalEngine() if np == 1 else MpirunEngine(np=np)
    out = stream or sys.stderr
    log = (lambda text: print(f"      {text}", file=out, flush=True)) if verbose else None
    return camp.run(share, LammpsRunner(engine=engine, log=log), retry_failed=retry_failed,
                    display=ProgressDisplay(out) if verbose else None)


def run_ensemble(spec, root, ranks_per_group: int = 1, retry_failed: bool = False,
                 verbose: bool = True):
    """Run a campaign as an mpi4py ensemble (call on every rank of ``mpirun -np P``).

    COMM_WORLD is split into ``P / ranks_per_group`` groups; group ``g`` runs state points
    ``g, g + G, ...``. Rank 0 of each group does the bookkeeping; all ranks of the group run
    LAMMPS on the group's communicator. Returns this group's summary on group rank 0, None
    elsewhere.
    """
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    size, rank = world.Get_size(), world.Get_rank()
    if not (isinstance(ranks_per_group, int) and ranks_per_group >= 1
            and size % ranks_per_group == 0):
        raise CampaignError(f"run_ensemble: ranks_per_group = {ranks_per_group!r} must be an "
                            f"integer >= 1 dividing the {size} MPI ranks")
    color = rank // ranks_per_group
    ngroups = size // ranks_per_group
    sub = world.Split(color, rank)
    try:
        if rank == 0:
            camp, sps = prepare_campaign(spec, root)
        world.Barrier()
        if rank != 0:
            camp, sps = Campaign(root), [sp for sp in expand_grid(load_spec(spec))]
        share = select_share(sps, color, ngroups)
        engine = LocalEngine(comm=sub)
        if sub.Get_rank() == 0:
            tag = f"[group {color}/{ngroups}]"
            log = (lambda text: print(f"{tag}   {text}", file=sys.stderr, flush=True)) \
                if verbose else None
            runner = LammpsRunner(engine=engine, log=log)
            if ranks_per_group > 1:
                runner = _LeaderRunner(runner, sub)
            summary = camp.run(share, runner, retry_failed=retry_failed,
                               display=_TaggedDisplay(tag) if verbose else None)
            if ranks_per_group > 1:
                sub.bcast(None, root=0)
            return summary
        _follow(sub, LammpsRunner(engine=engine, is_root=False))
        return None
    finally:
        sub.Barrier()
        sub.Free()  # every LAMMPS instance on `sub` was closed after its collision


class _TaggedDisplay(ProgressDisplay):
    def __init__(self, tag):
        super().__init__()
        self.tag = tag

    def __call__(self, event, index, total, run_id, detail=""):
        print(f"{self.tag} ", end="", file=sys.stderr)
        super().__call__(event, index, total, run_id, detail)


class _FollowerProgress:
    """What a non-root rank of a group needs of the progress record (read-only)."""

    def __init__(self, run_dir, last_restart, info):
        self.path = Path(run_dir) / "progress.json"
        self.last_restart = last_restart
        self.info = info

    def restart_path(self):
        return None if self.last_restart is None else self.path.parent / self.last_restart

    def checkpoint(self, *a, **k):
        pass


class _LeaderRunner:
    """On group rank 0: tell the followers which run to join, then run it with them."""

    def __init__(self, runner, comm):
        self.runner, self.comm = runner, comm
        self.runner.barrier = comm.Barrier

    def __call__(self, run_dir, sp, progress):
        self.comm.bcast((str(run_dir), sp, progress.last_restart, progress.info), root=0)
        return self.runner(run_dir, sp, progress)


def _follow(comm, runner):
    runner.barrier = comm.Barrier
    while True:
        job = comm.bcast(None, root=0)
        if job is None:
            return
        run_dir, sp, last_restart, info = job
        try:
            runner(Path(run_dir), sp, _FollowerProgress(run_dir, last_restart, info))
        except Exception:  # the leader records the failure; stay in step with it
            pass


def write_slurm_array(spec_file, root, tasks: int, np: int = 1, time_limit: str = "01:00:00",
                      partition: str | None = None, extra_sbatch=(), python=None) -> Path:
    """Write ``ROOT/slurm/array.sh``: a SLURM array of ``tasks`` tasks, task ``i`` running
    ``dustagg campaign run SPEC --root ROOT --task-index i --task-count tasks`` (each run
    resumable, so a task killed at its time limit is simply resubmitted)."""
    spec_file = Path(spec_file).resolve()
    prepare_campaign(spec_file, root)  # fail now, not in the queue
    root = Path(root).resolve()
    if not (isinstance(tasks, int) and tasks >= 1):
        raise CampaignError(f"write_slurm_array: tasks = {tasks!r} must be an integer >= 1")
    py = python or sys.executable
    venv = Path(sys.prefix)
    folder = root / "slurm"
    folder.mkdir(parents=True, exist_ok=True)
    lines = ["#!/bin/bash", f"#SBATCH --job-name=dustagg-{root.name}",
             f"#SBATCH --array=0-{tasks - 1}", "#SBATCH --ntasks=1",
             f"#SBATCH --cpus-per-task={np}", f"#SBATCH --time={time_limit}",
             f"#SBATCH --output={folder}/task-%a.out"]
    if partition:
        lines.append(f"#SBATCH --partition={partition}")
    lines += [f"#SBATCH {x}" for x in extra_sbatch]
    lines += ["set -euo pipefail",
              f"export LD_LIBRARY_PATH={shlex.quote(str(venv / 'lib'))}"
              "${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}",
              f"export PYTHONPATH={shlex.quote(str(Path(__file__).resolve().parents[2]))}"
              "${PYTHONPATH:+:$PYTHONPATH}",
              f"exec {shlex.quote(py)} -m dustagg.campaign.cli run {shlex.quote(str(spec_file))} "
              f"--root {shlex.quote(str(root))} --np {np} "
              f"--task-index \"$SLURM_ARRAY_TASK_ID\" --task-count {tasks}", ""]
    path = folder / "array.sh"
    atomic_write_text(path, "\n".join(lines))
    os.chmod(path, 0o755)
    return path
