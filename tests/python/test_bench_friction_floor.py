"""benchmarks/bench_friction_floor.py (docs/friction.md, "The floor of the friction step"): the
driver reads every row friction_floor prints, and refuses bad arguments by name (a short run:
the LAMMPS runs of 20 steps, the floor on the scene's contacts for 2 steps; seconds)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "bench_friction_floor.py"
FLOOR = ROOT / "build" / "dev" / "friction_floor"


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)


@pytest.fixture(scope="module")
def short_run():
    if not FLOOR.is_file():
        pytest.fail(f"{FLOOR} missing: scripts/setup.sh builds it with the kernel tests")
    out = run("--repeats", "1", "--steps", "20", "--floor-steps", "2", "--floor-trials", "1")
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def test_every_layout_and_variant_is_read(short_run):
    table = {}
    for line in short_run.splitlines():
        parts = line.split()
        if parts and parts[0] in ("contiguous", "store", "store-spins", "contact-order"):
            table[parts[0]] = parts[1:]
    assert set(table) == {"contiguous", "store", "store-spins", "contact-order"}
    # product, soa, soa-avx2, commit: numbers where the floor has the row, '-' where not
    assert all(len(v) == 4 for v in table.values())
    for layout, want in (("contiguous", "nnn-"), ("store", "nnnn"), ("store-spins", "-nn-"),
                         ("contact-order", "-nnn")):
        got = "".join("-" if x == "-" else "n" for x in table[layout])
        if "soa-avx2" not in short_run:  # a CPU without AVX2: no such rows
            want = want[:2] + "-" + want[3:]
        assert got == want, (layout, table[layout])
        assert all(float(x) > 0 for x in table[layout] if x != "-")
    assert "budget for 3x (granular/3 - normal):" in short_run
    assert "equal to the plugin's kernels bit for bit" in short_run


def test_bad_arguments_are_named():
    out = run("--repeats", "0")
    assert out.returncode != 0 and "--repeats must be >= 1 (got 0)" in out.stderr
    out = run("--floor", "/nonexistent/friction_floor")
    assert out.returncode != 0 and "--floor /nonexistent/friction_floor: no such executable" in out.stderr
