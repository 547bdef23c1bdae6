"""Shared pieces of the material workflows: material resolution, option checks, the output
folder (CSV per series, PNG, ``meta.json``), laboratory data files and the LAMMPS launcher.

Every workflow writes into one folder: ``<name>.csv`` per measured series, one PNG with the
laboratory reference overlaid and ``meta.json`` (all parameters, seeds, plugin and LAMMPS
versions, wall time).
"""

from __future__ import annotations

import csv
import io
import math
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..atomic import atomic_write_json, atomic_write_text
from ..materials import MATERIALS, contact_scales

DATA = Path(__file__).resolve().parent / "data"


# ------------------------------------------------------------------------------ material
@dataclass(frozen=True)
class Mat:
    """Grain material and size of a material workflow (SI): ``gamma`` [J/m^2], Young's
    modulus ``E`` [Pa], ``nu``, ``rho`` [kg/m^3], radius ``r0`` [m]. E is what the decks and
    ``pair_coeff`` take; E* = E/(2(1-nu^2)) for like grains."""

    name: str
    gamma: float
    E: float
    nu: float
    rho: float
    r0: float

    @property
    def estar(self) -> float:
        return self.E / (2.0 * (1.0 - self.nu ** 2))

    @property
    def mass(self) -> float:
        return 4.0 / 3.0 * math.pi * self.r0 ** 3 * self.rho

    def scales(self, wall: bool = False) -> dict:
        """Contact scales of two grains (or a grain on a wall): R, mu, a0, delta0, deltac, Fc,
        kn, T, ks, ... (:func:`dustagg.materials.contact_scales`)."""
        return contact_scales(self.r0, self.rho, self.gamma, self.estar, self.nu, wall)

    def deck_vars(self) -> dict:
        """The ``-var`` values of the decks' material options."""
        return {"radius": repr(self.r0), "density": repr(self.rho), "gamma": repr(self.gamma),
                "E": repr(self.E), "nu": repr(self.nu)}

    def with_radius(self, r0: float) -> "Mat":
        return Mat(self.name, self.gamma, self.E, self.nu, self.rho, float(r0))

    def to_dict(self) -> dict:
        return {"name": self.name, "gamma": self.gamma, "E": self.E, "nu": self.nu,
                "rho": self.rho, "r0": self.r0, "E_star": self.estar}


def material(name: str = "silica", r0: float | None = None, where: str = "dustagg material"
             ) -> Mat:
    """The :class:`Mat` of preset ``name`` (``dustagg.materials.MATERIALS``) with radius
    ``r0`` (default: the preset's). Unknown names and non-positive radii are errors naming
    the option."""
    if name not in MATERIALS:
        raise ValueError(f"{where}: --material {name!r} is not known; use one of "
                         f"{sorted(MATERIALS)}")
    m = MATERIALS[name]
    E = m.youngs_modulus if m.youngs_modulus else 2.0 * (1.0 - m.nu ** 2) * m.E_star
    r = m.r0 if r0 is None else r0
    check_positive(where, "--r0", r)
    return Mat(name, m.gamma, E, m.nu, m.rho, float(r))


# ------------------------------------------------------------------------------ checks
def check_positive(where: str, option: str, value) -> float:
    """``value`` as a float > 0, or a ValueError naming ``option``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: {option} = {value!r} must be a number > 0") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{where}: {option} = {value!r} must be a finite number > 0")
    return v


def check_int(where: str, option: str, value, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{where}: {option} = {value!r} must be an integer >= {minimum}")
    return int(value)


def check_increasing(where: str, option: str, values) -> list[float]:
    """Positive, strictly increasing numbers (loads, radii, ...)."""
    vals = [check_positive(where, option, v) for v in values]
    if not vals:
        raise ValueError(f"{where}: {option} needs at least one value")
    if any(b <= a for a, b in zip(vals, vals[1:])):
        raise ValueError(f"{where}: {option} = {list(values)} must be strictly increasing")
    return vals


def check_choice(where: str, option: str, value, allowed) -> str:
    if value not in allowed:
        raise ValueError(f"{where}: {option} = {value!r} must be one of {list(allowed)}")
    return value


# ------------------------------------------------------------------------------ output
class Output:
    """The output folder of one workflow run: CSV series, figures and ``meta.json``."""

    def __init__(self, folder, workflow: str, params: dict):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.workflow = workflow
        self.params = params
        self.t0 = time.perf_counter()
        self.extra: dict = {}

    def path(self, name: str) -> Path:
        return self.folder / name

    def write_csv(self, name: str, rows: list[dict], header: str = "") -> Path:
        """``rows`` (dicts with the same keys) as ``name``; ``header`` lines become ``#``
        comments above the column names."""
        buf = io.StringIO()
        for line in header.splitlines():
            buf.write(f"# {line}\n")
        if rows:
            w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
            w.writeheader()
            for r in rows:
                w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in r.items()})
        return atomic_write_text(self.path(name), buf.getvalue())

    def write_meta(self, results: dict | None = None) -> Path:
        meta = {"workflow": self.workflow, "parameters": self.params,
                "results": results or {}, **self.extra,
                "dustagg_version": __version__, "lammps_version": lammps_version(),
                "python": platform.python_version(), "host": platform.node(),
                "wall_time_s": time.perf_counter() - self.t0,
                "command": " ".join(sys.argv)}
        return atomic_write_json(self.path("meta.json"), jsonable(meta))


def jsonable(obj):
    """``obj`` with numpy scalars/arrays as Python numbers/lists and nan/inf as None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def read_csv(path) -> list[dict]:
    """Rows of a CSV written by :meth:`Output.write_csv` (``#`` lines skipped, numbers
    converted)."""
    lines = [l for l in Path(path).read_text().splitlines() if l and not l.startswith("#")]
    rows = []
    for r in csv.DictReader(lines):
        out = {}
        for k, v in r.items():
            try:
                out[k] = float(v)
            except (TypeError, ValueError):
                out[k] = v
        rows.append(out)
    return rows


def lab_data(name: str) -> tuple[list[dict], str]:
    """Laboratory data file ``data/<name>.csv``: (rows, provenance header text)."""
    path = DATA / f"{name}.csv"
    text = path.read_text()
    header = "\n".join(l[2:] for l in text.splitlines() if l.startswith("#"))
    return read_csv(path), header


_LAMMPS_VERSION = None


def lammps_version() -> str | None:
    global _LAMMPS_VERSION
    if _LAMMPS_VERSION is None:
        try:
            from ..plugin import new_lammps
            lmp = new_lammps()
            _LAMMPS_VERSION = str(lmp.version())
            lmp.close()
        except Exception:  # noqa: BLE001 -- the version is informative only
            _LAMMPS_VERSION = "unknown"
    return _LAMMPS_VERSION


# ------------------------------------------------------------------------------ launching
def lmp_command(deck: str, variables: dict, np_ranks: int = 1, log: str | None = None
                ) -> list[str]:
    """Command line running ``inputs/<deck>`` with the venv's ``lmp`` (under the venv's
    ``mpirun -np K`` when ``np_ranks`` > 1)."""
    from ..decks import deck_path

    bindir = Path(sys.prefix) / "bin"
    cmd = [] if np_ranks == 1 else [str(bindir / "mpirun"), "-np", str(np_ranks)]
    cmd += [str(bindir / "lmp"), "-in", str(deck_path(deck)), "-screen", "none",
            "-log", log or "none"]
    for k, v in variables.items():
        cmd += ["-var", str(k), str(v)]
    return cmd


def run_lmp(deck: str, variables: dict, np_ranks: int = 1, log: str | None = None,
            cwd=None) -> None:
    """Run a deck as a separate ``lmp`` process (``mpirun -np np_ranks`` when > 1); a failed
    run raises RuntimeError with the log's last lines."""
    from ..decks import lmp_process

    cmd = lmp_command(deck, variables, np_ranks, log)
    p = lmp_process(cmd, cwd=cwd, capture_output=True, text=True)
    if p.returncode != 0:
        tail = ""
        if log and Path(log).is_file():
            tail = "\n".join(Path(log).read_text().splitlines()[-15:])
        raise RuntimeError(f"{deck} failed (rc {p.returncode}): {' '.join(cmd)}\n{tail}\n"
                           f"{p.stderr[-2000:]}")


def log_grid(lo: float, hi: float, n: int) -> np.ndarray:
    return np.exp(np.linspace(math.log(lo), math.log(hi), n))
