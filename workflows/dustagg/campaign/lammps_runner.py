"""The campaign runner that simulates a collision with LAMMPS and the dustagg plugin.

``LammpsRunner(...)(run_dir, statepoint, progress) -> CollisionRecord`` (the interface of
:mod:`dustagg.campaign.campaign`):

1. :func:`~dustagg.campaign.placement.collision_setup` places the two aggregates just out of
   contact (surface gap ``numerical.gap_r0`` r0) and writes ``collision.data``
   (``setup.json`` describes it). A geometric miss (the straight paths never bring any two
   monomers into contact) is recorded at once, without LAMMPS.
2. The deck ``inputs/aggregate_collision.in`` runs in *chunks* of ``check_periods`` normal
   pair periods: the first from ``collision.data``, every later one from the previous
   chunk's restart file. Each chunk writes ``chunks/NNNNNN.restart``, ``.final.dump``
   (atoms), ``.contacts.dump`` (the contact list of ``compute jkr/dt/local`` at the end),
   ``.energies`` (the ten channels of ``compute jkr/dt/energy``, ke, rot, pe) and a log; the
   restart is recorded with ``progress.checkpoint`` (so a killed run resumes from the last
   finished chunk) and the command line of the chunk is in ``chunks/NNNNNN.cmd`` (runnable
   by hand). The chunk's dt is the deck's, with ``vmax`` adapted to the fastest approach
   speed of monomer pairs that can still touch (``adapt_dt``).
3. After each chunk the stop criterion (:class:`StopCriterion`, the rule in
   docs/campaigns.md; the pieces in :mod:`dustagg.campaign.settle`) is checked:

   * **settled** -- the aggregates have touched, the partition of the big fragments (at least
     ``quiet_min_monomers``) has not changed for ``settle_periods`` with at most
     ``accretion_tol`` N monomers exchanged with small fragments, no two big fragments meet
     within the horizon on straight lines and those exchanged plus the monomers of small
     fragments are on their way to an encounter (encounters after the horizon are counted
     apart and flagged);
   * **miss** -- they never touched (no contact between 1 and 2, no breaking energy) and have
     passed each other along x;
   * **cap** -- the cap reached (recorded with ``extra.settled = false``).

   Free fragments that nothing can reach within the horizon (spheres growing at the
   fragments' internal speeds, ``removal_rule = reach``; validated on one trajectory by
   benchmarks/validate_stop.py) are recorded in ``removed/NNNNNN.json`` and deleted at the
   start of the next chunk (``remove``); the energy they carry is the budget's "left the
   scene" entry.

4. The record: fragments from the last contact list and atom positions, with the removed
   fragments added
   (:class:`~dustagg.analysis.fragments.Fragments`), dissipated energies per channel from
   ``compute jkr/dt/energy`` (order: elastic normal, roll, slide, twist; dissipated break,
   asperity, damping, roll, slide, twist), via
   :func:`~dustagg.analysis.record.record_from_fragments`.

Engines: :class:`LocalEngine` (the ``lammps`` Python module in this process, optionally on an
MPI sub-communicator) and :class:`MpirunEngine` (``mpirun -np k lmp -in deck``, the venv's).
"""

from __future__ import annotations

import hashlib
import json
import shlex
import shutil
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..analysis import DumpFormatError, Fragments, read_contact_dump, record_from_fragments
from ..analysis.readers import read_atom_frame
from ..atomic import atomic_write_json, atomic_write_text
from ..decks import deck_path, lmp_process
from ..materials import get_material
from ..plugin import code_version
from .statepoint import StatePointError

__all__ = ["RunnerError", "StopCriterion", "LammpsRunner", "LocalEngine", "MpirunEngine",
           "NUMERICAL_DEFAULTS", "numerical_parameters", "read_final_dump", "read_energies",
           "DECK"]

DECK = "aggregate_collision.in"
#: columns of the atom ids in the deck's contact dump (index c_loc[1] c_loc[2] ...)
CONTACT_ID_COLUMNS = (1, 2)

#: numerical parameters of a state point (``statepoint["numerical"]``) and their defaults
NUMERICAL_DEFAULTS = {
    "ndt": 50,               # timesteps per normal pair period (deck variable ndt)
    "gap_r0": 0.02,          # start surface gap / r0
    "relax": "delta0",       # monomer contacts start at the JKR equilibrium ("none": touching)
    "check_periods": 20,     # check the stop criterion every this many pair periods
    "settle_periods": 200,   # no contact made/broken for this long -> settled
    "settle_on": "fragments",  # "contacts": no contact at all made/broken; "fragments": no
                             # change of the fragment partition (contacts within a fragment
                             # may still change: restructuring)
    "max_steps": None,       # cap; None: 3 (R_out,1 + R_out,2)/dv + horizon + 20 settle
                             # windows + 4 checks
    "asperity": "default",   # pair_style jkr/dt keywords
    "damping": "default",
    "friction": "on",        # fix rolling/dt (deck variable friction); the deck then takes
                             # dt = min(period/ndt, the fix's recommended dt)
    "newton": "on",
    "min_monomers": 4,       # structure metrics for fragments with at least this many monomers
    "structure_orientations": 64,
    "keep_chunks": 2,        # chunk files kept in chunks/ (older ones are deleted)
    "horizon_crossings": 2.0,  # encounters predicted over this many (R_out,1+R_out,2)/dv
    "quiet_min_monomers": 4,   # quiet judged on fragments of at least this many monomers
    "accretion_tol": 0.01,     # monomers exchanged between small and big fragments in the
                               # quiet window plus those in small fragments still to meet
                               # something within the horizon, as a fraction of N, that
                               # need not be waited for
    "structure_tol": 0.01,   # quiet also needs the largest fragment's (Rg_max/Rg_min)^3 - 1
                             # over the quiet window (a phi_sigma proxy) at most this
    "remove": "on",          # free fragments without predicted encounters leave the run
    "removal_rule": "reach",   # "reach": no fragment can reach it within the horizon with
                               # spheres growing at the internal speeds (docs/campaigns.md);
                               # "paths": only the straight paths of the enclosing spheres
                               # (skips encounters: benchmarks/validate_stop.py)
    "adapt_dt": "on",        # vmax (the deltac/vmax cap) from the fastest approach per chunk
    "impact_dt_fraction": 1.0,  # the cap is impact_dt_fraction * deltac/vmax (accuracy
                             # studies of the impact phase; 1: a contact forms at most deltac
                             # past touching)
    "accuracy": "outcome",   # "outcome": dt = period/ndt (T/50: every recorded outcome within
                             # 1 %, docs/accuracy.md); "strict": also at most fix rolling/dt's
                             # recommended dt T_s/50 (= T/115)
}
#: keys of the fragment-level criterion, contradicting settle_on = contacts when given
FRAGMENT_CRITERION_KEYS = ("quiet_min_monomers", "accretion_tol")


class RunnerError(RuntimeError):
    """A LAMMPS run failed or its output cannot be used (message names file / command)."""


def _bad(key, value, rule):
    return StatePointError(f"LammpsRunner: numerical.{key} = {value!r} {rule}")


def numerical_parameters(sp: dict) -> dict:
    """``statepoint["numerical"]`` merged with :data:`NUMERICAL_DEFAULTS`, checked.

    Raises
    ------
    StatePointError
        Unknown key or value out of range (the message names both and what is allowed).
    """
    num = dict(sp.get("numerical") or {})
    unknown = set(num) - set(NUMERICAL_DEFAULTS)
    if unknown:
        raise StatePointError(f"LammpsRunner: unknown numerical parameter(s) {sorted(unknown)}; "
                              f"allowed {sorted(NUMERICAL_DEFAULTS)}")
    out = {**NUMERICAL_DEFAULTS, **num}
    for key, lo in (("ndt", 10), ("min_monomers", 1), ("structure_orientations", 2),
                    ("keep_chunks", 1)):
        v = out[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise _bad(key, v, f"must be an integer >= {lo}")
    for key in ("check_periods", "settle_periods"):
        v = out[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (v > 0):
            raise _bad(key, v, "must be a number > 0 (pair periods)")
    g = out["gap_r0"]
    if isinstance(g, bool) or not isinstance(g, (int, float)) or not (0 < g < 1):
        raise _bad("gap_r0", g, "must be a number in (0, 1) (start gap in monomer radii)")
    m = out["max_steps"]
    if m is not None and (isinstance(m, bool) or not isinstance(m, int) or m < 1):
        raise _bad("max_steps", m, "must be null or an integer >= 1")
    if out["accuracy"] not in ("outcome", "strict"):
        raise _bad("accuracy", out["accuracy"], "must be 'outcome' (dt = period/ndt) or "
                   "'strict' (also at most fix rolling/dt's recommended dt)")
    if out["relax"] not in ("delta0", "none"):
        raise _bad("relax", out["relax"], "must be 'delta0' or 'none'")
    if out["settle_on"] not in ("contacts", "fragments"):
        raise _bad("settle_on", out["settle_on"], "must be 'contacts' or 'fragments'")
    for key in ("newton", "friction", "remove", "adapt_dt"):
        if out[key] not in ("on", "off"):
            raise _bad(key, out[key], "must be 'on' or 'off'")
    f = out["impact_dt_fraction"]
    if isinstance(f, bool) or not isinstance(f, (int, float)) or not (0 < f <= 1):
        raise _bad("impact_dt_fraction", f, "must be a number in (0, 1] (the step cap is this "
                   "fraction of deltac/vmax)")
    h = out["horizon_crossings"]
    if isinstance(h, bool) or not isinstance(h, (int, float)) or not (0 < h <= 1000):
        raise _bad("horizon_crossings", h, "must be a number in (0, 1000] (crossing times "
                   "(R_out,1 + R_out,2)/dv over which encounters are predicted)")
    q = out["quiet_min_monomers"]
    if isinstance(q, bool) or not isinstance(q, int) or q < 1:
        raise _bad("quiet_min_monomers", q, "must be an integer >= 1 (1: every fragment counts)")
    st = out["structure_tol"]
    if isinstance(st, bool) or not isinstance(st, (int, float)) or not (0 < st < 1):
        raise _bad("structure_tol", st, "must be a number in (0, 1) (relative change of the "
                   "largest fragment's Rg^3 over the quiet window)")
    a = out["accretion_tol"]
    if isinstance(a, bool) or not isinstance(a, (int, float)) or not (0 <= a < 0.5):
        raise _bad("accretion_tol", a, "must be a number in [0, 0.5) (fraction of the monomers)")
    if out["removal_rule"] not in ("reach", "paths"):
        raise _bad("removal_rule", out["removal_rule"], "must be 'reach' or 'paths'")
    if "removal_rule" in num and out["remove"] == "off":
        raise _bad("removal_rule", num["removal_rule"], "contradicts remove = 'off' (no "
                   "fragment leaves the run); leave it out or use remove = 'on'")
    if out["settle_on"] == "contacts":
        given = [k for k in FRAGMENT_CRITERION_KEYS if k in num]
        if given:
            raise _bad(given[0], num[given[0]], "contradicts settle_on = 'contacts' (every "
                       "contact must stay unchanged, so no fragment size threshold or "
                       "accretion tolerance applies); leave it out or use settle_on = "
                       "'fragments'")
    if out["check_periods"] > out["settle_periods"]:
        raise _bad("check_periods", out["check_periods"], f"must be <= settle_periods = "
                   f"{out['settle_periods']!r} (the quiet window is checked once per chunk)")
    for key in ("asperity", "damping"):
        v = out[key]
        if not (v == "default" or (not isinstance(v, bool) and isinstance(v, (int, float))
                                   and v >= 0)):
            raise _bad(key, v, "must be 'default' or a number >= 0 (pair_style jkr/dt keyword)")
    return out


@dataclass
class StopCriterion:
    """When a collision's outcome is settled (see module docstring and docs/campaigns.md);
    times in s."""

    chunk_time: float        # check_periods pair periods: one chunk
    settle_time: float       # quiet window
    horizon_time: float      # encounters predicted this far ahead
    max_time: float          # cap (unless max_steps is given)
    max_steps: int | None    # cap in steps (numerical.max_steps)
    settle_on: str = "fragments"
    quiet_min_monomers: int = 4
    accretion_tol: float = 0.01
    structure_tol: float = 0.01

    @classmethod
    def from_numerical(cls, num: dict, period: float, r_out_sum: float, dv: float):
        """The normal pair ``period`` as the deck uses it (:meth:`LammpsRunner.timescales`);
        periods in ``num`` become times."""
        chunk = num["check_periods"] * period
        settle = max(chunk, num["settle_periods"] * period)
        horizon = num["horizon_crossings"] * r_out_sum / dv
        cap = 3.0 * r_out_sum / dv + horizon + 20 * settle + 4 * chunk
        contacts = num["settle_on"] == "contacts"
        return cls(chunk, settle, horizon, cap, num["max_steps"], num["settle_on"],
                   1 if contacts else int(num["quiet_min_monomers"]),
                   0.0 if contacts else float(num["accretion_tol"]),
                   float(num["structure_tol"]))


class LocalEngine:
    """Runs a chunk with the ``lammps`` Python module in this process.

    Parameters
    ----------
    comm : mpi4py communicator, optional
        Communicator of the LAMMPS instance (ensembles); default MPI_COMM_WORLD.
    reuse : bool
        Keep one LAMMPS instance from chunk to chunk (default): before each chunk ``clear``,
        every variable deleted and the chunk's set as ``index`` variables (what ``-var`` does),
        the log switched to the chunk's; so a chunk runs as in a fresh instance (tested: the
        same record bit for bit) without the instance's start-up (~5 ms, a sixth of a small
        collision's per-chunk cost). :meth:`close` (the runner calls it after each collision)
        ends the instance; a failed chunk ends it too.
    """

    name = "local"

    def __init__(self, comm=None, reuse: bool = True):
        self.comm = comm
        self.reuse = reuse
        self._lmp = None

    @property
    def nprocs(self) -> int:
        return 1 if self.comm is None else self.comm.Get_size()

    def command_line(self, variables: dict, log: Path) -> list[str]:
        return [str(Path(sys.prefix) / "bin" / "lmp"), "-in", str(deck_path(DECK)),
                *_var_args(variables), "-log", str(log)]

    def run_chunk(self, variables: dict, log: Path) -> None:
        from ..decks import run_deck

        kept, self._lmp = self._lmp, None  # not reused if this chunk fails
        try:
            lmp = run_deck(DECK, variables, comm=self.comm, log=str(log), lmp=kept)
            lmp.command("log none")  # the chunk's log closed (the runner reads it next)
        except Exception as exc:
            if kept is not None:
                kept.close()
            raise RunnerError(f"LammpsRunner: deck {DECK} failed ({exc}); log {log}") from None
        if self.reuse:
            self._lmp = lmp
        else:
            lmp.close()

    def close(self) -> None:
        """End the kept LAMMPS instance (if any)."""
        if self._lmp is not None:
            lmp, self._lmp = self._lmp, None
            lmp.close()


class MpirunEngine:
    """Runs a chunk as ``mpirun -np k lmp -in deck -var ...`` (the venv's mpirun and lmp,
    ``LD_LIBRARY_PATH`` set to the venv's ``lib``).

    Parameters
    ----------
    np : int
        MPI ranks per chunk.
    mpirun, lmp : str, optional
        Executables (default: the ones next to this Python).
    """

    name = "mpirun"

    def __init__(self, np: int = 2, mpirun: str | None = None, lmp: str | None = None,
                 timeout: float | None = None):
        if isinstance(np, bool) or not isinstance(np, int) or np < 1:
            raise ValueError(f"MpirunEngine: np = {np!r} must be an integer >= 1")
        bindir = Path(sys.prefix) / "bin"
        self.np = np
        self.mpirun = mpirun or str(bindir / "mpirun")
        self.lmp = lmp or str(bindir / "lmp")
        self.timeout = timeout
        for exe in (self.mpirun, self.lmp):
            if not Path(exe).is_file():
                raise FileNotFoundError(f"MpirunEngine: executable {exe} not found (run "
                                        "scripts/setup.sh, or pass mpirun=/lmp=)")

    @property
    def nprocs(self) -> int:
        return self.np

    def command_line(self, variables: dict, log: Path) -> list[str]:
        return [self.mpirun, "-np", str(self.np), self.lmp, "-in", str(deck_path(DECK)),
                *_var_args(variables), "-log", str(log), "-screen", "none"]

    def run_chunk(self, variables: dict, log: Path) -> None:
        cmd = self.command_line(variables, log)
        proc = lmp_process(cmd, capture_output=True, text=True, timeout=self.timeout)
        if proc.returncode != 0:
            tail = _tail(log) or proc.stderr[-2000:] or proc.stdout[-2000:]
            raise RunnerError(f"LammpsRunner: `{shlex.join(cmd)}` exited with "
                              f"{proc.returncode}; last lines:\n{tail}")

    def close(self) -> None:
        """Nothing kept between chunks (each is its own process)."""


def _var_args(variables: dict) -> list[str]:
    out = []
    for k, v in variables.items():
        out += ["-var", str(k), str(v)]
    return out


def _tail(path: Path, n: int = 15) -> str:
    try:
        return "\n".join(Path(path).read_text(errors="replace").splitlines()[-n:])
    except OSError:
        return ""


# ------------------------------------------------------------------------------ outputs
def read_final_dump(path, n_expected: int | None = None) -> dict:
    """Read the deck's final ``write_dump custom`` file (columns id type radius x y z vx vy vz)
    with the package's one checked dump reader (:func:`dustagg.analysis.readers.read_atom_frame`).

    Returns ``{"step", "ids", "radius", "x", "v"}`` sorted by id.

    Raises
    ------
    FileNotFoundError, DumpFormatError
        Missing file; truncated or malformed content, a missing column or lost atoms (the
        message names file and line).
    """
    fr = read_atom_frame(path, required=("id", "type", "radius", "x", "y", "z", "vx", "vy", "vz"),
                         n_expected=n_expected)
    return {"step": fr.step, "ids": fr.ids.astype(np.int64), "radius": fr.radii,
            "x": fr.positions, "v": fr.velocities}


def read_energies(path) -> tuple[int, np.ndarray]:
    """Step and the values written by the deck's final ``print`` (``energies``): the ten
    channels of ``compute jkr/dt/energy``, then ke, rot and pe."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"read_energies: energy file {path} does not exist")
    rows = [ln.split() for ln in path.read_text().splitlines() if ln.strip()]
    if not rows or len(rows[-1]) != 14:
        raise DumpFormatError(f"read_energies: {path}: expected a line 'step e1 ... e10 ke "
                              f"rot pe', got {rows[-1] if rows else 'an empty file'}")
    try:
        return int(rows[-1][0]), np.array([float(x) for x in rows[-1][1:]])
    except ValueError:
        raise DumpFormatError(f"read_energies: {path}: non-numeric values {rows[-1]}") from None


def _pairs_digest(pairs: np.ndarray) -> str:
    p = np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1)
    p = p[np.lexsort((p[:, 1], p[:, 0]))] if len(p) else p
    return hashlib.sha1(np.ascontiguousarray(p).tobytes()).hexdigest()


def _log_timescales(log) -> dict:
    """The last ``dustagg-timescales: dt X period Y deltac Z`` line of a deck log."""
    found = [ln.split() for ln in Path(log).read_text(errors="replace").splitlines()
             if ln.startswith("dustagg-timescales:")]
    if not found or len(found[-1]) < 7:
        raise RunnerError(f"LammpsRunner: deck {DECK} printed no 'dustagg-timescales: dt .. "
                          f"period .. deltac ..' line (log {log})")
    f = found[-1]
    return {"dt": float(f[2]), "period": float(f[4]), "deltac": float(f[6])}


def _log_left(log) -> tuple[float, float]:
    """(before, after) of the deck's ``dustagg-left: before E0 after E1`` line."""
    found = [ln.split() for ln in Path(log).read_text(errors="replace").splitlines()
             if ln.startswith("dustagg-left:")]
    if not found or len(found[-1]) != 5:
        raise RunnerError(f"LammpsRunner: the chunk that removed fragments printed no "
                          f"'dustagg-left: before .. after ..' line (log {log})")
    return float(found[-1][2]), float(found[-1][4])


def _ghosts(removed, now):
    """Centres, velocities, enclosing radii, sizes and internal speeds of the removed
    fragments, moved on their straight lines to time ``now`` (radii grown at U since)."""
    X, V, R, S, U = [], [], [], [], []
    for entry in removed:
        us = entry.get("U") or [0.0] * len(entry["sizes"])  # states written before "reach"
        for Xf, Vf, Rf, Sf, Uf in zip(entry["X"], entry["V"], entry["R"], entry["sizes"], us):
            X.append(np.asarray(Xf) + np.asarray(Vf) * (now - entry["time_s"]))
            V.append(Vf)
            R.append(Rf + Uf * (now - entry["time_s"]))  # its sphere has grown since
            S.append(Sf)
            U.append(Uf)
    if not X:
        return (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64),
                np.zeros(0))
    return (np.array(X), np.array(V, dtype=float), np.array(R), np.array(S, dtype=np.int64),
            np.array(U, dtype=float))


# ------------------------------------------------------------------------------ runner
class LammpsRunner:
    """Campaign runner simulating each collision with LAMMPS (see module docstring).

    Parameters
    ----------
    engine : LocalEngine or MpirunEngine, optional
        How chunks run (default: :class:`LocalEngine` in this process).
    is_root : bool
        False on the non-root ranks of a multi-rank LAMMPS group (they run LAMMPS but write
        no Python-side files).
    log : callable, optional
        ``log(text)`` for per-chunk progress (default: silent).
    until : float, optional
        Run every collision to this simulated time [s] instead of stopping when settled,
        missed or capped (stop reason ``until``, ``extra.settled`` false): the validation of
        the stop (benchmarks/bench_campaign.py --validate).
    """

    def __init__(self, engine=None, is_root: bool = True, log=None, barrier=None,
                 until: float | None = None):
        if until is not None and not (isinstance(until, (int, float)) and until > 0):
            raise ValueError(f"LammpsRunner: until = {until!r} must be a time > 0 [s] or None")
        self.until = until
        self.engine = engine or LocalEngine()
        self.is_root = is_root
        self.log = log or (lambda text: None)
        self.barrier = barrier or (lambda: None)

    # --- state point -> lammps variables
    @staticmethod
    def material_variables(sp: dict) -> dict:
        mat = get_material(sp["material"])
        E = mat.youngs_modulus or 2.0 * (1.0 - mat.nu ** 2) * mat.E_star
        return {"radius": repr(mat.r0), "density": repr(mat.rho), "gamma": repr(mat.gamma),
                "E": repr(float(E)), "nu": repr(mat.nu)}

    @staticmethod
    def deck_variables(sp: dict, num: dict) -> dict:
        """Deck variables of the physics and numerics of a state point (chunk-independent)."""
        return {**LammpsRunner.material_variables(sp), "ndt": num["ndt"], "newton": num["newton"],
                "asperity": num["asperity"], "damping": num["damping"],
                "friction": num["friction"],
                "friction_dt": 1 if num["accuracy"] == "strict" else 0}

    def timescales(self, run_dir: Path, sp: dict, num: dict) -> dict:
        """The deck's timescales and starting energy for this run, from a 0-step run of the
        deck without the vmax cap (it prints them), cached in ``timescales.json``:
        ``dt_rule`` (the deck's dt without the deltac/vmax cap), ``period`` (normal pair
        period), ``deltac`` (critical pull-off distance), ``etot0`` (ke + rot + pe at the
        start) and ``ke0`` (the impact energy). The formulas live in the deck and the plugin
        only."""
        cache = run_dir / "timescales.json"
        keys = ("dt_rule", "period", "deltac", "etot0", "ke0")
        if cache.is_file():
            d = json.loads(cache.read_text())
            if all(k in d for k in keys):
                return d
        probe = run_dir / "probe"
        if self.is_root:
            probe.mkdir(exist_ok=True)
        self.barrier()
        files = {s: probe / f"probe.{s}" for s in ("restart", "dump", "contacts", "energies", "log")}
        variables = {**self.deck_variables(sp, num), "vmax": 0, "nsteps": 0, "start": "data",
                     "data": run_dir / "collision.data", "restart_out": files["restart"],
                     "final": files["dump"], "contacts": files["contacts"],
                     "energies": files["energies"]}
        self.engine.run_chunk(variables, files["log"])
        self.barrier()
        ts = _log_timescales(files["log"])
        _, e = read_energies(files["energies"])
        d = {"dt_rule": ts["dt"], "period": ts["period"], "deltac": ts["deltac"],
             "etot0": float(e[10] + e[11] + e[12] + e[4:10].sum()), "ke0": float(e[10])}
        if self.is_root:
            atomic_write_json(cache, d)
            shutil.rmtree(probe, ignore_errors=True)
        self.barrier()
        return d

    def prepare(self, run_dir: Path, sp: dict):
        """Write (or reuse) ``collision.data`` + ``setup.json``; returns the setup summary."""
        from .placement import collision_setup

        setup_file = run_dir / "setup.json"
        data_file = run_dir / "collision.data"
        if setup_file.is_file() and data_file.is_file():
            return json.loads(setup_file.read_text()), None
        num = numerical_parameters(sp)
        mat = get_material(sp["material"])
        setup = collision_setup(sp, gap=num["gap_r0"] * mat.r0)
        if self.is_root:
            setup.write_data(data_file)
            atomic_write_json(setup_file, setup.summary())
        self.barrier()
        return setup.summary(), setup

    @staticmethod
    def chunk_dt(ts: dict, vmax: float) -> float:
        """The deck's dt for a chunk run with ``vmax`` (the deck's own rule, repeated to size
        the chunk; the dt actually used is read back from the chunk's log)."""
        return ts["dt_rule"] if not vmax > 0 else min(ts["dt_rule"], ts["deltac"] / vmax)

    def __call__(self, run_dir, statepoint, progress):
        try:
            return self._run(run_dir, statepoint, progress)
        finally:
            self.engine.close()  # an engine keeping LAMMPS between chunks ends it here

    def _run(self, run_dir, statepoint, progress):
        run_dir = Path(run_dir)
        t_wall = time.monotonic()
        sp = dict(statepoint)
        num = numerical_parameters(sp)
        mat = get_material(sp["material"])
        summary, setup = self.prepare(run_dir, sp)
        n1, n2 = summary["N1"], summary["N2"]
        base = dict(run_id=run_dir.name, material=sp["material"] if isinstance(
            sp["material"], str) else mat, E_br_convention=sp["E_br_convention"], N1=n1, N2=n2,
            phi_sigma_1=summary["phi_sigma"][0], phi_sigma_2=summary["phi_sigma"][1],
            b_over_bmax=sp["b_over_bmax"], dv=summary["dv"],
            orientation_seed=sp["orientation_seed"])
        if summary["geometric_miss"]:
            return self._geometric_miss(run_dir, sp, num, summary, setup, base, t_wall)
        ts = self.timescales(run_dir, sp, num)
        crit = StopCriterion.from_numerical(num, ts["period"], sum(summary["R_out"]),
                                            summary["dv"])
        chunks = run_dir / "chunks"
        if self.is_root:
            chunks.mkdir(exist_ok=True)
            (run_dir / "removed").mkdir(exist_ok=True)
        self.barrier()
        state = dict((progress.info or {}).get("lammps") or {})
        restart = progress.restart_path() if progress.last_restart else None
        if restart is not None and not restart.is_file():
            raise RunnerError(f"LammpsRunner: run {run_dir.name}: progress.json names restart "
                              f"file {restart}, which does not exist (deleted?); remove "
                              "progress.json's last_restart to start the run over")
        if not state or restart is None or "time" not in state:
            state = {"step": 0, "time": 0.0, "chunk": 0, "touched": False, "last_change": 0,
                     "last_change_time": 0.0, "prev": None, "e_break": None, "ages": {},
                     "exchanged": 0, "removed": [], "pending_delete": None,
                     "vmax": float(summary["dv"]), "dt_range": None, "stop": None,
                     "wall_s": 0.0}
        wall_before = float(state.get("wall_s", 0.0))
        n = n1 + n2
        first = True  # the first chunk of this attempt may fall back to the previous restart
        while True:
            k = state["chunk"] + 1
            stem = chunks / f"{k:06d}"
            files = {s: Path(f"{stem}.{s}") for s in ("restart", "final.dump", "contacts.dump",
                                                       "energies", "log")}
            vmax = (state["vmax"] if num["adapt_dt"] == "on" else float(summary["dv"])) \
                / float(num["impact_dt_fraction"])
            nsteps = max(1, int(round(crit.chunk_time / self.chunk_dt(ts, vmax))))
            variables = {**self.deck_variables(sp, num), "vmax": vmax,
                         "nsteps": nsteps, "every": nsteps, "contacts_end": "yes",
                         "restart_out": files["restart"], "final": files["final.dump"],
                         "contacts": files["contacts.dump"], "energies": files["energies"]}
            pending = state.get("pending_delete")
            if pending:
                variables.update(delete=run_dir / pending["group_file"],
                                 delete_count=pending["n_atoms"])
            if state["step"] == 0:
                variables.update(start="data", data=run_dir / "collision.data")
            else:
                variables.update(start="restart", restart=restart)
            if self.is_root:
                atomic_write_text(Path(f"{stem}.cmd"), "cd " + shlex.quote(str(run_dir)) + " && "
                                  + shlex.join(self.engine.command_line(variables, files["log"]))
                                  + "\n", durable=False)
            try:
                self.engine.run_chunk(variables, files["log"])
            except RunnerError as exc:
                prev = state.get("previous")
                if first and restart is not None and prev and (
                        prev["restart"] is None or (run_dir / prev["restart"]).is_file()):
                    self.log(f"chunk {k} from {restart.name} failed ({str(exc)[:200]}); "
                             "falling back to the previous kept chunk "
                             f"{prev['restart'] or 'collision.data (the start)'}")
                    state, first = prev["state"], False
                    restart = None if prev["restart"] is None else run_dir / prev["restart"]
                    continue
                raise
            first = False
            self.barrier()  # rank 0 of the LAMMPS group has closed the chunk's files
            dt = _log_timescales(files["log"])["dt"]
            before = {k_: v_ for k_, v_ in state.items() if k_ != "previous"}
            state = self._check(run_dir, state, files, crit, n1, n, nsteps * dt, num,
                                summary["density"])
            state["previous"] = (
                {"state": before, "restart": None} if restart is None else
                None if num["keep_chunks"] < 2 else
                {"state": before, "restart": str(Path(restart).relative_to(run_dir))})
            lo, hi = state["dt_range"] or (dt, dt)
            state["dt_range"] = [min(lo, dt), max(hi, dt)]
            restart = files["restart"]
            state["wall_s"] = wall_before + time.monotonic() - t_wall
            if self.is_root:
                progress.checkpoint(restart.relative_to(run_dir), step=state["step"],
                                    lammps=state)
                self._prune(chunks, k - num["keep_chunks"])
            rm = state.get("pending_delete")
            self.log(f"step {state['step']} (t = {state['time']:.3g} s, dt {dt:.3g} s): "
                     f"partition changed at {state['last_change']}, touched "
                     f"{state['touched']}, {state['n_fragments']} fragment(s)"
                     + (f", removing {rm['n_atoms']} monomer(s) in {rm['n_fragments']} "
                        "free fragment(s)" if rm else "")
                     + (f"; waiting for {', '.join(state['waiting'])}"
                        if state.get("waiting") and not state["stop"] else "")
                     + (f" -> {state['stop']}" if state["stop"] else ""))
            if state["stop"]:
                break
        return self._record(run_dir, sp, num, summary, base, state, files, crit, ts, progress)

    def _check(self, run_dir, state, files, crit, n1, n, chunk_time, num, rho):
        """Update the criterion state after a chunk: quiet, encounters, removals, vmax."""
        from .settle import (approach_speed, assess_encounters, big_partition_change,
                             fragment_view, member_digest)

        state = dict(state)
        pending = state.get("pending_delete")
        n_present = n - sum(r["n_atoms"] for r in state["removed"]) - (
            pending["n_atoms"] if pending else 0)
        fin = read_final_dump(files["final.dump"], n_expected=n_present)
        frames = read_contact_dump(files["contacts.dump"], id_columns=CONTACT_ID_COLUMNS)
        if not frames or frames[-1].timestep != fin["step"]:
            raise DumpFormatError(f"LammpsRunner: contact dump {files['contacts.dump']} has no "
                                  f"frame of step {fin['step']} (truncated?)")
        step_e, e = read_energies(files["energies"])
        if step_e != fin["step"]:
            raise DumpFormatError(f"LammpsRunner: energy file {files['energies']} is of step "
                                  f"{step_e}, the atom dump of step {fin['step']}")
        if pending:  # the removal of the previous check happened at the start of this chunk
            left = _log_left(files["log"])
            entry = dict(pending, e_left=left[0] - left[1], e_before=left[0],
                         e_after=left[1])
            state["removed"] = [*state["removed"], entry]
            state["pending_delete"] = None
        ids, pairs, x, v, r = fin["ids"], frames[-1].pairs, fin["x"], fin["v"], fin["radius"]
        e_break = float(e[4])
        fv = fragment_view(ids, pairs, x, v, r ** 3, r)
        state["time"] = float(state["time"]) + chunk_time
        now = state["time"]
        q = crit.quiet_min_monomers
        prev = state.get("prev")
        if crit.settle_on == "contacts":
            digest = _pairs_digest(pairs)
            changed = prev is not None and (digest != prev["pairs"] or
                                            e_break > state["e_break"] * (1 + 1e-9) + 1e-300)
            exchanged = 0
        else:
            digest = None
            changed, exchanged = False, 0
            if prev is None:  # the two aggregates as placed
                prev = {"ids": list(range(1, n + 1)), "labels": [0] * n1 + [1] * (n - n1),
                        "sizes": [n1, n - n1]}
            pid = np.asarray(prev["ids"])
            keep = np.isin(pid, ids)
            plab = np.asarray(prev["labels"])[keep]
            lab = fv.labels[np.searchsorted(ids, pid[keep])]
            changed, exchanged = big_partition_change(plab, lab, prev["sizes"], fv.sizes, q)
        # monomers moved between small and big fragments since the last change: a change
        # once more than accretion_tol N of them
        window = int(state.get("exchanged_window", 0)) + exchanged
        if window > crit.accretion_tol * n:
            changed = True
        if changed:
            state["last_change"], state["last_change_time"] = int(fin["step"]), now
            window = 0
        state["exchanged_window"] = window
        state["exchanged"] = int(state["exchanged"]) + exchanged
        inter = bool(np.any((pairs[:, 0] <= n1) != (pairs[:, 1] <= n1))) if len(pairs) else False
        state["touched"] = bool(state["touched"] or inter or e_break > 0)
        state.update(step=int(fin["step"]), chunk=state["chunk"] + 1, e_break=e_break,
                     n_fragments=int(fv.n) + sum(r["n_fragments"] for r in state["removed"]),
                     prev={"ids": ids.tolist(), "labels": fv.labels.tolist(),
                           "sizes": fv.sizes.tolist(), "pairs": digest})
        # the largest fragment's radius of gyration over the quiet window (restructuring)
        big = fv.labels == 0
        w = (r ** 3)[big]
        xc = (w[:, None] * x[big]).sum(0) / w.sum()
        rg = float(np.sqrt((w * ((x[big] - xc) ** 2).sum(1)).sum() / w.sum()))
        hist = [h for h in state.get("rg_hist", [])
                if h[0] >= now - crit.settle_time - crit.chunk_time * 1.5] + [[now, rg]]
        state["rg_hist"] = hist
        rg_window = [h[1] for h in hist if h[0] >= now - crit.settle_time * (1 + 1e-9)]
        covered = hist[0][0] <= now - crit.settle_time * (1 - 1e-9)
        state["structure_change"] = ((max(rg_window) / min(rg_window)) ** 3 - 1
                                     if min(rg_window) > 0 else 0.0)
        compact = covered and state["structure_change"] <= crit.structure_tol
        # ages of the fragments (same members, same contacts in contacts mode)
        order = np.argsort(fv.labels, kind="stable")
        bounds = np.searchsorted(fv.labels[order], np.arange(fv.n + 1))
        members = [ids[order[bounds[f]:bounds[f + 1]]] for f in range(fv.n)]
        if crit.settle_on == "contacts":
            plab = fv.labels[np.searchsorted(ids, pairs[:, 0])] if len(pairs) else np.zeros(0)
            digests = [member_digest(members[f], pairs[plab == f]) for f in range(fv.n)]
        else:
            digests = [member_digest(members[f]) for f in range(fv.n)]
        old_ages = state.get("ages") or {}
        ages = {d: float(old_ages.get(d, now)) for d in digests}
        state["ages"] = ages
        # encounters: the fragments in the run and the removed ones (straight lines)
        quiet = now - state["last_change_time"] >= crit.settle_time * (1 - 1e-9)
        may_stop = self.until is None and state["touched"] and quiet and compact
        # pairs of small fragments held "about to meet" since (their members' digests)
        held = state.get("held_small") or {}

        def pair_key(i, j):
            return "|".join(sorted((digests[i], digests[j])))

        def overdue(i, j):
            return now - float(held.get(pair_key(i, j), now)) > crit.horizon_time * (1 + 1e-9)

        rep = assess_encounters(fv, crit.horizon_time, q, _ghosts(state["removed"], now),
                                reach=num["removal_rule"] == "reach", receding=may_stop,
                                overdue=overdue)
        state["held_small"] = {pair_key(i, j): float(held.get(pair_key(i, j), now))
                               for i, j in rep.held_small}
        state["late_encounters"] = rep.late
        state["removed_encounters"] = rep.removed_encounters
        state["pending_accretion"] = rep.pending_accretion
        if self.until is not None:  # validation: run to a fixed time, no settled/miss stop
            if now >= self.until * (1 - 1e-9):
                state["stop"] = "until"
        elif state["touched"]:
            traffic = state["exchanged_window"] + rep.pending_accretion
            # what the settled stop still waits for (the chunk's log line names it)
            waiting = []
            if not quiet:
                waiting.append(f"quiet {(now - state['last_change_time']) / crit.settle_time:.0%}"
                               " of the window")
            if not compact:
                waiting.append(f"structure {state['structure_change']:.1%} > "
                               f"{crit.structure_tol:.1%}" if covered else "structure window")
            if rep.big_meet:
                waiting.append("big fragments meet")
            if traffic > crit.accretion_tol * n:
                waiting.append(f"traffic {traffic} > {crit.accretion_tol * n:g} monomers")
            state["waiting"] = waiting
            if not waiting:
                state["stop"] = "settled"
        else:
            a_, b_ = ids <= n1, ids > n1
            if np.min(x[a_, 0] - r[a_]) > np.max(x[b_, 0] + r[b_]):
                state["stop"] = "miss"
        if not state["stop"] and self.until is None:
            over = (state["step"] >= crit.max_steps if crit.max_steps is not None
                    else now >= crit.max_time * (1 - 1e-9))
            if over:
                state["stop"] = "cap"
        if state["stop"]:
            return state
        # free fragments without an encounter within the horizon leave the run
        if num["remove"] == "on" and state["touched"] and fv.n > 1:
            busy = rep.busy
            old = np.array([now - ages[d] >= crit.settle_time * (1 - 1e-9) for d in digests])
            go = ~busy & (old | (fv.sizes == 1))
            go[0] = False  # the largest fragment stays: the run keeps atoms to integrate
            if np.any(go):
                state["pending_delete"] = self._removal(run_dir, state, fin, pairs, fv, members,
                                                        np.flatnonzero(go), num, now, rho)
        # timestep: the fastest approach of monomer pairs that can still meet
        if num["adapt_dt"] == "on":
            keep = np.ones(len(ids), dtype=bool)
            if state.get("pending_delete"):
                keep = ~np.isin(ids, state["pending_delete"]["ids"])
            idx = np.searchsorted(ids, pairs[:, :2]) if len(pairs) else np.zeros((0, 2), int)
            remap = np.cumsum(keep) - 1
            ok = keep[idx].all(axis=1) if len(idx) else np.zeros(0, dtype=bool)
            u = approach_speed(x[keep], v[keep], r[keep], remap[idx[ok]], 2.0 * chunk_time)
            state["vmax"] = float(u)
        return state

    def _removal(self, run_dir, state, fin, pairs, fv, members, frags, num, now, rho):
        """Record the fragments ``frags`` (removed/NNNNNN.json) and write the deck's group
        file; returns the pending-removal entry of the state."""
        from ..analysis.fragments import Fragments
        from .settle import spin

        k = state["chunk"] + 1
        ids, x, v, r = fin["ids"], fin["x"], fin["v"], fin["radius"]
        out, all_ids = [], []
        for f in frags:
            mem = members[f]
            sel = np.searchsorted(ids, mem)
            inside = np.isin(pairs[:, 0], mem) if len(pairs) else np.zeros(0, dtype=bool)
            fp = pairs[inside, :2] if len(pairs) else np.zeros((0, 2), dtype=np.int64)
            m = 4.0 / 3.0 * np.pi * r[sel] ** 3 * rho
            M = float(m.sum())
            X = (m[:, None] * x[sel]).sum(0) / M
            V = (m[:, None] * v[sel]).sum(0) / M
            omega = spin(x[sel], v[sel], m, r[sel])
            st = Fragments(min_monomers=num["min_monomers"],
                           n_orientations=num["structure_orientations"],
                           seed=int(len(mem))).compute(mem, fp, masses=m, positions=x[sel],
                                                       radii=r[sel]).structure
            out.append({"n": int(len(mem)), "mass": M, "ids": mem.tolist(),
                        "pairs": fp.tolist(), "x": x[sel].tolist(), "v": v[sel].tolist(),
                        "radius": r[sel].tolist(), "X": X.tolist(), "V": V.tolist(),
                        "omega": omega.tolist(), "R_enclosing": float(fv.R[f]),
                        "U_internal": float(fv.U[f]),
                        "phi_sigma": st[0]["phi_sigma"] if st else None,
                        "R_out": st[0]["R_out"] if st else None,
                        "E_kin_cm": 0.5 * M * float(V @ V), "time_s": now,
                        "step": int(fin["step"])})
            all_ids.extend(mem.tolist())
        rel = Path("removed") / f"{k:06d}.json"
        grp = Path("chunks") / f"{k:06d}.delete.in"
        if self.is_root:
            atomic_write_json(run_dir / rel, {"time_s": now, "step": int(fin["step"]),
                                              "fragments": out})
            lines = [f"group gone id {' '.join(map(str, all_ids[i:i + 200]))}"
                     for i in range(0, len(all_ids), 200)]
            atomic_write_text(run_dir / grp, "\n".join(lines) + "\n")
        self.barrier()
        return {"file": str(rel), "group_file": str(grp), "n_atoms": len(all_ids),
                "n_fragments": len(frags), "ids": all_ids, "time_s": now,
                "X": [o["X"] for o in out], "V": [o["V"] for o in out],
                "R": [o["R_enclosing"] for o in out], "sizes": [o["n"] for o in out],
                "U": [o["U_internal"] for o in out]}

    @staticmethod
    def _prune(chunks: Path, upto: int):
        for p in chunks.glob("*.*"):
            try:
                if int(p.name.split(".")[0]) <= upto:
                    p.unlink()
            except (ValueError, FileNotFoundError):
                pass

    def _record(self, run_dir, sp, num, summary, base, state, files, crit, ts, progress):
        n = summary["N1"] + summary["N2"]
        n_removed = sum(r["n_atoms"] for r in state["removed"])
        fin = read_final_dump(files["final.dump"], n_expected=n - n_removed)
        pairs = read_contact_dump(files["contacts.dump"], id_columns=CONTACT_ID_COLUMNS)[-1].pairs
        _, e = read_energies(files["energies"])
        ids, x, r = [fin["ids"]], [fin["x"]], [fin["radius"]]
        allpairs = [np.asarray(pairs[:, :2], dtype=np.int64).reshape(-1, 2)]
        removed_frags = []
        for entry in state["removed"]:
            batch = json.loads((run_dir / entry["file"]).read_text())
            for f in batch["fragments"]:
                shift = np.asarray(f["V"]) * (state["time"] - f["time_s"])
                ids.append(np.asarray(f["ids"], dtype=np.int64))
                x.append(np.asarray(f["x"]) + shift)
                r.append(np.asarray(f["radius"]))
                allpairs.append(np.asarray(f["pairs"], dtype=np.int64).reshape(-1, 2))
                removed_frags.append({k: f[k] for k in ("n", "mass", "phi_sigma", "R_out", "X",
                                                         "V", "omega", "E_kin_cm", "time_s",
                                                         "step")})
        ids, x, r = np.concatenate(ids), np.vstack(x), np.concatenate(r)
        order = np.argsort(ids)
        ids, x, r = ids[order], x[order], r[order]
        masses = 4.0 / 3.0 * np.pi * r ** 3 * summary["density"]
        frag = Fragments(min_monomers=num["min_monomers"],
                         n_orientations=num["structure_orientations"],
                         seed=int(sp["orientation_seed"])).compute(
            ids, np.vstack(allpairs), masses=masses, positions=x, radii=r)
        dissipated = dict(zip(("breaking", "asperity", "damping", "rolling", "sliding",
                               "twisting"), map(float, e[4:10])))
        left = float(sum(entry["e_left"] for entry in state["removed"]))
        total = float(e[10] + e[11] + e[12] + e[4:10].sum()) + left
        budget = {"initial": ts["etot0"], "kinetic": float(e[10]), "rotational": float(e[11]),
                  "potential": float(e[12]), "dissipated": float(e[4:10].sum()),
                  "left_the_scene": left, "total": total,
                  "closure": (total - ts["etot0"]) / ts["ke0"]}
        extra = {"stop": state["stop"], "settled": state["stop"] in ("settled", "miss"),
                 "steps": state["step"], "time_s": state["time"],
                 "dt_s": (state["dt_range"] or [None, None])[1],
                 "dt_range_s": state["dt_range"], "chunks": state["chunk"],
                 "last_contact_change_step": state["last_change"],
                 "last_change_time_s": state["last_change_time"],
                 "criterion": asdict(crit), "engine": self.engine.name,
                 "nprocs": self.engine.nprocs, "wall_s": state["wall_s"],
                 "attempts": int(getattr(progress, "attempts", 1) or 1),
                 "late_encounters": state.get("late_encounters"),
                 "removed_encounters": state.get("removed_encounters", 0),
                 "pending_accretion_monomers": state.get("pending_accretion", 0),
                 "exchanged_monomers": state["exchanged"],
                 "structure_change": state.get("structure_change"),
                 "removed": {"fragments": len(removed_frags), "monomers": n_removed,
                             "list": removed_frags},
                 "energy_budget": budget, "code": code_version(),
                 "elastic_final": dict(zip(("normal", "rolling", "sliding", "twisting"),
                                           map(float, e[:4]))),
                 "setup": summary}
        return record_from_fragments(frag, miss=state["stop"] == "miss", dissipated=dissipated,
                                     extra=extra, **base)

    def _geometric_miss(self, run_dir, sp, num, summary, setup, base, t_wall):
        from ..aggregates.metrics import contact_pairs
        from .placement import collision_setup

        if setup is None:
            setup = collision_setup(sp, gap=summary["gap"])
        n1 = setup.n1
        p = [contact_pairs((setup.positions[:n1], setup.radii[:n1])),
             contact_pairs((setup.positions[n1:], setup.radii[n1:])) + n1]
        pairs = np.vstack([q.reshape(-1, 2) for q in p]) + 1
        frag = Fragments(min_monomers=num["min_monomers"],
                         n_orientations=num["structure_orientations"],
                         seed=int(sp["orientation_seed"])).compute(
            setup.ids(), pairs, masses=setup.masses, positions=setup.positions,
            radii=setup.radii)
        extra = {"stop": "geometric miss", "settled": True, "steps": 0, "time_s": 0.0,
                 "engine": "none", "wall_s": time.monotonic() - t_wall, "setup": summary,
                 "code": code_version()}
        return record_from_fragments(frag, miss=True, dissipated={c: 0.0 for c in (
            "breaking", "asperity", "damping", "rolling", "sliding", "twisting")}, extra=extra,
            **base)
