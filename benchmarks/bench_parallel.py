"""Parallel efficiency of pair jkr/dt at 10^4 monomers (issue 11, "Threads"): one collision on
2 MPI ranks (domain decomposition, pair jkr/dt) and on 2 OpenMP threads (pair jkr/dt/omp,
`-pk omp 2 -sf omp`: the pair's loop and LAMMPS' own /omp styles such as nve/sphere/omp and
the threaded neighbour builds), each against the same serial run (1 rank, 1 thread, jkr/dt).

Scene: two 5000-monomer BPCA aggregates (dustagg builders, seeds 11 and 12: bench_pair.py's
collision_data scaled up) head-on at 1 m/s, placed just out of contact by
dustagg.campaign.placement.collision_setup; inputs/aggregate_collision.in with its defaults
(friction on: fix rolling/dt with all dofs, dt = the fix's recommended step, asperity and
damping on). Every variant runs the same data file, dt and number of steps in its own `lmp`
process (MPI needs mpirun); the variants alternate (serial, threads, ranks, serial, ...), and
the rate is taken from LAMMPS' own "Loop time" (the run, not the start-up):

    rate = atoms x steps / loop time [atom-steps/s],   efficiency_k = (rate_k / rate_1) / k

with the median (and the min and max) over the repeats. The load average of the machine is
printed with every run: on a shared machine the efficiency is a lower bound (another process
on one of the cores slows the parallel runs more than the serial one).

    .venv/bin/python benchmarks/bench_parallel.py [--repeats 3] [--steps 1000] [--data FILE]
        [--kinds serial threads2 ranks2] [--plugin-dirs OLD NEW]   # A/B of two plugin builds
        [--friction off]   # the normal contact alone (fix rolling/dt left out)

OMP_WAIT_POLICY is passive by default (--wait-policy active to change it): with spinning
threads a loaded 2-core machine loses whole time slices at every barrier.
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_pair import collision_data  # noqa: E402  (same placement, 5000 + 5000 monomers)
from dustagg.decks import deck_path  # noqa: E402

VENV = Path(sys.executable).parent  # the venv's bin (not resolved: python is a link)


def loadavg():
    return "%.2f %.2f %.2f" % os.getloadavg()


def breakdown(text):
    """LAMMPS' "MPI task timing breakdown" of the last run in a log: section -> avg seconds."""
    table = text[text.rindex("MPI task timing breakdown"):]
    out = {}
    for line in table.splitlines()[3:]:
        cells = [c.strip() for c in line.split("|")]
        if len(cells) < 6:
            break
        out[cells[0]] = float(cells[2])
    return out


def run(kind, data, steps, tmp, wait_policy, plugin_dir=None, friction="on"):
    """One run (with the plugin of ``plugin_dir``: DUSTAGG_PLUGIN_DIR, which lmp's entry
    point follows); returns (atoms, loop seconds, the log's 'CPU use' line, the breakdown)."""
    log = tmp / f"{kind}.log"
    lmp = [str(VENV / "lmp"), "-in", str(deck_path("aggregate_collision.in")), "-log", str(log),
           "-screen", "none", "-var", "data", str(data), "-var", "nsteps", str(steps),
           "-var", "every", str(steps), "-var", "final", str(tmp / "final.dump"),
           "-var", "restart_out", str(tmp / "final.restart"),
           "-var", "energies", str(tmp / f"{kind}.energies"), "-var", "friction", friction]
    lib = str(VENV.parent / "lib")  # the venv's MPICH (as scripts/test.sh sets it)
    ld = os.environ.get("LD_LIBRARY_PATH")
    env = dict(os.environ, OMP_NUM_THREADS="1", OMP_WAIT_POLICY=wait_policy,
               LD_LIBRARY_PATH=lib + (":" + ld if ld else ""))
    if plugin_dir is not None:
        env["DUSTAGG_PLUGIN_DIR"] = str(plugin_dir)
    if kind == "threads2":
        cmd = lmp + ["-pk", "omp", "2", "-sf", "omp"]
    elif kind == "ranks2":
        cmd = [str(VENV / "mpirun"), "-np", "2"] + lmp
    else:
        cmd = lmp
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp)
    if proc.returncode != 0:
        raise RuntimeError(f"{kind}: lmp failed\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    text = log.read_text()
    loops = re.findall(r"Loop time of (\S+) on \d+ procs for (\d+) steps with (\d+) atoms", text)
    secs, nstep, atoms = [(float(a), int(b), int(c)) for a, b, c in loops if int(b) == steps][-1]
    cpu = [l.strip() for l in text.splitlines() if "CPU use with" in l][-1]
    if kind == "threads2":
        assert "pair jkr/dt/omp" in text and "x 2 OpenMP threads" in cpu, "not the threaded pair"
    return atoms, secs, cpu, breakdown(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--data", type=Path, default=None,
                    help="data file of the scene (default: built here, ~30 s)")
    ap.add_argument("--wait-policy", default="passive", choices=["passive", "active"])
    ap.add_argument("--kinds", nargs="+", default=["serial", "threads2", "ranks2"],
                    choices=["serial", "threads2", "ranks2"], help="variants (serial first)")
    ap.add_argument("--friction", default="on", choices=["on", "off"],
                    help="the deck's friction variable: fix rolling/dt with all dofs, or the "
                         "normal contact alone (default on)")
    ap.add_argument("--plugin-dirs", nargs="+", type=Path, default=None,
                    help="folders holding dustaggplugin.so builds to compare (A/B), every "
                         "variant run with each in turn (default: the installed plugin)")
    args = ap.parse_args()
    if args.kinds[0] != "serial":
        ap.error("--kinds: the first variant must be serial (the baseline)")
    k_of = {"serial": 1, "threads2": 2, "ranks2": 2}
    dirs = args.plugin_dirs or [None]
    for d in dirs:
        if d is not None and not (d / "dustaggplugin.so").is_file():
            ap.error(f"--plugin-dirs: {d} holds no dustaggplugin.so")
    label = {d: "" if d is None else f"@{d.name}" for d in dirs}
    variants = [(d, k) for d in dirs for k in args.kinds]
    names = {(d, k): k + label[d] for d, k in variants}
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        data = args.data
        if data is None:
            data = tmp / "two_bpca5000.data"
            collision_data(data, n=5000)
        print(f"bench_parallel: {data.name}, {args.steps} steps per run, {args.repeats} repeats, "
              f"friction {args.friction}, "
              f"OMP_WAIT_POLICY={args.wait_policy}, {os.cpu_count()} cores"
              + "".join(f"; {label[d]} = {d}" for d in dirs if d is not None))
        print(f"  {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}")
        secs = {v: [] for v in variants}
        parts = {v: [] for v in variants}
        atoms = None
        for r in range(args.repeats):
            for v in variants:
                before = loadavg()
                n, s, cpu, bd = run(v[1], data, args.steps, tmp, args.wait_policy, v[0],
                                    args.friction)
                atoms = n
                secs[v].append(s)
                parts[v].append(bd)
                print(f"  repeat {r + 1} {names[v]:14s} loop {s:8.3f} s  "
                      f"{n * args.steps / s:10.4g} atom-steps/s  load before {before} after "
                      f"{loadavg()}  [{cpu}]", flush=True)
    print(f"\n{atoms} atoms, {args.steps} steps; rate = atom-steps/s from LAMMPS' loop time")
    print(f"{'variant':14s} {'median':>11s} {'min':>11s} {'max':>11s} {'efficiency':>11s}"
          f" {'eff. range':>14s} {'eff. pairs':>11s}")
    rate = {v: [atoms * args.steps / s for s in secs[v]] for v in variants}
    for d, kind in variants:
        base = rate[(d, "serial")]
        r1 = statistics.median(base)
        own = rate[(d, kind)]
        med = statistics.median(own)
        k = k_of[kind]
        eff = med / r1 / k
        lo, hi = min(own) / max(base) / k, max(own) / min(base) / k
        pairs = statistics.median(a / b / k for a, b in zip(own, base))
        print(f"{names[(d, kind)]:14s} {med:11.4g} {min(own):11.4g} {max(own):11.4g} "
              f"{eff:11.3f} {lo:6.3f}..{hi:5.3f} {pairs:11.3f}")
    print("efficiency = (median rate_k / median rate_serial) / k against the serial run of the "
          "same plugin; eff. range: worst and best pairing of the repeats; eff. pairs: median "
          "over the repeats of each repeat's own ratio")
    print(f"load average at the end: {loadavg()}")
    if len(dirs) > 1:  # A/B: each build against the first, repeat by repeat (adjacent runs)
        print(f"\nA/B against {names[variants[0]]}: speed-up = its time / this build's time")
        print(f"{'variant':14s} {'loop median':>12s} {'range':>14s} {'Pair median':>12s} {'range':>14s}")
        for d, kind in variants:
            if d == dirs[0]:
                continue
            ref = (dirs[0], kind)
            loop = [a / b for a, b in zip(secs[ref], secs[(d, kind)])]
            pair = [a["Pair"] / b["Pair"] for a, b in zip(parts[ref], parts[(d, kind)])]
            print(f"{names[(d, kind)]:14s} {statistics.median(loop):12.3f} "
                  f"{min(loop):6.3f}..{max(loop):6.3f} {statistics.median(pair):12.3f} "
                  f"{min(pair):6.3f}..{max(pair):6.3f}")
    # where the time goes: LAMMPS' timing sections (avg over ranks), medians over the repeats
    sections = list(parts[variants[0]][0])
    print("\nLAMMPS timing sections [s], median over the repeats; speed-up = serial / variant")
    print(f"{'section':8s}" + "".join(f" {names[v]:>14s}" for v in variants))
    for name in sections:
        med = {v: statistics.median(p.get(name, 0.0) for p in parts[v]) for v in variants}
        print(f"{name:8s}" + "".join(f" {med[v]:14.4f}" for v in variants))
        print(f"{'  x':8s}" + "".join(
            f" {med[(v[0], 'serial')] / med[v] if med[v] > 0 else float('nan'):14.2f}"
            for v in variants))


if __name__ == "__main__":
    main()
