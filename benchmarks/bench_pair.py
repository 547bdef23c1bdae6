"""Benchmarks of pair jkr/dt (normal contact, issue 2). Prints two tables.

1. Sticking threshold against timestep: grain-wall and grain-grain, dt = T/ndt for ndt = 10 ...
   200 (T = 2 pi sqrt(m_mu/k_n), the normal contact period), relative error against ndt = 400.
2. Speed: two 1000-grain BPCA aggregates (dustagg builders) colliding head-on at 1 m/s, placed
   just out of contact (dustagg.campaign.placement), normal contact only; atom-steps per second
   of pair jkr/dt against LAMMPS' pair_style granular with jkr + mass_velocity damping on the
   same data file in the same session (benchmarks/granular_baseline.in), median of repeats,
   runs interleaved.

    .venv/bin/python benchmarks/bench_pair.py [--repeats 5] [--steps 2000] [--skip-threshold]
"""

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from dustagg import scenes
from dustagg.decks import deck_path
from dustagg.plugin import new_lammps

HERE = Path(__file__).resolve().parent


def threshold_table():
    print("sticking threshold vs timestep (0.6 um silica, default asperity and damping)")
    print(f"{'ndt':>5} {'dt/T':>8} {'wall v* [m/s]':>14} {'err':>9} {'pair v* [m/s]':>14} {'err':>9}")
    ref_w = scenes.sticking_threshold(scenes.wall_impact, lo=0.1, hi=5, rtol=1e-5, ndt=400)
    ref_p = scenes.sticking_threshold(scenes.pair_impact, lo=0.05, hi=5, rtol=1e-5, ndt=400)
    for ndt in (10, 20, 50, 100, 200):
        w = scenes.sticking_threshold(scenes.wall_impact, lo=0.1, hi=5, rtol=1e-5, ndt=ndt)
        p = scenes.sticking_threshold(scenes.pair_impact, lo=0.05, hi=5, rtol=1e-5, ndt=ndt)
        print(f"{ndt:5d} {1 / ndt:8.4f} {w:14.5f} {(w - ref_w) / ref_w:9.2e} {p:14.5f} {(p - ref_p) / ref_p:9.2e}")
    print(f"  reference (ndt = 400): wall {ref_w:.5f} m/s, pair {ref_p:.5f} m/s")


def collision_data(path, n=1000, dv=1.0):
    from dustagg.campaign.placement import collision_setup

    agg = {"builder": "bpca", "params": {"n": n, "seed": 11}}
    agg2 = {"builder": "bpca", "params": {"n": n, "seed": 12}}
    sp = {"aggregates": [agg, agg2], "material": "silica", "E_br_convention": "a",
          "orientation_seed": 1, "b_over_bmax": 0.0, "dv": dv}
    setup = collision_setup(sp)
    setup.write_data(path)
    return setup.n


def timed_run(deck, variables, steps):
    """Seconds of `run steps` after the deck's set-up (the deck runs 0 steps), and the number
    of overlapping grain pairs at the end (compute contact/atom, the same count for both
    styles)."""
    args = []
    for k, v in variables.items():
        args += ["-var", k, str(v)]  # one argv element per value: multi-word values stay whole
    lmp = new_lammps(args=args + ["-var", "nsteps", "0"])
    try:
        lmp.file(str(deck))
        t = time.perf_counter()
        lmp.command(f"run {steps}")
        elapsed = time.perf_counter() - t
        lmp.command("compute bench_cc all contact/atom")
        lmp.command("compute bench_nc all reduce sum c_bench_cc")
        lmp.command("run 0 post no")
        return elapsed, lmp.extract_compute("bench_nc", 0, 0) / 2, lmp.extract_global("dt")
    finally:
        lmp.close()


def speed_table(repeats, steps):
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "two_bpca.data"
        n = collision_data(data)
        ours, base, dts = [], [], set()
        for _ in range(repeats):
            # the normal contact alone (the deck's friction off), both at dt = T/50 (ndt 50)
            t, _, dt = timed_run(deck_path("aggregate_collision.in"),
                              {"data": data, "final": Path(tmp) / "f.dump", "friction": "off",
                               "ndt": 50, "restart_out": Path(tmp) / "f.restart"}, steps)
            ours.append(t)
            dts.add(dt)
            t, _, dt = timed_run(HERE / "granular_baseline.in", {"data": data, "ndt": 50}, steps)
            base.append(t)
            dts.add(dt)
    if len(dts) != 1:
        raise SystemExit(f"bench_pair: the two styles ran at different timesteps {sorted(dts)}")
    mo, mb = statistics.median(ours), statistics.median(base)
    spread = lambda x: (max(x) - min(x)) / statistics.median(x)  # noqa: E731
    print(f"\nspeed: {n} atoms, {steps} steps after contact, median of {repeats}, "
          f"dt = {dts.pop():.6g} s (T/50) for both")
    print(f"  jkr/dt (normal, asperity, damping) : {n * steps / mo:12.4g} atom-steps/s ({mo:.3f} s)")
    print(f"  granular jkr + mass_velocity       : {n * steps / mb:12.4g} atom-steps/s ({mb:.3f} s)")
    print(f"  ratio jkr/dt / granular            : {mb / mo:.2f}")
    print(f"  spread (max-min)/median of the repeats: jkr/dt {spread(ours):.0%}, "
          f"granular {spread(base):.0%}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--skip-threshold", action="store_true")
    args = ap.parse_args()
    if not args.skip_threshold:
        threshold_table()
    speed_table(args.repeats, args.steps)


if __name__ == "__main__":
    main()
