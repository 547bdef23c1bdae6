"""pytest set-up: the real LAMMPS of the wheel with the dustagg plugin.

No test is skipped because the plugin or LAMMPS is missing: they fail, so a broken set-up can
never look green. ``pytest.approx`` is replaced by a guard that refuses comparisons its default
absolute tolerance would make vacuous (docs/testing.md, "The approx rule").
"""

import functools
import os
import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "workflows"))
VENV = ROOT / ".venv"
os.environ["LD_LIBRARY_PATH"] = f"{VENV / 'lib'}:{os.environ.get('LD_LIBRARY_PATH', '')}"

#: below this magnitude an expected value needs an explicit ``abs=`` (docs/testing.md)
APPROX_SMALL = 1e-9
DEFAULT_ABS = 1e-12  # pytest.approx's absolute tolerance when abs= is not given
_approx = pytest.approx


def _smallest_magnitude(expected):
    """Smallest |value| among the numbers in ``expected`` (scalar, sequence, mapping, array)."""
    if isinstance(expected, Mapping):
        values = list(expected.values())
    elif isinstance(expected, (str, bytes)):
        return None
    elif isinstance(expected, (list, tuple, set, np.ndarray)):
        values = list(np.ravel(np.asarray(list(expected), dtype=object)))
    else:
        values = [expected]
    mags = [abs(complex(v)) for v in values if isinstance(v, (int, float, complex, np.number))
            and not isinstance(v, bool)]
    return min(mags) if mags else None


@functools.wraps(_approx)
def guarded_approx(expected, rel=None, abs=None, nan_ok=False):
    """``pytest.approx`` that refuses an expected value smaller than APPROX_SMALL in magnitude
    without an explicit ``abs=``: pytest's default absolute tolerance (1e-12) would accept any
    SI energy (1e-15..1e-18 J) or torque, so such an assertion could never fail."""
    if abs is None:
        small = _smallest_magnitude(expected)
        if small is not None and small < APPROX_SMALL:
            raise ValueError(
                f"pytest.approx({expected!r}): expected magnitude {small:.3e} is below "
                f"{APPROX_SMALL:g} and no abs= was given; pytest's default abs=1e-12 would make "
                "this assertion pass for any value. Compare a quantity normalised by its "
                "physical scale (F_c delta_c, k crit^2, ...) or pass an explicit abs= "
                "(abs=0 for a purely relative check). See docs/testing.md.")
        # a small (SI-sized) value with a tight rel: the default abs would silently replace it
        if (small is not None and rel is not None and 0 < small < 1e-3
                and rel * small < DEFAULT_ABS):
            raise ValueError(
                f"pytest.approx({expected!r}, rel={rel!r}): the relative tolerance "
                f"{rel * small:.3e} is below pytest's default abs={DEFAULT_ABS:g}, which would "
                "silently replace it; normalise the compared quantity or pass abs= "
                "(abs=0 for a purely relative check). See docs/testing.md.")
    return _approx(expected, rel=rel, abs=abs, nan_ok=nan_ok)


pytest.approx = guarded_approx


@pytest.fixture(scope="session")
def plugin():
    from dustagg.plugin import plugin_file

    return plugin_file()  # raises with instructions when the plugin is not built


@pytest.fixture
def lmp(plugin):
    """A fresh LAMMPS instance with the plugin loaded, closed after the test."""
    from dustagg.plugin import new_lammps

    inst = new_lammps()
    yield inst
    inst.close()


def lmp_exe():
    return str(VENV / "bin" / "lmp")


def mpirun_exe():
    return str(VENV / "bin" / "mpirun")


def run_slurm_array(script, env, timeout):
    """Submit a SLURM array script with sbatch to the ``express`` partition of
    scripts/start_slurm.sh and wait until its job has left the queue (scancel and fail after
    `timeout` seconds). Returns the job id. Express jobs have CPUs of their own beside the
    default partition's, so they do not queue behind a campaign running on the same node."""
    import subprocess
    import time

    sub = subprocess.run(["sbatch", "--parsable", "--partition=express", str(script)],
                         capture_output=True, text=True, env=env, timeout=30)
    assert sub.returncode == 0, sub.stderr
    job = sub.stdout.strip().split(";")[0]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        q = subprocess.run(["squeue", "-h", "-j", job], capture_output=True, text=True)
        if not q.stdout.strip():
            return job
        time.sleep(1)
    subprocess.run(["scancel", job])
    pytest.fail(f"SLURM array job {job} did not finish in {timeout} s")


def write_agitated_bpca(path, n, r0, seed, velocity_seed, speed=0.1):
    """A BPCA of ``n`` monomers (dustagg builder, ``seed``) whose monomers get random
    velocities of ~``speed`` m/s (zero mean), written to ``path`` by LAMMPS' own write_data
    (SI units, 0.6 um silica density); returns ``path``. Shared by the pair tests that compare
    runs of one agitated aggregate (ranks, newton, restarts, threads)."""
    from dustagg.aggregates.builders import build_bpca
    from dustagg.plugin import new_lammps

    agg = build_bpca(n, r0=r0, seed=seed)
    vel = np.random.default_rng(velocity_seed).normal(0.0, speed, size=(n, 3))
    vel -= vel.mean(axis=0)
    lo, hi = agg.positions.min(axis=0) - 4 * r0, agg.positions.max(axis=0) + 4 * r0
    lmp = new_lammps()
    try:
        for c in ["units si", "atom_style sphere", "atom_modify map array",
                  f"region box block {lo[0]} {hi[0]} {lo[1]} {hi[1]} {lo[2]} {hi[2]}",
                  "create_box 1 box"]:
            lmp.command(c)
        lmp.create_atoms(n, list(range(1, n + 1)), [1] * n, agg.positions.ravel().tolist(),
                         vel.ravel().tolist())
        lmp.command(f"set type 1 diameter {2 * r0}")
        lmp.command("set type 1 density 2650")
        lmp.command(f"write_data {path}")
    finally:
        lmp.close()
    return path


def thermo_rows(log):
    """The thermo rows of the last run in a LAMMPS log file, as dicts keyed by column name."""
    lines = Path(log).read_text().splitlines()
    head = [i for i, l in enumerate(lines) if l.split()[:2] == ["Step", "Time"]][-1]
    rows = [l for l in lines[head + 1:] if l.split() and l.split()[0].isdigit()]
    return [dict(zip(lines[head].split(), map(float, r.split()))) for r in rows]
