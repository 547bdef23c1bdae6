"""Is "all dofs >= 3x pair_style granular" (issue 11) reachable with the contact-pointer model?

Times, interleaved in one session on bench_friction.py's scene (two 1000-grain BPCA head-on at
1 m/s, the same data file, dt and steps for every run):

  granular   pair_style granular, jkr + mindlin + rolling sds + twisting sds (bench_friction's
             "all" mapping)
  normal     pair jkr/dt alone (friction off)
  all        pair jkr/dt + fix rolling/dt, every dof

and turns them into nanoseconds per contact and step: each run's time over the steps and the
contacts of the all-dofs run (its overlapping pairs at the end, compute contact/atom; in this
scene the count stays within 0.2 % of its start value, and the other runs' counts are printed
beside it). Then

  friction now      = all - normal                  what the tangential dofs cost today
  budget            = granular / 3 - normal         what 3x granular leaves them, with the
                                                    normal contact as fast as it is now

and runs benchmarks/friction_floor (built with the kernel tests) on as many contacts, once in
every repeat (the medians over the repeats are printed): the
friction step's arithmetic alone, as the plugin's kernels do it and as vectorised loops
(SSE2, AVX2) over contiguous arrays, and the same in the contact store's layout (gathers of
the records and the grains' rotation matrices and spins, torques and forces added per contact).
budget / floor < 1 means that even that loop alone does not fit the budget.

    .venv/bin/python benchmarks/bench_friction_floor.py [--repeats 5] [--steps 3000]
        [--floor build/dev/friction_floor]
"""

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_friction import friction_ndt, mapping, variants  # noqa: E402  (the same scene and dt)
from bench_pair import collision_data, timed_run  # noqa: E402
from dustagg.decks import deck_path  # noqa: E402


LAYOUTS = ("contiguous", "store", "store-spins", "contact-order")
VARIANTS = ("product", "soa", "soa-avx2", "commit")


def floor_rows(exe, n, steps, trials):
    """friction_floor's rows, {(layout, variant): ns per contact-step}, and its raw output."""
    out = subprocess.run([str(exe), str(n), str(steps), str(trials)], capture_output=True,
                         text=True)
    if out.returncode != 0:
        raise SystemExit(f"bench_friction_floor: {exe} failed (exit {out.returncode}):\n"
                         f"{out.stdout}{out.stderr}")
    rows, layout = {}, None
    for line in out.stdout.splitlines():
        m = re.match(r"\s*layout ([a-z-]+):", line)
        if m:
            layout = m.group(1)
        m = re.match(r"\s+(product|soa-avx2|soa|commit)\s+([0-9.]+)", line)
        if m and layout:
            rows[(layout, m.group(1))] = float(m.group(2))
    missing = [k for k in (("contiguous", "product"), ("store", "product")) if k not in rows]
    if missing:
        raise SystemExit(f"bench_friction_floor: {exe} printed no rows {missing}:\n{out.stdout}")
    return rows, out.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--floor", default=str(HERE.parent / "build" / "dev" / "friction_floor"),
                    help="the friction_floor executable (default: build/dev/friction_floor)")
    ap.add_argument("--floor-steps", type=int, default=1000)
    ap.add_argument("--floor-trials", type=int, default=3)
    args = ap.parse_args()
    for name in ("repeats", "steps", "floor_steps", "floor_trials"):
        if getattr(args, name) < 1:
            ap.error(f"--{name.replace('_', '-')} must be >= 1 (got {getattr(args, name)})")
    exe = Path(args.floor)
    if not exe.is_file():
        ap.error(f"--floor {exe}: no such executable (build it: cmake --build build/dev "
                 "--target friction_floor)")

    m = mapping()
    ndt = friction_ndt(m)  # bench_friction.py's step: every run uses it
    _, tang, roll, twist = variants(m)["all"]
    times = {"granular": [], "normal": [], "all": []}
    contacts = {}
    dts = set()
    floors = {}
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "two_bpca.data"
        natoms = collision_data(data)
        common = {"data": data, "ndt": repr(ndt)}
        ours = dict(common, final=Path(tmp) / "f.dump", restart_out=Path(tmp) / "f.restart",
                    energies=Path(tmp) / "e.txt")
        for _ in range(args.repeats):
            for name in times:
                if name == "granular":
                    t, nc, d = timed_run(HERE / "granular_baseline.in",
                                         dict(common, tangential=tang, rolling=roll,
                                              twisting=twist), args.steps)
                else:
                    t, nc, d = timed_run(deck_path("aggregate_collision.in"),
                                         dict(ours, friction="off" if name == "normal" else "on"),
                                         args.steps)
                times[name].append(t)
                contacts[name] = nc
                dts.add(d)
            # the floor in the same repeat (the machine's speed drifts: each repeat pairs them)
            rows, raw = floor_rows(exe, round(contacts["all"]), args.floor_steps,
                                   args.floor_trials)
            for k, v in rows.items():
                floors.setdefault(k, []).append(v)
    if max(dts) / min(dts) - 1 > 1e-9:
        raise SystemExit(f"bench_friction_floor: the runs used different dt: {sorted(dts)}")
    # one count for every run (the friction's contacts, of the all-dofs run): the ratios of
    # these numbers are the ratios of the runs' times, as in bench_friction.py
    nc = round(contacts["all"])
    per = {k: statistics.median(v) / (args.steps * nc) * 1e9 for k, v in times.items()}
    spread = {k: (max(v) - min(v)) / statistics.median(v) for k, v in times.items()}
    now = per["all"] - per["normal"]
    budget = per["granular"] / 3 - per["normal"]
    rows = {k: statistics.median(v) for k, v in floors.items()}

    print(f"friction floor: {natoms} atoms (two 1000-grain BPCA, head-on 1 m/s), {args.steps} "
          f"steps at dt = {min(dts):.6g} s, median of {args.repeats}, interleaved")
    print(f"  contacts (overlapping pairs at the end): granular {contacts['granular']:.0f}, "
          f"normal {contacts['normal']:.0f}, all {contacts['all']:.0f}")
    print(f"  ns per contact and step (the whole run: pair, integration, neighbour lists; "
          f"over {nc} contacts):")
    for k, label in (("granular", "granular, all dofs"), ("normal", "jkr/dt, normal only"),
                     ("all", "jkr/dt + rolling/dt, all dofs")):
        print(f"    {label:<32}{per[k]:9.2f}   (spread {spread[k]:.0%})")
    print(f"  granular / all = {per['granular'] / per['all']:.2f}, "
          f"granular / normal = {per['granular'] / per['normal']:.2f}")
    print(f"  friction now (all - normal):            {now:9.2f} ns")
    print(f"  budget for 3x (granular/3 - normal):    {budget:9.2f} ns")
    print(f"  friction_floor {nc} {args.floor_steps} {args.floor_trials} in every repeat, median: the "
          "friction step alone [ns per contact-step] (commit: the part of the row that adds "
          "forces and torques)")
    print(f"    {'layout':<15}" + "".join(f"{v:>10}" for v in VARIANTS))
    for layout in LAYOUTS:
        vals = [rows.get((layout, v)) for v in VARIANTS]
        print(f"    {layout:<15}" + "".join(f"{x:10.2f}" if x is not None else f"{'-':>10}"
                                               for x in vals))
    loops = {k: v for k, v in rows.items() if k[1] != "commit"}
    (bl, bv), best = min(loops.items(), key=lambda kv: kv[1])
    gathered = {k: v for k, v in loops.items() if k[0] != "contiguous"}
    (gl, gv), gbest = min(gathered.items(), key=lambda kv: kv[1])
    if budget > 0:
        print(f"  budget / fastest row ({bl}, {bv}) = {budget / best:.2f}; budget / fastest row "
              f"that gathers the grains' data ({gl}, {gv}) = {budget / gbest:.2f}")
        print("  (< 1: that loop alone takes more than 3x granular leaves the friction)")
    else:
        print("  budget <= 0: in this run the normal contact alone took more than a third of "
              "granular's time (the machine's speed drifts: repeat with more --repeats)")
    print(f"  friction now / the plugin's kernels in the store layout = "
          f"{now / rows[('store', 'product')]:.2f}")
    # what the all-dofs ratio would be with the friction step at that row's cost and
    # everything else as now (the loop's friction overhead beyond the kernels kept)
    over = now - rows[("store", "product")]
    est = per["normal"] + over + gbest
    print(f"  all dofs with the friction kernels at the fastest gathering row, the rest as now: "
          f"granular / all = {per['granular'] / est:.2f} (now {per['granular'] / per['all']:.2f})")
    print("  friction_floor's own output, last repeat:")
    for line in raw.splitlines():
        print("    " + line)


if __name__ == "__main__":
    main()
