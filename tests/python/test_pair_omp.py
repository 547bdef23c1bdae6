"""pair jkr/dt/omp (the threaded pair, kernels/pair_loop.h PairLoop::run) gives pair jkr/dt's
trajectory, contacts and energy channels: bit for bit on 1 thread, to round-off on 2 (the
threads sum their continuing contacts per block: docs/contact-model.md, "Threads"), the same bit
for bit in every run on 2 threads, through LAMMPS' `-sf omp` suffix (which also swaps fix
nve/sphere for nve/sphere/omp), across a restart written and read by the omp style, and with 2
MPI ranks of 2 threads each.

Scene: a 500-grain BPCA with random monomer velocities (~0.1 m/s) and friction on (fix
rolling/dt, all dofs), so contacts form, break, slide, roll and twist from the first steps;
3000 steps at the deck's dt. "To round-off": after the 3000 steps positions within 1e-10 r0,
velocities within 1e-9 m/s, every energy channel within 1e-9 of the energy scale and the same
number of contacts (measured: 1.4e-13 r0 and 1e-11 m/s at 2 threads).

OMP_WAIT_POLICY=passive: the shared test machine has 2 cores, most of the time busy; spinning
OpenMP threads would make the runs slow there, not different."""

import os
import subprocess

import numpy as np
import pytest

from conftest import lmp_exe, mpirun_exe, thermo_rows
from dustagg.decks import deck_path

N = 500
R0 = 0.6e-6
STEPS = 3000


@pytest.fixture(scope="module")
def agitated(tmp_path_factory):
    """Data file of a BPCA (dustagg builder) whose monomers get random velocities of ~0.1 m/s."""
    from conftest import write_agitated_bpca

    return write_agitated_bpca(tmp_path_factory.mktemp("omp") / "bpca500.data", N, R0, seed=5,
                               velocity_seed=8)


def run(tmp, name, data=None, restart=None, nsteps=STEPS, restart_out=None, extra=(), np_=1):
    """The deck aggregate_collision.in; returns (final dump rows sorted by ID, energies line)."""
    final = tmp / f"{name}.dump"
    energies = tmp / f"{name}.energies"
    cmd = [lmp_exe(), "-in", str(deck_path("aggregate_collision.in")),
           "-log", str(tmp / f"{name}.log"), "-screen", "none", "-var", "nsteps", str(nsteps),
           "-var", "final", str(final), "-var", "energies", str(energies),
           "-var", "every", "500", *extra]
    if np_ > 1:
        cmd = [mpirun_exe(), "-np", str(np_)] + cmd
    if data:
        cmd += ["-var", "data", str(data)]
    if restart:
        cmd += ["-var", "start", "restart", "-var", "restart", str(restart)]
    cmd += ["-var", "restart_out", str(restart_out or tmp / f"{name}.restart")]
    env = dict(os.environ, OMP_NUM_THREADS="1", OMP_WAIT_POLICY="passive")
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp, timeout=600)
    assert proc.returncode == 0, f"{name}: lmp failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    rows = np.loadtxt(final, skiprows=9)
    return rows[np.argsort(rows[:, 0])], energies.read_text().split()


def log_text(tmp, name):
    return (tmp / f"{name}.log").read_text()


def omp(n):
    """The threaded pair with n threads (package omp n)."""
    return ("-var", "pair", "jkr/dt/omp", "-pk", "omp", str(n))


def assert_same(name, got, ref):
    rows, en = got
    rows0, en0 = ref
    assert np.array_equal(rows[:, 0], rows0[:, 0]), f"{name}: atom IDs differ"
    # x (3:6) and v (6:9) as written with %.17g: equal to the last bit
    dx = np.abs(rows[:, 3:6] - rows0[:, 3:6]).max() / R0
    dv = np.abs(rows[:, 6:9] - rows0[:, 6:9]).max()
    assert np.array_equal(rows[:, 3:9], rows0[:, 3:9]), (
        f"{name}: positions differ by {dx:.2e} r0, velocities by {dv:.2e} m/s")
    # step, the ten channels (elastic normal..twist, dissipated break..twist), ke, rot, pe
    assert en == en0, f"{name}: energy channels differ:\n{en}\n{en0}"


def assert_close(name, got, ref, tmp=None, names=None):
    """Agreement to round-off (module docstring); with ``tmp``/``names`` also the same number
    of contacts at the end (the logs' v_ncontact)."""
    rows, en = got
    rows0, en0 = ref
    assert np.array_equal(rows[:, 0], rows0[:, 0]), f"{name}: atom IDs differ"
    dx = np.abs(rows[:, 3:6] - rows0[:, 3:6]).max() / R0
    dv = np.abs(rows[:, 6:9] - rows0[:, 6:9]).max()
    assert dx < 1e-10 and dv < 1e-9, f"{name}: positions differ by {dx:.2e} r0, velocities by {dv:.2e} m/s"
    e, e0 = np.array([float(v) for v in en]), np.array([float(v) for v in en0])
    assert e[0] == e0[0], f"{name}: step {e[0]} vs {e0[0]}"
    scale = np.abs(e0[1:]).max()
    assert np.abs(e[1:] - e0[1:]).max() <= 1e-9 * scale, (
        f"{name}: energy channels differ beyond round-off:\n{en}\n{en0}")
    if tmp is not None:
        assert ncontact(tmp, names[0]) == ncontact(tmp, names[1]), f"{name}: contact count"


def ncontact(tmp, name):
    """The last thermo line's v_ncontact of a run's log."""
    return thermo_rows(tmp / f"{name}.log")[-1]["v_ncontact"]


def test_omp_style_equals_serial_at_1_and_2_threads(agitated, tmp_path):
    ref = run(tmp_path, "serial", data=agitated)
    en = [float(v) for v in ref[1]]
    assert en[5] > 0 and en[6] > 0, "contacts broke and formed (break, asperity channels)"
    assert en[8] > 0 and en[9] > 0, "rolling and sliding dissipated"
    runs = {}
    for n in (1, 2):
        got = runs[n] = run(tmp_path, f"omp{n}", data=agitated, extra=omp(n))
        if n == 1:
            assert_same("jkr/dt/omp, 1 thread", got, ref)  # the serial loop itself
        else:
            assert_close(f"jkr/dt/omp, {n} threads", got, ref, tmp_path, (f"omp{n}", "serial"))
        log = log_text(tmp_path, f"omp{n}")
        assert f"1 MPI tasks x {n} OpenMP threads" in log, "the thread count of package omp"
        assert "pair jkr/dt/omp" in log
    # the same 2-thread run again: bit for bit (block sums added in block order)
    assert_same("jkr/dt/omp, 2 threads, second run", run(tmp_path, "omp2b", data=agitated,
                                                           extra=omp(2)), runs[2])
    # the OPENMP package's convention: -sf omp turns the deck's styles into their /omp
    # versions where they exist (pair jkr/dt -> jkr/dt/omp from the plugin, nve/sphere/omp)
    got = run(tmp_path, "sf2", data=agitated, extra=("-pk", "omp", "2", "-sf", "omp"))
    assert "pair jkr/dt/omp" in log_text(tmp_path, "sf2")
    assert_close("-sf omp, 2 threads", got, ref, tmp_path, ("sf2", "serial"))


def test_restart_under_the_omp_style(agitated, tmp_path):
    """A restart written by jkr/dt/omp (2 threads) and continued with it (the style comes back
    from the file) equals the same restart procedure with the serial style; the restart holds
    the contacts (compute jkr/dt energies and the contact count come back)."""
    half = STEPS // 2
    run(tmp_path, "half_serial", data=agitated, nsteps=half)
    run(tmp_path, "half_omp", data=agitated, nsteps=half, extra=omp(2))
    ref = run(tmp_path, "rest_serial", restart=tmp_path / "half_serial.restart", nsteps=half)
    got = run(tmp_path, "rest_omp", restart=tmp_path / "half_omp.restart", nsteps=half,
              extra=("-pk", "omp", "2"))
    log = log_text(tmp_path, "rest_omp")
    assert "pair jkr/dt/omp" in log and "1 MPI tasks x 2 OpenMP threads" in log
    assert_close("restarted jkr/dt/omp", got, ref, tmp_path, ("rest_omp", "rest_serial"))
    # and the restarted run continued the stored contacts: same count as the continuous run
    # at the end (thermo column v_ncontact)
    cont = run(tmp_path, "cont_omp", data=agitated, extra=omp(2))
    assert ncontact(tmp_path, "rest_omp") == ncontact(tmp_path, "cont_omp")
    e_rest = np.array([float(v) for v in got[1][5:11]])
    e_cont = np.array([float(v) for v in cont[1][5:11]])
    scale = float(cont[1][11]) + float(cont[1][12])  # ke + rot at the end
    assert np.abs(e_rest - e_cont).max() / scale < 1e-6, "dissipated channels after a restart"


@pytest.mark.mpi
def test_two_ranks_of_two_threads_equal_two_ranks_serial(agitated, tmp_path):
    """Ghost pairs (half shares, no writes on the ghost) and the kick rounds across ranks."""
    ref = run(tmp_path, "np2", data=agitated, nsteps=300, np_=2)
    got = run(tmp_path, "np2_omp2", data=agitated, nsteps=300, np_=2, extra=omp(2))
    assert "2 MPI tasks x 2 OpenMP threads" in log_text(tmp_path, "np2_omp2")
    assert_close("np 2 x 2 threads", got, ref, tmp_path, ("np2_omp2", "np2"))
