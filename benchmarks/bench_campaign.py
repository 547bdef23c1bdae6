"""Collisions per hour: start-at-contact + settled-outcome stop vs a plain deck, and the
defaults against a naive deck.

All variants simulate the same collisions (two BPCA aggregates, default 200 monomers each,
1 m/s, the same orientations and impact parameters) on the same machine in the same process:

* campaign -- :class:`dustagg.campaign.lammps_runner.LammpsRunner` with
  inputs/aggregate_collision.in: placed a surface gap of 0.02 r0 apart, stopped when settled;
* plain -- the same deck, the aggregates ``--apart`` R_out-sums apart along x (same b, same
  orientations), one fixed-length run as long as the slowest campaign run needed plus the
  approach;
* naive (``--naive``) -- as plain, with the deck's neighbor settings left to LAMMPS' defaults
  (the deck without its ``neighbor``/``neigh_modify`` lines: in SI units a skin of 1 mm, i.e.
  every grain a neighbour of every other), what a deck written without thought for the
  neighbour list does: all three slow choices in one measured run.

Prints collisions per hour of each, the speed-ups (median over ``--repeats``) and the outcome
(fragment sizes), so one sees they agree.

    .venv/bin/python benchmarks/bench_campaign.py [--n 200] [--dv 1.0] [--repeats 3] [--naive]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflows"))

from dustagg.analysis import Fragments, read_contact_dump  # noqa: E402
from dustagg.campaign import Campaign, expand_grid  # noqa: E402
from dustagg.campaign.lammps_runner import (CONTACT_ID_COLUMNS, DECK, LammpsRunner,  # noqa: E402
                                            LocalEngine, numerical_parameters, read_final_dump)
from dustagg.plugin import new_lammps  # noqa: E402
from dustagg.campaign.placement import collision_setup  # noqa: E402


def naive_deck(folder: Path) -> Path:
    """inputs/aggregate_collision.in without its neighbor settings (LAMMPS' defaults)."""
    from dustagg.decks import deck_path

    text = deck_path(DECK).read_text().splitlines()
    kept = [ln for ln in text if not ln.startswith(("neighbor ", "neigh_modify "))]
    if len(text) - len(kept) != 2:
        raise SystemExit(f"bench_campaign: expected one neighbor and one neigh_modify line in {DECK}")
    path = folder / "naive_aggregate_collision.in"
    path.write_text("\n".join(kept) + "\n")
    return path


def plain_run(sp, folder: Path, nsteps: int, apart: float, deck: Path | None = None):
    """The same collision set up the ordinary way: far apart, one fixed-length run (with
    ``deck`` instead of the shipped deck if given)."""
    s = collision_setup(sp)
    n1 = s.n1
    shift = apart * sum(s.r_out) - s.x_offset if s.x_offset is not None else 0.0
    s.positions[n1:, 0] += max(shift, 0.0) * 0.5
    s.positions[:n1, 0] -= max(shift, 0.0) * 0.5
    data = folder / "plain.data"
    s.write_data(data)
    num = numerical_parameters(sp)
    variables = {**LammpsRunner.deck_variables(sp, num), "vmax": s.dv, "nsteps": nsteps,
                 "every": nsteps, "contacts_every": nsteps, "start": "data", "data": data,
                 "restart_out": folder / "plain.restart", "final": folder / "plain.dump",
                 "contacts": folder / "plain.contacts", "energies": folder / "plain.energies"}
    t = time.perf_counter()
    if deck is None:
        LocalEngine().run_chunk(variables, folder / "plain.log")
    else:
        args = [a for k, v in variables.items() for a in ("-var", str(k), str(v))]
        lmp = new_lammps(args=args, log=str(folder / "plain.log"))
        lmp.file(str(deck))
        lmp.close()
    wall = time.perf_counter() - t
    fin = read_final_dump(folder / "plain.dump")
    pairs = read_contact_dump(folder / "plain.contacts", id_columns=CONTACT_ID_COLUMNS)[-1].pairs
    frag = Fragments().compute(fin["ids"], pairs)
    return wall, frag.sizes.tolist()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--dv", type=float, default=1.0)
    ap.add_argument("--b", type=float, nargs="+", default=[0.2, 0.5])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--apart", type=float, default=1.0,
                    help="plain deck: extra centre distance in units of R_out,1 + R_out,2")
    ap.add_argument("--naive", action="store_true",
                    help="also run the plain collisions with LAMMPS' default neighbor settings")
    args = ap.parse_args(argv)
    spec = {"base": {"aggregates": [{"builder": "bpca", "params": {"n": args.n, "seed": 1}},
                                    {"builder": "bpca", "params": {"n": args.n, "seed": 2}}],
                     "material": "silica", "orientation_seed": 1, "b_over_bmax": 0.2,
                     "dv": args.dv},
            "grid": {"b_over_bmax": args.b, "orientation_seed": args.seeds}}
    sps = expand_grid(spec)
    speedups, rows = [], []
    for rep in range(args.repeats):
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            camp = Campaign(tmp / "camp")
            t = time.perf_counter()
            camp.run(sps, LammpsRunner(), stop_on_error=True)
            t_camp = time.perf_counter() - t
            res = {r["run_id"]: r for r in camp.results()}
            runs = [camp.init_run(sp) for sp in sps]
            max_steps = max(res[r.id]["extra"]["steps"] for r in runs)
            t_plain, t_naive, outs = 0.0, 0.0, []
            for sp, run in zip(sps, runs):
                r = res[run.id]
                dt = r["extra"]["dt_s"]
                setup = r["extra"]["setup"]
                approach = int(np.ceil(args.apart * sum(setup["R_out"]) / setup["dv"] / dt))
                f = tmp / f"plain_{run.id[:8]}"
                f.mkdir()
                w, sizes = plain_run(sp, f, max_steps + approach, args.apart)
                t_plain += w
                nsizes = []
                if args.naive:
                    fn = tmp / f"naive_{run.id[:8]}"
                    fn.mkdir()
                    w, nsizes = plain_run(sp, fn, max_steps + approach, args.apart,
                                          deck=naive_deck(fn))
                    t_naive += w
                outs.append((sp["b_over_bmax"], sp["orientation_seed"], r["extra"]["stop"],
                             r["extra"]["steps"], r["fragment_sizes"][:6], max_steps + approach,
                             sizes[:6], nsizes[:6]))
            n = len(sps)
            speedups.append(t_plain / t_camp)
            rows.append((t_camp, t_plain, t_naive))
            print(f"repeat {rep + 1}: campaign {n} collisions in {t_camp:.1f} s "
                  f"({3600 * n / t_camp:.0f}/h); plain deck {t_plain:.1f} s "
                  f"({3600 * n / t_plain:.0f}/h); speed-up {t_plain / t_camp:.2f}"
                  + (f"; naive deck {t_naive:.1f} s ({3600 * n / t_naive:.0f}/h), defaults vs "
                     f"naive {t_naive / t_camp:.2f}" if args.naive else ""), flush=True)
            if rep == 0:
                for o in outs:
                    print(f"   b/bmax {o[0]} seed {o[1]}: campaign {o[2]} after {o[3]} steps, "
                          f"largest fragments {o[4]}; plain {o[5]} steps, largest {o[6]}"
                          + (f"; naive largest {o[7]}" if args.naive else ""))
    print(f"median speed-up over {args.repeats} repeats: {statistics.median(speedups):.2f} "
          f"(collisions/h campaign {3600 * len(sps) / statistics.median(r[0] for r in rows):.0f},"
          f" plain {3600 * len(sps) / statistics.median(r[1] for r in rows):.0f}; "
          f"{args.n}+{args.n} monomers, {args.dv} m/s)")
    if args.naive:
        ratios = [r[2] / r[0] for r in rows]
        print(f"median speed-up of the defaults (campaign) against the naive deck: "
              f"{statistics.median(ratios):.2f} (naive vs plain, the neighbour settings alone: "
              f"{statistics.median(r[2] / r[1] for r in rows):.2f}; collisions/h naive "
              f"{3600 * len(sps) / statistics.median(r[2] for r in rows):.0f})")


if __name__ == "__main__":
    main()
