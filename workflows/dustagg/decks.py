"""The LAMMPS decks of ``inputs/``, found and run from Python.

The decks are the ones users copy and run with ``lmp -in``; the workflows, the tests and the
benchmarks run the very same files, setting their ``index`` variables (``-var NAME VALUE``).
"""

from __future__ import annotations

import ctypes
import functools
import os
import signal
import subprocess
import sys
from importlib import resources
from pathlib import Path

from .plugin import new_lammps


@functools.lru_cache(maxsize=None)
def deck_path(name: str) -> Path:
    """Path of deck ``name`` (e.g. ``"wall_sticking.in"``) from the package or the source tree
    (found once per name and process: the campaign runner asks for it at every chunk)."""
    # the source tree first (a checkout, editable install), then the copy inside a wheel
    candidates = [Path(__file__).resolve().parents[2] / "inputs" / name,
                  resources.files("dustagg").joinpath("inputs", name)]
    for c in candidates:
        if c.is_file():
            return Path(str(c))
    known = sorted(p.name for p in (Path(__file__).resolve().parents[2] / "inputs").glob("*.in"))
    raise FileNotFoundError(f"dustagg.decks: no deck named {name!r}; known decks: {known}")


def run_deck(name: str, variables: dict | None = None, comm=None, log=None, screen=False,
             lmp=None):
    """Run deck ``name`` with ``variables`` (``{"v": 1.0}`` = ``-var v 1.0``) in a new LAMMPS
    instance that has the plugin loaded; returns the instance (the caller closes it).

    With ``lmp`` (an instance a deck ran in before) the deck runs there instead, as in a new
    one: ``clear``, the instance's warning count reset (LAMMPS suppresses every warning after
    its 100th, and ``clear`` keeps the count: a long campaign's later chunks would log none),
    every variable deleted and ``variables`` defined as ``index`` variables (what ``-var``
    does), the log switched to ``log``; this saves the instance's start-up."""
    vals = {str(k): [str(x) for x in (v if isinstance(v, (list, tuple)) else [v])]
            for k, v in (variables or {}).items()}
    if lmp is None:
        args = [a for k, v in vals.items() for a in ["-var", k, *v]]
        lmp = new_lammps(args=args, comm=comm, log=log, screen=screen)
    else:
        lmp.command("clear")
        lmp.command("thermo_modify warn reset")
        for var in lmp.available_ids("variable"):
            lmp.command(f"variable {var} delete")
        for k, v in vals.items():
            lmp.command(f"variable {k} index " + " ".join(f'"""{x}"""' for x in v))
        lmp.command(f'log """{log}"""' if log else "log none")
    lmp.file(str(deck_path(name)))
    return lmp


def lmp_env() -> dict:
    """This process's environment with the venv's ``lib`` first on ``LD_LIBRARY_PATH`` (the
    LAMMPS wheel's shared libraries), for the venv's ``lmp`` and ``mpirun`` as child processes."""
    env = dict(os.environ)
    lib = str(Path(sys.prefix) / "lib")
    env["LD_LIBRARY_PATH"] = lib + (":" + env["LD_LIBRARY_PATH"]
                                    if env.get("LD_LIBRARY_PATH") else "")
    return env


def _die_with_parent(parent: int):
    """``preexec_fn`` of a child: SIGKILL it when its parent ends (Linux ``PR_SET_PDEATHSIG``),
    so that a killed study leaves no ``lmp`` writing into the files its resume rewrites."""
    def set_signal():
        if sys.platform.startswith("linux"):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # 1: PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the parent ended before the signal was set
            os._exit(1)
    return set_signal


def lmp_process(cmd: list[str], *, wait: bool = True, **kw):
    """Run ``cmd`` (a venv ``lmp`` or ``mpirun`` command line) as a child process that ends with
    this one, in :func:`lmp_env`: ``subprocess.run(cmd, **kw)`` or, with ``wait=False``,
    ``subprocess.Popen(cmd, **kw)``."""
    kw.setdefault("env", lmp_env())
    kw["preexec_fn"] = _die_with_parent(os.getpid())
    return (subprocess.run if wait else subprocess.Popen)(cmd, **kw)
