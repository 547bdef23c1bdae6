"""Collision campaigns through the real LAMMPS with the dustagg plugin (no stand-ins).

Tiny aggregates (16-24 monomer BPCA) at a few m/s keep each test within seconds.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, VENV, run_slurm_array

from dustagg.analysis import DumpFormatError
from dustagg.campaign import Campaign, RunNotFoundError, StatePointError, expand_grid
from dustagg.campaign.lammps_runner import LammpsRunner, read_final_dump
from dustagg.campaign.launch import prepare_campaign, run_campaign
from dustagg.campaign.placement import collision_setup, min_surface_gap


def spec(n=20, dv=(6.0,), b=(0.2,), seeds=(1,), **num):
    return {"base": {"aggregates": [{"builder": "bpca", "params": {"n": n, "seed": 11}},
                                    {"builder": "bpca", "params": {"n": n, "seed": 12}}],
                     "material": "silica", "orientation_seed": 1, "b_over_bmax": 0.2,
                     "dv": 6.0, "numerical": {"settle_periods": 40, **num}},
            "grid": {"dv": list(dv), "b_over_bmax": list(b), "orientation_seed": list(seeds)}}


def env():
    e = dict(os.environ)
    e["PYTHONPATH"] = f"{ROOT / 'workflows'}:{e.get('PYTHONPATH', '')}"
    e["LD_LIBRARY_PATH"] = f"{VENV / 'lib'}:{e.get('LD_LIBRARY_PATH', '')}"
    return e


@pytest.mark.parametrize("b", [0.0, 0.15, 0.3])
def test_placement_gap_equals_requested(b):
    sp = expand_grid(spec(n=60, b=(b,), seeds=(3,)))[0]
    for gap_r0 in (0.01, 0.05):
        s = collision_setup(sp, gap=gap_r0 * 0.6e-6)
        n1 = s.n1
        gap = min_surface_gap(s.positions[:n1], s.radii[:n1], s.positions[n1:], s.radii[n1:])
        assert not s.geometric_miss
        assert gap / (gap_r0 * 0.6e-6) == pytest.approx(1.0, rel=1e-7), \
            f"minimum surface gap {gap} m, requested {gap_r0 * 0.6e-6} m (b/bmax {b})"
        # centre-of-mass frame: zero total momentum, relative velocity dv along x
        p = (s.masses[:, None] * s.velocities).sum(axis=0)
        assert np.abs(p).max() < 1e-12 * s.masses.sum() * s.dv
        assert s.velocities[0, 0] - s.velocities[-1, 0] == pytest.approx(s.dv)


def test_seeded_aggregates_built_once_per_process():
    """The collisions of a grid share their aggregates: a seeded builder's aggregate is built
    once per process and handed out as a copy (the same monomers, no shared arrays); an
    unseeded one is built anew each time."""
    from dustagg.campaign import placement
    from dustagg.materials import get_material

    mat = get_material("silica")
    entry = {"builder": "bpca", "params": {"n": 30, "seed": 101}}
    placement._BUILT.clear()
    a = placement.build_aggregate(entry, mat)
    key = next(iter(placement._BUILT))
    placement._BUILT[key].positions[:] += 1.0  # a second build would not see this...
    b = placement.build_aggregate(entry, mat)
    assert not np.array_equal(a.positions, b.positions)  # ...a cached one does
    placement._BUILT.clear()
    a = placement.build_aggregate(entry, mat)
    b = placement.build_aggregate(entry, mat)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.radii, b.radii)
    b.positions[0] += 1.0  # the caller's copy is its own
    assert np.array_equal(placement.build_aggregate(entry, mat).positions, a.positions)
    free = {"builder": "bpca", "params": {"n": 30}}
    placement.build_aggregate(free, mat)
    assert len(placement._BUILT) == 1
    # the collision set-up of the grid's second point equals a fresh build's
    sp = expand_grid(spec(n=40, b=(0.0, 0.3), seeds=(3,)))
    fresh = []
    for p in sp:
        placement._BUILT.clear()
        fresh.append(collision_setup(p))
    cached = [collision_setup(p) for p in sp]  # both from the cache now
    for f, c in zip(fresh, cached):
        assert np.array_equal(f.positions, c.positions) and np.array_equal(f.velocities,
                                                                            c.velocities)


def test_geometric_miss_needs_no_lammps(tmp_path):
    camp = Campaign(tmp_path)
    sp = expand_grid(spec(b=(1.0,)))[0]
    camp.run([sp], LammpsRunner(), stop_on_error=True)
    r = camp.results()[0]
    # b = R_out,1 + R_out,2: the bounding spheres graze, monomers never meet
    assert r["miss"] is True and r["extra"]["stop"] == "geometric miss"
    assert sorted(r["fragment_sizes"]) == [20, 20]
    assert r["extra"]["code"]["plugin_sha256"], r["extra"]


def test_end_to_end_tiny_campaign(tmp_path):
    root = tmp_path / "camp"
    s = run_campaign(spec(dv=(3.0, 12.0), b=(0.1,)), root, verbose=False)
    assert len(s.ran) == 2 and not s.failed
    camp = Campaign(root)
    recs = camp.records()
    assert len(recs) == 2
    for r in recs:
        assert r.N1 == r.N2 == 20 and sum(r.fragment_sizes) == 40
        assert r.extra["stop"] == "settled" and r.settled, r.extra
        assert r.extra["code"]["git_commit"] and r.extra["code"]["plugin_sha256"], r.extra
        assert not r.miss, "b/bmax = 0.1 of two 20-monomer BPCA must hit"
        assert r.dissipated["breaking"] >= 0 and r.dissipated["damping"] > 0
        assert 0 < r.extra["time_s"] < r.extra["criterion"]["max_time"]
        run = camp.open_run(r.run_id)
        cmd = sorted((run.path / "chunks").glob("*.cmd"))[-1].read_text()
        assert "aggregate_collision.in" in cmd and "-var start restart" in cmd
    from dustagg.campaign.cli import analyse

    files = analyse(root, tmp_path / "ana", stream=sys.stderr)
    for k in ("collisions", "fragments", "statistics", "outcome_vs_energy"):
        assert Path(files[k]).is_file(), k
    assert len(Path(files["collisions"]).read_text().splitlines()) == 3


def test_bad_parameter_and_missing_run_leave_results(tmp_path):
    root = tmp_path / "camp"
    run_campaign(spec(), root, verbose=False)
    camp = Campaign(root)
    before = {r.id: r.result_file.read_bytes() for r in camp.runs()}
    with pytest.raises(StatePointError, match=r"numerical.ndt = 3 must be an integer >= 10"):
        run_campaign(spec(dv=(6.0, 7.0), ndt=3), root, verbose=False)
    with pytest.raises(StatePointError, match=r"unknown numerical parameter\(s\) \['nstep'\]"):
        prepare_campaign(spec(nstep=5), root)
    with pytest.raises(RunNotFoundError, match="no run folder"):
        camp.open_run("0123456789abcdef0123456789abcdef")
    assert {r.id: r.result_file.read_bytes() for r in camp.runs()} == before
    assert len(camp.runs()) == 1  # nothing created for the rejected specs


def test_corrupt_outputs_give_clear_errors(tmp_path):
    root = tmp_path / "camp"
    run_campaign(spec(max_steps=2000, check_periods=20), root, verbose=False)
    run = Campaign(root).runs()[0]
    chunk = sorted((run.path / "chunks").glob("*.final.dump"))[-1]
    text = chunk.read_text().splitlines()
    bad = tmp_path / "truncated.dump"
    bad.write_text("\n".join(text[:20]) + "\n")
    with pytest.raises(DumpFormatError, match=r"announces 40 lines of data.*truncated"):
        read_final_dump(bad)
    cont = sorted((run.path / "chunks").glob("*.contacts.dump"))[-1]
    lines = cont.read_text().splitlines()
    bad.write_text("\n".join(lines[:-3]) + "\n")
    from dustagg.analysis import read_contact_dump

    with pytest.raises(DumpFormatError):
        read_contact_dump(bad, id_columns=(1, 2))
    # a run whose restart file vanished fails with the file named; the done run is intact
    sp2 = expand_grid(spec(dv=(5.0,), max_steps=4000))[0]
    camp = Campaign(root)
    r2 = camp.init_run(sp2)
    p = r2.progress()
    (r2.path / "gone.restart").write_text("x")
    p.checkpoint("gone.restart", step=1000, lammps={"step": 1000, "chunk": 1})
    (r2.path / "gone.restart").unlink()
    s = camp.run([sp2], LammpsRunner())
    assert s.failed == [r2.id]
    assert "gone.restart, which does not exist" in r2.progress().error
    assert run.has_result()


def test_resume_after_kill(tmp_path):
    """SIGKILL a campaign process mid-run; the rerun finishes it from its last restart,
    redoes no finished run and loses nothing."""
    root = tmp_path / "camp"
    sp_file = tmp_path / "spec.json"
    sp_file.write_text(json.dumps(spec(dv=(8.0, 2.0), settle_periods=300)))
    cmd = [sys.executable, "-m", "dustagg.campaign.cli", "run", str(sp_file), "--root",
           str(root)]
    proc = subprocess.Popen(cmd, env=env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    camp = Campaign(root)
    deadline = time.monotonic() + 90
    victim = None
    while time.monotonic() < deadline:
        runs = camp.runs() if root.exists() else []
        done = [r for r in runs if r.has_result()]
        busy = [r for r in runs if not r.has_result() and (r.progress().step or 0) >= 3000]
        if done and busy:
            victim = busy[0]
            break
        assert proc.poll() is None, proc.stdout.read().decode()[-2000:]
        time.sleep(0.2)
    assert victim is not None, "campaign did not reach the middle of its second run in 90 s"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = {r.id: r.result_file.read_bytes() for r in done}
    killed_at = victim.progress().step
    out = subprocess.run(cmd, env=env(), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert "skip (done)" in out.stderr and "resume" in out.stderr, out.stderr[-2000:]
    for rid, content in finished.items():  # not redone, not rewritten
        assert camp.open_run(rid).result_file.read_bytes() == content
    res = victim.result()
    prog = victim.progress()
    assert prog.attempts == 2 and prog.status == "done"
    assert res["extra"]["steps"] > killed_at
    # the resumed run continued from its restart: its first new chunk starts after killed_at
    cmds = sorted((victim.path / "chunks").glob("*.cmd"))
    assert cmds and all("-var start data" not in c.read_text() for c in cmds)


@pytest.mark.mpi
def test_chunk_log_names_what_the_stop_waits_for(tmp_path):
    """Each chunk's progress line says which parts of the settled rule still hold the run
    (quiet window, structure, big fragments meeting, traffic of small fragments), so a user
    sees why a collision goes on; the line of the stopping chunk names none."""
    import re

    lines = []
    camp = Campaign(tmp_path / "c")
    assert not camp.run(expand_grid(spec(dv=(3.0,), b=(0.1,))),
                        LammpsRunner(log=lines.append), stop_on_error=True).failed
    assert lines[-1].endswith("-> settled") and "waiting for" not in lines[-1], lines[-1]
    reasons = re.compile(r"^(quiet \d+% of the window|structure window|structure \d+\.\d% > "
                         r"1\.0%|big fragments meet|traffic \d+ > 0\.4 monomers)$")
    for ln in lines[:-1]:
        assert "; waiting for " in ln, ln
        for reason in ln.split("; waiting for ")[1].split(", "):
            assert reasons.match(reason), (reason, ln)
    assert "quiet 0% of the window" in lines[0] and "structure window" in lines[0], lines[0]


def test_kept_instance_gives_the_fresh_instances_records(tmp_path):
    """LocalEngine keeps one LAMMPS instance from chunk to chunk (clear, variables reset): the
    records of two collisions, one of them removing fragments (the chunk after a removal sets
    the deck's delete variables, the one after it must not see them), are those of a fresh
    instance per chunk bit for bit; and the kept instance is ended after each collision."""
    from dustagg.campaign.lammps_runner import LocalEngine

    sp = expand_grid(spec(dv=(3.0, 12.0), b=(0.1,)))
    out = {}
    for reuse in (True, False):
        engine = LocalEngine(reuse=reuse)
        camp = Campaign(tmp_path / f"reuse_{reuse}")
        assert not camp.run(sp, LammpsRunner(engine=engine), stop_on_error=True).failed
        assert engine._lmp is None
        out[reuse] = {r["run_id"]: r for r in camp.results()}
    assert out[True].keys() == out[False].keys()
    removed = 0
    for rid, a in out[True].items():
        b = out[False][rid]
        for k in ("fragment_sizes", "fragment_masses", "dissipated", "fragments", "E"):
            assert a[k] == b[k], (rid, k)
        for k in ("stop", "time_s", "steps", "removed", "energy_budget", "dt_range_s"):
            assert a["extra"][k] == b["extra"][k], (rid, k)
        removed += a["extra"]["removed"]["fragments"]
    assert removed > 0, "the 12 m/s collision was to remove fragments"


def test_mpirun_np2_same_outcome_as_serial(tmp_path):
    sp = spec(n=24, dv=(6.0,), b=(0.2,), seeds=(2,))
    run_campaign(sp, tmp_path / "serial", verbose=False)
    run_campaign(sp, tmp_path / "np2", np=2, verbose=False)
    a = Campaign(tmp_path / "serial").results()[0]
    b = Campaign(tmp_path / "np2").results()[0]
    assert b["extra"]["engine"] == "mpirun" and b["extra"]["nprocs"] == 2
    assert a["fragment_sizes"] == b["fragment_sizes"], (a["fragment_sizes"], b["fragment_sizes"])
    assert a["extra"]["stop"] == b["extra"]["stop"]
    assert b["dissipated"]["damping"] / a["dissipated"]["damping"] == pytest.approx(1.0, rel=1e-3)


@pytest.mark.mpi
def test_mpi4py_ensemble(tmp_path):
    root = tmp_path / "ens"
    sp_file = tmp_path / "spec.json"
    sp_file.write_text(json.dumps(spec(dv=(6.0, 9.0), b=(0.2,))))
    cmd = [str(VENV / "bin" / "mpirun"), "-np", "2", sys.executable, "-m",
           "dustagg.campaign.cli", "ensemble", str(sp_file), "--root", str(root)]
    out = subprocess.run(cmd, env=env(), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert "[group 0/2]" in out.stderr and "[group 1/2]" in out.stderr, out.stderr[-2000:]
    camp = Campaign(root)
    assert camp.status_counts()["done"] == 2
    hosts = {r.progress().pid for r in camp.runs()}
    assert len(hosts) == 2, "each group (its own MPI rank / process) ran one state point"


@pytest.mark.slurm
def test_slurm_array(tmp_path):
    """A real single-node SLURM (scripts/start_slurm.sh): an array of 2 tasks runs 2 runs."""
    start = subprocess.run([str(ROOT / "scripts" / "start_slurm.sh")], capture_output=True,
                           text=True, timeout=300)
    assert start.returncode == 0, f"scripts/start_slurm.sh failed:\n{start.stderr[-3000:]}"
    root = tmp_path / "slurm_camp"
    sp_file = tmp_path / "spec.json"
    sp_file.write_text(json.dumps(spec(dv=(6.0, 9.0), b=(0.2,))))
    from dustagg.campaign.launch import write_slurm_array

    script = write_slurm_array(sp_file, root, tasks=2, time_limit="00:05:00")
    run_slurm_array(script, env(), 150)
    logs = "\n".join(p.read_text() for p in sorted((root / "slurm").glob("task-*.out")))
    camp = Campaign(root)
    assert camp.status_counts()["done"] == 2, logs[-3000:]
    assert len(list((root / "slurm").glob("task-*.out"))) == 2


def test_relaxed_aggregate_stays_intact(tmp_path):
    """BPCA relaxed to delta0 (the placement default) keep all their grains when left alone;
    the same aggregates as built (touching at delta = 0) shed some (docs/accuracy.md). Which
    grains go is chaotic, so the unrelaxed claim is an ensemble statement over six builder
    seeds (measured: 3 to 6 extra fragments each, all of them shed within 10 000 steps)."""
    from dustagg.aggregates.builders import build_bpca
    from dustagg.analysis import Fragments
    from dustagg.campaign.placement import relaxed
    from dustagg.materials import get_material
    from dustagg.plugin import new_lammps

    mat = get_material("silica")

    def fragments_after(a, steps=20000):
        lmp = new_lammps()
        try:
            lo, hi = a.positions.min() - 5 * mat.r0, a.positions.max() + 5 * mat.r0
            for c in ["units si", "atom_style sphere", "atom_modify map array", "boundary f f f",
                      "comm_modify vel yes", f"region b block {lo} {hi} {lo} {hi} {lo} {hi}",
                      "create_box 1 b"]:
                lmp.command(c)
            lmp.create_atoms(a.n, list(range(1, a.n + 1)), [1] * a.n, a.positions.ravel().tolist())
            for c in [f"set type 1 diameter {2 * mat.r0}", f"set type 1 density {mat.rho}",
                      "pair_style jkr/dt", "pair_coeff * * silica", f"neighbor {0.1 * mat.r0} bin",
                      "fix fr all rolling/dt", "fix nve all nve/sphere", "timestep 8e-11",
                      "compute loc all jkr/dt/local", f"run {steps}"]:
                lmp.command(c)
            pairs = lmp.numpy.extract_compute("loc", 2, 2)[:, :2].astype(int)
        finally:
            lmp.close()
        return Fragments().compute(np.arange(1, a.n + 1), pairs).sizes

    extra = []
    for seed in range(1, 7):
        agg = build_bpca(40, r0=mat.r0, seed=seed)
        sizes = fragments_after(relaxed(agg, mat))
        assert list(sizes) == [40], f"relaxed BPCA (seed {seed}) fell apart: fragments {list(sizes)}"
        touching = agg.replace(positions=agg.center_of_mass + (agg.positions - agg.center_of_mass)
                               * (1 - 1e-9))  # every touching pair a contact, at delta ~ 0
        extra.append(len(fragments_after(touching)) - 1)
    mean, err = np.mean(extra), np.std(extra, ddof=1) / np.sqrt(len(extra))
    assert mean - 3 * err > 1.0, (
        f"unrelaxed BPCA are expected to shed grains: extra fragments {extra}, "
        f"mean {mean:.2f} +- {err:.2f}")


def test_kept_instance_keeps_logging_warnings(tmp_path):
    """LAMMPS counts warnings per instance and, past 100, suppresses every later one; `clear`
    does not reset the count. A kept instance (LocalEngine, ~2 warnings per chunk from fix
    rolling/dt at the outcome dt) must still write a late chunk's warnings (e.g. pair jkr/dt's
    validity warnings) into that chunk's log, as a fresh instance does."""
    from dustagg.campaign.lammps_runner import DECK
    from dustagg.decks import run_deck

    sp = expand_grid(spec(n=16, dv=(3.0,), b=(0.0,)))[0]
    setup = collision_setup(sp)
    data = tmp_path / "c.data"
    setup.write_data(data)
    v = {"data": data, "nsteps": 0, "friction_dt": 0, "restart_out": tmp_path / "r",
         "final": tmp_path / "f", "contacts": tmp_path / "c", "energies": tmp_path / "e"}
    lmp = None
    try:
        for k in range(60):
            log = tmp_path / f"{k}.log"
            lmp = run_deck(DECK, v, log=str(log), lmp=lmp)
        text = log.read_text()
        assert "Too many warnings" not in text
        assert "WARNING: fix rolling/dt: timestep" in text, text[-2000:]
    finally:
        if lmp is not None:
            lmp.close()
