"""pair jkr/dt gives the same trajectory with np = 1, 2, 4, newton on and off, and continuous
versus restarted: a 1000-grain BPCA with random monomer velocities, so contacts form, break and
cross rank boundaries while the store is exercised by migration, sorting and restarts."""

import os
import subprocess

import numpy as np
import pytest

from conftest import lmp_exe, mpirun_exe, thermo_rows
from dustagg.decks import deck_path

N = 1000
R0 = 0.6e-6
STEPS = 2000
pytestmark = pytest.mark.mpi


@pytest.fixture(scope="module")
def agitated_bpca(tmp_path_factory):
    """Data file of a BPCA (dustagg builder) whose monomers get random velocities of ~0.1 m/s
    (written by LAMMPS' own write_data)."""
    from conftest import write_agitated_bpca

    return write_agitated_bpca(tmp_path_factory.mktemp("agg") / "bpca1000.data", N, R0, seed=7,
                               velocity_seed=3)


def run(tmp, name, np_, data=None, restart=None, newton="on", nsteps=STEPS, restart_out=None,
        friction="off", ndt=50):
    final = tmp / f"{name}.dump"
    cmd = [mpirun_exe(), "-np", str(np_), lmp_exe(), "-in", str(deck_path("aggregate_collision.in")),
           "-log", str(tmp / f"{name}.log"), "-screen", "none", "-var", "nsteps", str(nsteps),
           "-var", "friction", friction, "-var", "ndt", str(ndt),
           "-var", "newton", newton, "-var", "final", str(final), "-var", "every", "500"]
    if data:
        cmd += ["-var", "data", str(data)]
    if restart:
        cmd += ["-var", "start", "restart", "-var", "restart", str(restart)]
    if restart_out:
        cmd += ["-var", "restart_out", str(restart_out)]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp, timeout=600)
    assert proc.returncode == 0, f"{name}: lmp failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    rows = np.loadtxt(final, skiprows=9)
    return rows[np.argsort(rows[:, 0])]


def thermo_last(tmp, name):
    return thermo_rows(tmp / f"{name}.log")[-1]


@pytest.mark.parametrize("friction", ["off", "on"])
def test_ranks_newton_restart_agree(agitated_bpca, tmp_path, friction):
    """friction on: fix rolling/dt with all dofs (re-declared after read_restart)."""
    kw = dict(friction=friction)
    ref = run(tmp_path, "np1_on", 1, data=agitated_bpca, **kw)
    cases = {
        "np1_off": run(tmp_path, "np1_off", 1, data=agitated_bpca, newton="off", **kw),
        "np2_on": run(tmp_path, "np2_on", 2, data=agitated_bpca, **kw),
        "np4_off": run(tmp_path, "np4_off", 4, data=agitated_bpca, newton="off", **kw),
    }
    run(tmp_path, "half", 2, data=agitated_bpca, nsteps=STEPS // 2,
        restart_out=tmp_path / "half.restart", **kw)
    cases["restarted_np2"] = run(tmp_path, "rest", 2, restart=tmp_path / "half.restart",
                                 nsteps=STEPS // 2, **kw)

    t_ref = thermo_last(tmp_path, "np1_on")
    assert 300 < t_ref["v_ncontact"] < 999, f"contacts broke and remain: {t_ref['v_ncontact']}"
    assert t_ref["c_e[5]"] > 0, "contacts broke during the run (break channel > 0)"
    for name, got in cases.items():
        assert np.array_equal(got[:, 0], ref[:, 0]), f"{name}: atom IDs differ"
        dx = np.abs(got[:, 3:6] - ref[:, 3:6]).max() / R0
        dv = np.abs(got[:, 6:9] - ref[:, 6:9]).max()
        # round-off grows chaotically over the run (seen: 1e-9 r0 across ranks, 6e-8 r0 after a
        # restart); one timestep of motion would be ~3e-5 r0, a physics mismatch far more
        assert dx < 1e-6, f"{name}: positions differ from np=1 newton on by {dx:.2e} r0"
        assert dv < 1e-4, f"{name}: velocities differ by {dv:.2e} m/s"
    # same contact count and energies in the restarted run's last thermo line
    t_rest = thermo_last(tmp_path, "rest")
    assert t_rest["v_ncontact"] == t_ref["v_ncontact"]
    rows0 = thermo_rows(tmp_path / "np1_on.log")[0]
    e_in = rows0["c_ke"] + rows0["c_rot"]  # the kinetic energy put in: the budget's scale
    assert (t_rest["v_etot"] - t_ref["v_etot"]) / e_in == pytest.approx(0.0, abs=1e-7), (
        "energy budget after a restart")
    if friction == "on":
        assert t_ref["c_e[8]"] > 0 and t_ref["c_e[9]"] > 0, "rolling and sliding dissipated"
    # the whole budget closes: kinetic + rotational + elastic + every dissipated channel, to a
    # fraction of the kinetic energy put in, up to the integrator's error at contact creation
    # and breaking (a force jump within a step: first order in dt). Friction off runs at T/50,
    # on at T_s/50 = T/115. Measured drifts at T/50: 3.6e-3 (friction off), at T/100 1.7e-3,
    # at T/200 7.8e-4 over the same time: the error is the integrator's, not the bookkeeping's.
    def drift_of(name):
        rows = thermo_rows(tmp_path / f"{name}.log")
        return abs(rows[-1]["v_etot"] - rows[0]["v_etot"]) / (rows[0]["c_ke"] + rows[0]["c_rot"])

    drift = drift_of("np1_on")
    assert drift < 5e-3, f"energy budget with friction {friction}: relative drift {drift:.2e}"
    if friction == "off":
        run(tmp_path, "fine", 1, data=agitated_bpca, nsteps=4 * STEPS, ndt=200, **kw)
        fine = drift_of("fine")
        assert fine < 1e-3 and fine < drift / 2.5, \
            f"budget drift at T/200 {fine:.2e} does not fall like dt from T/50 ({drift:.2e})"
    for k in ("c_e[5]", "c_e[6]", "c_e[7]") + (("c_e[8]", "c_e[9]", "c_e[10]") if friction == "on" else ()):
        assert t_rest[k] == pytest.approx(t_ref[k], rel=1e-6, abs=1e-9 * e_in), f"dissipated {k} after a restart"
