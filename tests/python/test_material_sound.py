"""M4-M6 (dustagg material chain-sound / cake-sound / crystal-sound): analytic speeds, the
arrival analysis on real runs, the constant-force pusher, bad input."""

import json
from pathlib import Path

import numpy as np
import pytest

from dustagg.cli import main
from dustagg.material import common, sound

R0 = 0.6e-6


def test_analytic_values_of_the_reference():
    """The numbers of the normative description (silica): k_n = 439.6 N/m, chain 513.8 m/s
    (503.5 for n = 50), rolling-limited 16.8 (16.5) m/s, the plugin's rolling spring sqrt 2
    more (23.8); at 0.75 um: 495, 15.0 and 21.3 m/s."""
    a = sound.analytic(common.material("silica", R0), n=50)
    assert a["kn"] == pytest.approx(439.6, abs=0.1)
    assert a["chain"] == pytest.approx(513.8, abs=0.1)
    assert a["chain_n50"] == pytest.approx(503.5, abs=0.1)
    assert a["roll_DT"] == pytest.approx(16.8, abs=0.05)
    assert a["roll_DT_n50"] == pytest.approx(16.5, abs=0.05)
    assert a["roll_plugin"] == pytest.approx(23.8, abs=0.05)
    b = sound.analytic(common.material("silica", 0.75e-6))
    assert b["chain"] == pytest.approx(495, abs=0.5)
    assert b["roll_DT"] == pytest.approx(15.0, abs=0.05)
    assert b["roll_plugin"] == pytest.approx(21.3, abs=0.05)
    # FCC: [100] with sliding springs above the pure normal value, which is the chain speed
    assert a["fcc100_noslide"] == pytest.approx(a["chain"], rel=1e-12)
    assert a["fcc100"] > a["fcc110"] > a["chain"]


def test_fcc_block_is_relaxed():
    """Every nearest-neighbour pair of the block sits at d = 2 r0 - delta0 and every grain of
    the interior has 12 of them."""
    from scipy.spatial import cKDTree

    m = common.material("silica", R0)
    pos, nb = sound.fcc_positions(m, width=4, layers=6)
    d = 2 * R0 - m.scales()["delta0"]
    assert nb == 16 and len(pos) == 96
    pairs = cKDTree(pos).query_pairs(d * 1.05, output_type="ndarray")
    dist = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    assert np.allclose(dist / d, 1.0, atol=1e-12)
    assert cKDTree(pos).query_pairs(d * 0.999).__len__() == 0


def test_chain_sound_smoke(tmp_path):
    """A 20-grain chain, grain 1 pushed by 0.5 delta0: the front (first velocity maximum and
    the 0.1 delta0 threshold) travels at the analytic long-wave speed within 5 %; the
    constant-force pusher on the same chain gives the same front within 10 %."""
    rc = main(["material", "chain-sound", "--out", str(tmp_path), "--n", "20", "--amps", "0.5",
               "--u-thr", "0.01,0.1", "--no-progress"])
    assert rc == 0
    res = json.loads((tmp_path / "meta.json").read_text())["results"]
    row = next(s for s in res["speeds"] if s["u_thr"] == 0.1)
    assert row["c_vmax_over_chain"] == pytest.approx(1.0, abs=0.05)
    assert row["c_thr_over_chain"] == pytest.approx(1.0, abs=0.05)
    assert res["force_check"]["c_thr_over_chain"] == pytest.approx(1.0, abs=0.1)
    grains = common.read_csv(tmp_path / "chain_grains.csv")
    assert len(grains) == 20 and grains[0]["x"] == 0.0
    assert (tmp_path / "chain_sound.png").stat().st_size > 10000


def test_crystal_sound_smoke(tmp_path):
    """A 4 x 4 x 8 FCC block under 5e-6 N: the per-layer arrival increases layer by layer
    (the signal comes from the pusher, not from the top wall) and the 0.1 delta0 front moves
    at the long-wave [100] speed with sliding springs, d sqrt((k_n + k_s)/m), within 10 %
    (828 against 814 m/s seen)."""
    rc = main(["material", "crystal-sound", "--out", str(tmp_path), "--width", "4",
               "--layers", "8", "--loads", "5e-6", "--no-progress"])
    assert rc == 0
    res = json.loads((tmp_path / "meta.json").read_text())["results"]
    an = res["analytic"]
    run = res["runs"][0]
    lay = np.array(run["layer_arrival_vmax"])
    assert np.all(np.diff(lay[1:]) > 0)
    assert run["c_thr_0.1"] / an["fcc100"] == pytest.approx(1.0, abs=0.1)


def test_cake_sound_smoke(tmp_path):
    """A 40-grain RBD cake on a constant-force plate: relaxed before loading (residual kinetic
    energy far below F_c delta_c), every grain reached, tortuosity >= 1 (a contact path is
    never shorter than the straight distance from the plate's centre plane)."""
    rc = main(["material", "cake-sound", "--out", str(tmp_path), "--sizes", "40",
               "--loads", "5e-6", "--no-progress"])
    assert rc == 0
    res = json.loads((tmp_path / "meta.json").read_text())["results"]
    assert res["settle"]["40"]["residual_ke_over_Fc_deltac"] < 0.1
    grains = common.read_csv(tmp_path / "cake_grains.csv")
    tau = np.array([g["tortuosity"] for g in grains], dtype=float)
    assert np.nanmin(tau) >= 1.0 - 1e-9
    assert np.isfinite([g["t_vmax"] for g in grains if not g["pusher"]]).mean() > 0.9
    assert res["teiser"][0]["c"] == 30


def test_chain_resumes_after_a_kill(tmp_path):
    """chain-sound killed with SIGKILL after its first run finished: the same command again
    loads that run from runs/ (runs_resumed), redoes the others and writes the speeds of an
    uninterrupted study; another command line on the folder is refused."""
    import subprocess
    import sys
    import time

    args = ["material", "chain-sound", "--n", "12", "--amps", "0.5,1.0", "--u-thr", "0.1",
            "--no-progress"]
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    assert main([*args, "--out", str(ref)]) == 0
    p = subprocess.Popen([sys.executable, "-m", "dustagg", *args, "--out", str(cut)],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    first = cut / "runs" / "chain_A0.5.json"
    t0 = time.time()
    while not first.is_file() and p.poll() is None and time.time() - t0 < 120:
        time.sleep(0.02)
    running = p.poll() is None
    p.kill()
    p.wait()
    assert first.is_file(), "the first run never finished"
    assert running, "the study ended before it could be killed"
    assert not (cut / "meta.json").exists()
    assert main([*args, "--out", str(cut)]) == 0
    res = json.loads((cut / "meta.json").read_text())["results"]
    assert res["runs_resumed"] >= 1
    want = json.loads((ref / "meta.json").read_text())["results"]
    for a, b in zip(res["speeds"], want["speeds"]):
        assert a["c_thr"] == pytest.approx(b["c_thr"], rel=1e-12)
        assert a["c_vmax"] == pytest.approx(b["c_vmax"], rel=1e-12)
    assert res["force_check"]["c_thr"] == pytest.approx(want["force_check"]["c_thr"], rel=1e-12)
    assert main([*args[:-1], "--n", "13", "--out", str(cut), "--no-progress"]) == 2


def test_cake_resume_redoes_only_missing_runs(tmp_path, monkeypatch):
    """cake-sound with the relaxed cake and one of two loads finished (the control run's dump
    still there, as after a kill): the rerun loads the cake and that load and runs LAMMPS for
    the missing load only, with the same result as the uninterrupted study."""
    args = ["material", "cake-sound", "--out", str(tmp_path), "--sizes", "40",
            "--loads", "5e-8,5e-6", "--no-progress"]
    calls = []
    real = sound.run_sound

    def counted(*a, **kw):
        calls.append(kw.get("tag"))
        res = real(*a, **kw)
        return res
    monkeypatch.setattr(sound, "run_sound", counted)
    # first pass: keep the control dump (a killed study never reached the cleanup)
    monkeypatch.setattr(sound.Path, "unlink", lambda self, missing_ok=False: None)
    assert main(args) == 0
    want = json.loads((tmp_path / "meta.json").read_text())["results"]["runs"]
    monkeypatch.undo()
    monkeypatch.setattr(sound, "run_sound", counted)
    (tmp_path / "runs" / "cake40_F5e-06.json").unlink()
    calls.clear()
    assert main(args) == 0
    assert calls == ["cake40"]  # neither the settle, nor the control, nor the other load
    got = json.loads((tmp_path / "meta.json").read_text())["results"]
    assert got["runs_resumed"] == 2  # the relaxed cake and the 5e-8 N run
    for a, b in zip(got["runs"], want):
        assert a["c_vmax"] == pytest.approx(b["c_vmax"], rel=1e-12, abs=0)


@pytest.mark.parametrize("argv, msg", [
    (["cake-sound", "--loads", "5e-6,5e-8"], "--loads"),
    (["crystal-sound", "--loads", "0"], "--loads"),
    (["crystal-sound", "--layers", "1"], "--layers"),
    (["chain-sound", "--amps", "-2"], "--amps"),
    (["chain-sound", "--u-thr", "1,0.1"], "--u-thr"),
    (["cake-sound", "--material", "marble"], "--material"),
])
def test_bad_input(tmp_path, capsys, argv, msg):
    rc = main(["material", *argv, "--out", str(tmp_path / "x"), "--no-progress"])
    assert rc == 2
    assert msg in capsys.readouterr().err


@pytest.mark.slow
def test_chain_full(tmp_path):
    """n = 50, the six amplitudes: the first-velocity-maximum front is within 2 % of the
    analytic speed at small amplitude."""
    res = sound.run_chain(tmp_path, common.material("silica", R0), progress=False)
    for s in res["speeds"]:
        if abs(s["amp"]) <= 0.5:
            assert s["c_vmax_over_chain"] == pytest.approx(1.0, abs=0.02)


@pytest.mark.slow
def test_crystal_full(tmp_path):
    """10 x 10 x 12 block, 5e-8 and 5e-6 N: at 5e-6 N the 0.1 delta0 front moves at the [100]
    speed with sliding springs within 5 % (794 against 814 m/s seen)."""
    res = sound.run_packing(tmp_path, "crystal", common.material("silica", R0), progress=False)
    an = res["analytic"]
    heavy = next(r for r in res["runs"] if r["F"] == 5e-6)
    assert heavy["c_thr_0.1"] / an["fcc100"] == pytest.approx(1.0, abs=0.05)


@pytest.mark.slow
def test_cake_300(tmp_path):
    """The 300-grain RBD cake at both loads: contact paths are tortuous (median > 1.1) and the
    front at 5e-6 N is far below the chain speed, above a tenth of the rolling-limited one."""
    res = sound.run_packing(tmp_path, "cake", common.material("silica", R0), sizes=(300,),
                            progress=False)
    an = res["analytic"]
    for r in res["runs"]:
        assert r["tortuosity_median"] > 1.1
    heavy = next(r for r in res["runs"] if r["F"] == 5e-6)
    assert 0.1 * an["roll_DT"] < heavy["c_vmax"] < 0.5 * an["chain"]


def test_lmp_child_ends_with_its_killed_parent(tmp_path):
    """A study killed with SIGKILL leaves no child process behind: lmp_process's children get
    SIGKILL when their parent ends (else an orphaned lmp keeps writing the run's dump and log
    while the resumed study rewrites them; the kill-and-resume test above once read such a
    half-written dump). Mutation: without the parent-death signal the child outlives it."""
    import os
    import signal
    import subprocess
    import sys
    import time

    pidfile = tmp_path / "child.pid"
    code = ("import sys, time; from dustagg.decks import lmp_process; "
            "p = lmp_process(['sleep', '60'], wait=False); "
            f"open({str(pidfile)!r}, 'w').write(str(p.pid)); time.sleep(60)")
    parent = subprocess.Popen([sys.executable, "-c", code])
    t0 = time.time()
    while not (pidfile.is_file() and pidfile.read_text()) and time.time() - t0 < 30:
        time.sleep(0.02)
    child = int(pidfile.read_text())
    os.kill(child, 0)  # running
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    t0 = time.time()
    while time.time() - t0 < 10:
        try:
            os.waitpid(child, os.WNOHANG)  # not our child: raises; the kernel reaps it
        except ChildProcessError:
            pass
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            return
        if Path(f"/proc/{child}/stat").is_file() and \
                Path(f"/proc/{child}/stat").read_text().split()[2] == "Z":
            return  # a zombie waiting for its new parent to reap it: it has ended
        time.sleep(0.05)
    os.kill(child, signal.SIGKILL)
    raise AssertionError("the child of the killed parent is still running after 10 s")
