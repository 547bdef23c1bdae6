#!/usr/bin/env python
"""Run time against error (issue 5): for each observable, sweep the timestep dt = T/ndt
(T = normal pair period of two like 0.6 um silica grains) with pair jkr/dt and with LAMMPS'
pair_style granular (closest equivalent parameters, dustagg.numerics.style_commands) in the
same session, take the smallest dt of each style as its reference, and write the relative
error against the wall time of the runs (CSV + PNG in docs/benchmarks/, a Markdown table).

    PYTHONPATH=workflows .venv/bin/python benchmarks/bench_accuracy.py all --quick   # ~10 min
    PYTHONPATH=workflows .venv/bin/python benchmarks/bench_accuracy.py all           # full (hours)
    PYTHONPATH=workflows .venv/bin/python benchmarks/bench_accuracy.py threshold|restitution|
        sound|drift|aggregate|costs [--quick]       # one part
    PYTHONPATH=workflows .venv/bin/python benchmarks/bench_accuracy.py plot   # plots + table from CSVs
    PYTHONPATH=workflows .venv/bin/python benchmarks/bench_accuracy.py aggregate --agg-n 200 \
        --agg-orientations 8 --agg-ndt-sliding 25,50,100 --agg-b 0.75 --agg-styles jkr/dt \
        --agg-settle 30 --agg-tag _n200_b0.75 --no-plot   # one aggregate sweep of chosen size
    PYTHONPATH=workflows .venv/bin/python benchmarks/bench_accuracy.py aggtable --runs \
        docs/benchmarks/accuracy_aggregate_n200_b*_runs.csv   # mean +- s.e. per dt, paired diffs
    PYTHONPATH=workflows .venv/bin/python benchmarks/bench_accuracy.py aggregate --agg-jobs 2 \
        --agg-tag _n1000 --agg-resume --no-plot   # the full mode's aggregates: 2 x 1000 grains,
        # 3 head-on + 2 b = 0.75 b_max orientations, jkr/dt T/10..T/400, granular T/10..T/230,
        # two collisions side by side (~2 h on 2 cores); --agg-resume continues a killed sweep
    PYTHONPATH=workflows .venv/bin/python benchmarks/bench_accuracy.py plot --agg-tag _n1000

Observables: sticking threshold grain-grain and grain-wall (bisection to 1e-4), coefficient
of restitution at twice each style's reference threshold, sound speed along a 50-grain chain
(arrival: last grain's velocity reaches half its first maximum), energy drift per 1e5 steps
with all dissipation off (the chain with random velocities), and for two BPCA aggregates at
1 m/s, head-on and b = 0.75 b_max, averaged over orientations: largest fragment mass
fraction, number of fragments, phi_sigma of the largest fragment, fraction of the impact
energy dissipated. With friction on, the sliding mode (period T_s = T/2.3) is the shortest:
those runs sweep ndt from 25 and pair jkr/dt refuses dt > T_s/10 (dt_check).
`costs`: time per step of each option of a collision deck (friction dofs, damping, neighbor
skin/binning/sort, newton, 2 MPI ranks vs 2 OpenMP threads), medians of repeats, interleaved.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "workflows"))

import numpy as np  # noqa: E402

from dustagg import numerics as nm  # noqa: E402

OUT = ROOT / "docs" / "benchmarks"
NDT_FULL = [10, 20, 35, 50, 75, 100, 200, 400]
NDT_QUICK = [10, 20, 50, 100, 200, 400]
FIELDS = ["observable", "style", "ndt", "dt_over_T", "value", "reference", "rel_error",
          "sem_rel", "wall_s", "note"]


def write_csv(name, rows):
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"accuracy_{name}.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in FIELDS})
    print(f"  -> {path.relative_to(ROOT)}")
    return path


def add_errors(rows):
    """Reference = the value at the largest ndt of each (observable, style)."""
    keys = {(r["observable"], r["style"]) for r in rows}
    for key in keys:
        group = [r for r in rows if (r["observable"], r["style"]) == key and r["value"] != ""]
        if not group:
            continue
        ref = max(group, key=lambda r: r["ndt"])
        for r in group:
            r["reference"] = ref["value"]
            den = abs(ref["value"]) if ref["value"] != 0 else 1.0
            r["rel_error"] = abs(r["value"] - ref["value"]) / den
    return rows


def log(msg):
    print(msg, flush=True)


# ------------------------------------------------------------------ two grains
def part_threshold(ndts, quick):
    rows = []
    for style in nm.STYLES:
        for kind in ("pair", "wall"):
            for ndt in ndts:
                v, wall = nm.threshold(style, kind, ndt, lo=0.005, hi=20.0, rtol=1e-4)
                rows.append({"observable": f"threshold_{kind}", "style": style, "ndt": ndt,
                             "dt_over_T": 1 / ndt, "value": v, "wall_s": wall})
                log(f"  threshold {kind:4s} {style:8s} ndt {ndt:4d}: {v:.5f} m/s ({wall:.2f} s)")
    return write_csv("threshold", add_errors(rows)), rows


def part_restitution(ndts, quick, thresholds=None):
    rows = []
    for style in nm.STYLES:
        for kind in ("pair", "wall"):
            vref = None
            if thresholds:
                vref = next((r["value"] for r in thresholds if r["style"] == style and
                             r["observable"] == f"threshold_{kind}" and r["ndt"] == max(ndts)), None)
            if vref is None:
                vref, _ = nm.threshold(style, kind, max(ndts), lo=0.005, hi=20.0, rtol=1e-4)
            v = 2.0 * vref
            for ndt in ndts:
                r = nm.impact(style, kind, v, ndt)
                rows.append({"observable": f"restitution_{kind}", "style": style, "ndt": ndt,
                             "dt_over_T": 1 / ndt, "value": r.restitution, "wall_s": r.wall,
                             "note": f"v = {v:.4f} m/s"})
                log(f"  restitution {kind:4s} {style:8s} ndt {ndt:4d}: e = {r.restitution:.5f}")
    return write_csv("restitution", add_errors(rows)), rows


def part_sound(ndts, quick):
    rows = []
    for style in nm.STYLES:
        for ndt in ndts:
            r = nm.chain_sound(style, ndt)
            rows.append({"observable": "sound_speed", "style": style, "ndt": ndt,
                         "dt_over_T": 1 / ndt, "value": r["c"], "wall_s": r["wall"],
                         "note": f"c0 = {r['c0']:.2f} m/s"})
            log(f"  sound {style:8s} ndt {ndt:4d}: c = {r['c']:.3f} m/s (c0 {r['c0']:.3f})")
    return write_csv("sound", add_errors(rows)), rows


def part_drift(ndts, quick):
    rows = []
    for style in nm.STYLES:
        for ndt in ndts:
            r = nm.chain_energy_drift(style, ndt, nsteps=100_000)
            # the drift is itself the error: no reference is subtracted
            rows.append({"observable": "energy_drift", "style": style, "ndt": ndt,
                         "dt_over_T": 1 / ndt, "value": r["drift"], "reference": 0.0,
                         "rel_error": abs(r["drift"]), "wall_s": r["wall"],
                         "note": f"spread {r['spread']:.3g}"})
            log(f"  drift {style:8s} ndt {ndt:4d}: {r['drift']:.3e} per 1e5 steps "
                f"(spread {r['spread']:.2e}, {r['wall']:.1f} s)")
    return write_csv("drift", rows), rows


# ------------------------------------------------------------------ aggregates
AGG_OBS = ("largest_fraction", "n_fragments", "phi_sigma_largest", "dissipated_fraction")


def _hitting_seeds(n, b, count, limit=500):
    """The first ``count`` orientation seeds whose straight paths meet at ``b``."""
    seeds = []
    for seed in range(1, limit + 1):
        c = nm.AggregateCollision(n=n, dv=1.0, b_over_bmax=b, orientation_seed=seed)
        if not nm._collision_setup(c).geometric_miss:
            seeds.append(seed)
            if len(seeds) == count:
                break
    return seeds


def _agg_collision(job):
    """One collision of the aggregate sweep (a worker of the pool): (b, style, ndt, seed, n,
    settle) -> (job, outcome or None, note)."""
    b, style, ndt, seed, n, settle = job
    c = nm.AggregateCollision(n=n, dv=1.0, b_over_bmax=b, orientation_seed=seed,
                              friction=True, settle_periods=settle)
    try:
        return job, nm.aggregate_collision(style, ndt, c), ""
    except Exception as exc:  # pair jkr/dt's dt check refuses the run, or LAMMPS fails
        return job, None, "refused: " + str(exc).strip().split("\n")[0][:100]


def _agg_means(raw, notes, n, tag):
    """Means over orientations per (b, style, ndt) against each style's smallest dt, in the
    format of the other parts: ``accuracy_aggregate<tag>.csv``. ``raw``: one dict per
    collision (the runs CSV); ``notes``: {(b, style, ndt): why no collision ran}."""
    bs = sorted({r["b"] for r in raw} | {k[0] for k in notes})
    styles = [s_ for s_ in nm.STYLES if any(r["style"] == s_ for r in raw)
              or any(k[1] == s_ for k in notes)]
    rows = []
    for b in bs:
        for style in styles:
            rb = [r for r in raw if r["b"] == b and r["style"] == style]
            per_ndt = {}
            for ndt in sorted({r["ndt"] for r in rb} | {k[2] for k in notes if k[:2] == (b, style)}):
                outs = [r for r in rb if abs(r["ndt"] - ndt) < 1e-9]
                per_ndt[ndt] = (outs, sum(o["wall"] for o in outs), notes.get((b, style, ndt), ""))
            valid = {k: v for k, v in per_ndt.items() if v[0]}
            for key in AGG_OBS:
                if not valid:
                    continue
                ref_ndt = max(valid)
                ref_vals = np.array([o[key] for o in valid[ref_ndt][0]], dtype=float)
                ref_vals = ref_vals[np.isfinite(ref_vals)]
                ref = float(ref_vals.mean()) if len(ref_vals) else float("nan")
                sem = (float(ref_vals.std(ddof=1)) / math.sqrt(len(ref_vals))
                       if len(ref_vals) > 1 else float("nan"))
                for ndt, (outs, wall, note) in per_ndt.items():
                    row = {"observable": f"agg_b{b}_{key}", "style": style, "ndt": ndt,
                           "dt_over_T": 1 / ndt, "wall_s": wall, "note": note}
                    if outs:
                        val = float(np.nanmean([o[key] for o in outs]))
                        row.update(value=val, reference=ref,
                                   rel_error=abs(val - ref) / abs(ref) if ref else abs(val),
                                   sem_rel=sem / abs(ref) if ref else float("nan"))
                        row["note"] = f"n={n} x2, {len(outs)} orientations"
                    rows.append(row)
    return write_csv(f"aggregate{tag}", rows), rows


def part_aggregate(ndts_unused, quick, opts=None):
    """``opts`` (from the --agg-* options) overrides the quick/full sizes: n, n_orient
    (first hitting seeds, one count for every b or one per b), ndt (T/ndt for every style) and
    ndt_granular (for granular only), b values, styles, settle, tag (file names), jobs
    (collisions run side by side, one process each), resume (keep the collisions already in
    the runs CSV and append the missing ones)."""
    if quick:
        n, n_orient, ndts, settle = 50, (4,), [25, 50, 115, 230], 30.0
    else:
        n, n_orient, ndts, settle = 1000, (3, 2), [10, 20, 25, 50, 115, 400], 30.0
    bs, styles, tag, jobs, resume = (0.0, 0.75), nm.STYLES, "", 1, False
    ndt_gran = None if quick else [10, 20, 25, 50, 115, 230]
    opts = opts or {}
    n = opts.get("n") or n
    ndts = opts.get("ndt") or ndts
    ndt_gran = opts.get("ndt_granular") or (ndt_gran if not opts.get("ndt") else None)
    settle = opts.get("settle") or settle
    bs = opts.get("b") or bs
    styles = opts.get("styles") or styles
    tag = opts.get("tag") or ""
    n_orient = opts.get("n_orient") or n_orient
    jobs = opts.get("jobs") or jobs
    resume = bool(opts.get("resume"))
    if len(n_orient) not in (1, len(bs)):
        raise SystemExit(f"bench_accuracy aggregate: --agg-orientations {n_orient} must be one "
                         f"count or one per --agg-b value {bs}")
    OUT.mkdir(parents=True, exist_ok=True)
    runs_path = OUT / f"accuracy_aggregate{tag}_runs.csv"
    done, raw = set(), []
    if resume and runs_path.is_file():
        with open(runs_path) as fh:
            for r in csv.DictReader(fh):
                r = {k: (v if k == "style" else float(v) if k != "finite" else v == "True")
                     for k, v in r.items()}
                raw.append(r)
                done.add((r["b"], r["style"], round(r["ndt"], 6), int(r["seed"])))
        log(f"  resuming: {len(raw)} collisions already in {runs_path.name}")
    todo = []
    for i, b in enumerate(bs):
        count = n_orient[i if len(n_orient) > 1 else 0]
        seeds = _hitting_seeds(n, b, count)
        log(f"  b={b}: orientation seeds (first {count} that hit) {seeds}")
        for style in styles:
            for ndt in (ndt_gran if style == "granular" and ndt_gran else ndts):
                for seed in seeds:
                    if (b, style, round(ndt, 6), seed) not in done:
                        todo.append((b, style, ndt, seed, n, settle))
    todo.sort(key=lambda j: -j[2])  # longest first: the pool finishes together
    notes = {}
    fields = None
    fh = open(runs_path, "a" if resume and raw else "w", newline="")
    writer = None
    if resume and raw:
        fields = list(raw[0].keys())
        writer = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")

    def finished(job, o, note):
        nonlocal writer
        b, style, ndt, seed = job[:4]
        if o is None:
            notes[(b, style, ndt)] = note
            log(f"    b={b} {style} ndt {ndt:g} seed {seed}: {note}")
            return
        raw.append({"b": b, "style": style, "ndt": ndt, "seed": seed, **o})
        if writer is None:  # every collision as it finishes (partial runs survive)
            writer = csv.DictWriter(fh, fieldnames=list(raw[-1].keys()))
            writer.writeheader()
        writer.writerow(raw[-1])
        fh.flush()
        log(f"    b={b} {style} ndt {ndt:g} seed {seed}: "
            + " ".join(f"{k}={o[k]:.4g}" for k in AGG_OBS)
            + f" steps {o['steps']} ({o['wall']:.1f} s)")

    log(f"  {len(todo)} collisions to run, {jobs} at a time")
    try:
        if jobs > 1:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as ex:
                for fut in as_completed([ex.submit(_agg_collision, j) for j in todo]):
                    finished(*fut.result())
        else:
            for j in todo:
                finished(*_agg_collision(j))
    finally:
        fh.close()
    return _agg_means(raw, notes, n, tag)


# ------------------------------------------------------------------ costs
def _cost_deck(data, variant, steps):
    g = nm.SILICA
    T = g.period
    fr = {"roll": "on", "slide": "on", "twist": "on"}
    style_kw = {"damping": True, "friction": fr}
    skin, binning, sort, newton, neigh = 0.1, "bin", None, "on", "every 1 delay 0 check yes"
    if variant == "friction off":
        style_kw["friction"] = False
    elif variant.endswith(" off") and variant.split()[0] in fr:
        style_kw["friction"] = {**fr, variant.split()[0]: "off"}
    elif variant == "damping off":
        style_kw["damping"] = False
    elif variant.startswith("skin "):
        skin = float(variant.split()[1])
    elif variant == "nsq":
        binning = "nsq"
    elif variant == "sort off":
        sort = "atom_modify sort 0 0.0"
    elif variant == "newton off":
        newton = "off"
    elif variant == "neigh every 1 check no":
        neigh = "every 1 delay 0 check no"
    dt = nm.SILICA.sliding_period / 50 if style_kw["friction"] else T / 50
    lines = ["units si", "atom_style sphere", "atom_modify map array", "boundary s s s",
             "comm_modify vel yes", f"newton {newton}", f"read_data {data}"]
    if sort:
        lines.append(sort)
    lines += nm.style_commands("jkr/dt", g, **style_kw)
    lines += [f"neighbor {skin * g.r!r} {binning}", f"neigh_modify {neigh}",
              "fix nve all nve/sphere", f"timestep {dt!r}", "thermo 0", f"run {steps}"]
    return "\n".join(lines) + "\n"


def _loop_time(text):
    m = re.search(r"Loop time of ([0-9.eE+-]+) on", text)
    if not m:
        raise RuntimeError("bench_accuracy costs: no 'Loop time' in the LAMMPS output:\n"
                           + text[-1500:])
    return float(m.group(1))


COST_VARIANTS = ["default", "roll off", "slide off", "twist off", "friction off", "damping off",
                 "skin 0.05", "skin 0.3", "skin 1.0", "nsq", "sort off", "newton off",
                 "neigh every 1 check no", "mpi 2 ranks", "omp 2 threads"]


def part_costs(ndts_unused, quick, variants=None, tag=""):
    """``variants``: a subset of COST_VARIANTS ("default" always runs, as the baseline);
    written to ``accuracy_costs<tag>.csv``."""
    from dustagg.campaign.placement import collision_setup

    n, steps, repeats = (300, 1000, 3) if quick else (1000, 2000, 5)
    bindir = Path(sys.prefix) / "bin"
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = f"{Path(sys.prefix) / 'lib'}:{env.get('LD_LIBRARY_PATH', '')}"
    env["OMP_NUM_THREADS"] = "1"
    if variants:
        bad = [v for v in variants if v not in COST_VARIANTS]
        if bad:
            raise SystemExit(f"bench_accuracy costs: --cost-variants {bad} unknown; allowed: "
                             f"{', '.join(COST_VARIANTS)}")
        variants = ["default"] + [v for v in variants if v != "default"]
    else:
        variants = COST_VARIANTS
    with tempfile.TemporaryDirectory() as tmp:
        sp = {"aggregates": [{"builder": "bpca", "params": {"n": n, "seed": 11}},
                             {"builder": "bpca", "params": {"n": n, "seed": 12}}],
              "material": "silica", "E_br_convention": "a", "orientation_seed": 1,
              "b_over_bmax": 0.0, "dv": 1.0}
        data = Path(tmp) / "c.data"
        # start one aggregate-radius sum deep into the collision: contacts everywhere
        collision_setup(sp, gap=0.02 * nm.SILICA.r).write_data(data)
        times = {v: [] for v in variants}
        for _ in range(repeats):
            for v in variants:
                deck = Path(tmp) / "in.cost"
                base = "default" if v in ("mpi 2 ranks", "omp 2 threads") else v
                deck.write_text(_cost_deck(data, base, steps))
                cmd = [str(bindir / "lmp"), "-in", str(deck), "-log", "none"]
                e = dict(env)
                if v == "mpi 2 ranks":
                    cmd = [str(bindir / "mpirun"), "-np", "2"] + cmd
                elif v == "omp 2 threads":
                    cmd += ["-sf", "omp", "-pk", "omp", "2"]
                    e["OMP_NUM_THREADS"] = "2"
                p = subprocess.run(cmd, env=e, capture_output=True, text=True)
                if p.returncode != 0:
                    times[v].append(float("nan"))
                    log(f"  costs {v}: failed ({p.stdout[-300:]} {p.stderr[-300:]})")
                    continue
                times[v].append(_loop_time(p.stdout))
        base = statistics.median(times["default"])
        rows = []
        log(f"\n  cost per step, 2 x {n}-grain BPCA in contact at 1 m/s, {steps} steps, "
            f"median of {repeats}")
        log(f"  {'variant':26s} {'s/step':>10s} {'vs default':>10s}")
        for v in variants:
            med = statistics.median(times[v])
            rows.append({"observable": "cost", "style": "jkr/dt", "ndt": 0, "value": med / steps,
                         "reference": base / steps, "rel_error": med / base, "wall_s": med,
                         "note": v})
            log(f"  {v:26s} {med / steps:10.3e} {med / base:10.3f}")
    return write_csv(f"costs{tag}", rows), rows


# ------------------------------------------------------------------ plots and table
def plot_and_table(agg_tag=""):
    """Figure and table from the parts' CSVs; the aggregate panels from
    ``accuracy_aggregate<agg_tag>.csv`` (``--agg-tag``: one tagged sweep)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = []
    for p in sorted(OUT.glob("accuracy_*.csv")):
        # per-collision files and the other aggregate sweeps are not in the plot
        if p.name.startswith("accuracy_costs") or (p.name.startswith("accuracy_aggregate")
                                              and p.name != f"accuracy_aggregate{agg_tag}.csv"):
            continue
        with open(p) as fh:
            for r in csv.DictReader(fh):
                if r["value"] == "":
                    continue
                for k in ("ndt", "dt_over_T", "value", "reference", "rel_error", "wall_s"):
                    r[k] = float(r[k]) if r[k] not in ("", None) else float("nan")
                rows.append(r)
    obs = sorted({r["observable"] for r in rows})
    ncol = 4
    nrow = math.ceil(len(obs) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4 * ncol, 3.2 * nrow), squeeze=False)
    for ax, o in zip(axes.flat, obs):
        for style, mk in (("jkr/dt", "o-"), ("granular", "s--")):
            g = sorted([r for r in rows if r["observable"] == o and r["style"] == style
                        and r["rel_error"] == r["rel_error"]], key=lambda r: r["ndt"])
            g = [r for r in g if r["rel_error"] > 0 or r["observable"] == "energy_drift"]
            if not g:
                continue
            ax.loglog([max(r["wall_s"], 1e-4) for r in g], [max(r["rel_error"], 1e-7) for r in g],
                      mk, label=style)
            for r in g:
                ax.annotate(f"T/{int(r['ndt'])}", (max(r["wall_s"], 1e-4), max(r["rel_error"], 1e-7)),
                            fontsize=6)
        ax.axhline(0.01, color="grey", lw=0.8, ls=":")
        ax.set_title(o, fontsize=9)
        ax.set_xlabel("wall time [s]", fontsize=8)
        ax.set_ylabel("relative error", fontsize=8)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(obs):]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(OUT / "accuracy_error_vs_time.png", dpi=110)
    log(f"  -> {(OUT / 'accuracy_error_vs_time.png').relative_to(ROOT)}")

    ndts = sorted({int(r["ndt"]) for r in rows})
    lines = ["| observable | style | " + " | ".join(f"T/{n}" for n in ndts) + " | largest dt with error < 1 % |",
             "|---|---|" + "---|" * len(ndts) + "---|"]
    for o in obs:
        for style in nm.STYLES:
            g = {int(r["ndt"]): r for r in rows if r["observable"] == o and r["style"] == style}
            if not g:
                continue
            cells = [f"{g[n]['rel_error']:.1e}" if n in g else "" for n in ndts]
            # the largest dt below which every finer dt also stays under 1 %
            ok = None
            for n in sorted(g, reverse=True):
                if g[n]["rel_error"] < 0.01:
                    ok = n
                else:
                    break
            lines.append(f"| {o} | {style} | " + " | ".join(cells) + f" | {'T/' + str(ok) if ok else '-'} |")
    table = "\n".join(lines) + "\n"
    (OUT / "accuracy_table.md").write_text(table)
    print(table)
    log(f"  -> {(OUT / 'accuracy_table.md').relative_to(ROOT)}")


def aggregate_dt_table(paths, out=None):
    """Per b, style and observable, from per-collision CSVs (``accuracy_aggregate<tag>_runs.csv``):
    mean +- standard error over orientations at each dt, the relative difference of the means
    to the smallest dt, its standard error (both means' errors combined), and the paired
    difference (same orientation at both dt) with its standard error, all relative to the
    reference mean. Writes ``out`` (default ``accuracy_aggregate_dt_table.md`` next to the
    first CSV)."""
    raw = []
    for p in paths:
        with open(p) as fh:
            raw += list(csv.DictReader(fh))
    ratio = nm.SILICA.period / nm.SILICA.sliding_period
    lines = ["| b/b_max | style | observable | dt = T/k (T_s/k) | orientations | mean ± s.e. | "
             "rel. diff. of means to the smallest dt (± s.e.) | paired rel. diff. (± s.e.) | "
             "resolved (> 2 s.e.)? |",
             "|---|---|---|---|---|---|---|---|---|"]
    for b in sorted({float(r["b"]) for r in raw}):
        for style in [s_ for s_ in nm.STYLES if any(r["style"] == s_ for r in raw)]:
            rb = [r for r in raw if float(r["b"]) == b and r["style"] == style]
            if not rb:
                continue
            ndts = sorted({float(r["ndt"]) for r in rb})
            ref_ndt = max(ndts)
            for key in AGG_OBS:
                by = {nd: {int(float(r["seed"])): float(r[key]) for r in rb
                           if float(r["ndt"]) == nd} for nd in ndts}
                ref = np.array(list(by[ref_ndt].values()))
                ref = ref[np.isfinite(ref)]
                mref = ref.mean() if len(ref) else float("nan")
                sref = ref.std(ddof=1) / math.sqrt(len(ref)) if len(ref) > 1 else float("nan")
                for nd in ndts:
                    v = np.array([x for x in by[nd].values() if math.isfinite(x)])
                    m = v.mean() if len(v) else float("nan")
                    se = v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else float("nan")
                    head = (f"| {b:g} | {style} | {key} | T/{nd:.0f} (T_s/{nd / ratio:.3g}) | "
                            f"{len(v)} | {m:.4g} ± {se:.2g} | ")
                    if nd == ref_ndt:
                        lines.append(head + "reference | | |")
                        continue
                    d = (m - mref) / abs(mref)
                    sd = math.hypot(se, sref) / abs(mref)
                    common = [s_ for s_ in sorted(set(by[nd]) & set(by[ref_ndt]))
                              if math.isfinite(by[nd][s_]) and math.isfinite(by[ref_ndt][s_])]
                    pd = np.array([by[nd][s_] - by[ref_ndt][s_] for s_ in common]) / abs(mref)
                    pm = pd.mean() if len(pd) else float("nan")
                    ps = pd.std(ddof=1) / math.sqrt(len(pd)) if len(pd) > 1 else float("nan")
                    res = "yes" if (abs(d) > 2 * sd or abs(pm) > 2 * ps) else "no"
                    lines.append(head + f"{d:+.2%} ± {sd:.2%} | {pm:+.2%} ± {ps:.2%} | {res} |")
    table = "\n".join(lines) + "\n"
    out = Path(out) if out else Path(paths[0]).parent / "accuracy_aggregate_dt_table.md"
    out.write_text(table)
    print(table)
    log(f"  -> {out}")


PARTS = {"threshold": part_threshold, "restitution": part_restitution, "sound": part_sound,
         "drift": part_drift, "aggregate": part_aggregate, "costs": part_costs}


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("part", choices=[*PARTS, "all", "plot", "aggtable"])
    ap.add_argument("--quick", action="store_true", help="small sizes (~10 min for `all`)")
    g = ap.add_argument_group("aggregate part only (override the quick/full sizes)")
    g.add_argument("--agg-n", type=int, help="grains per aggregate")
    g.add_argument("--agg-orientations", type=lambda s: tuple(int(x) for x in s.split(",")),
                   help="use the first N orientation seeds that hit: one N, or one per b")
    g.add_argument("--agg-ndt", type=lambda s: [float(x) for x in s.split(",")],
                   help="dt = T/k for each k (comma list), T the normal pair period")
    g.add_argument("--agg-ndt-granular", type=lambda s: [float(x) for x in s.split(",")],
                   help="dt = T/k for pair_style granular only (default: as jkr/dt)")
    g.add_argument("--agg-jobs", type=int, help="collisions run side by side (processes)")
    g.add_argument("--agg-resume", action="store_true",
                   help="keep the collisions already in the runs CSV, run the missing ones")
    g.add_argument("--agg-ndt-sliding", type=lambda s: [float(x) for x in s.split(",")],
                   help="dt = T_s/k for each k (comma list), T_s the sliding period")
    g.add_argument("--agg-b", type=lambda s: tuple(float(x) for x in s.split(",")),
                   help="b/b_max values (comma list)")
    g.add_argument("--agg-styles", type=lambda s: tuple(s.split(",")), help="jkr/dt,granular")
    g.add_argument("--agg-settle", type=float, help="settle time in T")
    g.add_argument("--agg-tag", default="", help="suffix of the output file names")
    g.add_argument("--no-plot", action="store_true", help="skip plot/table")
    c = ap.add_argument_group("costs part only")
    c.add_argument("--cost-variants", type=lambda s: [x.strip() for x in s.split(",")],
                   help="comma list of variants (default: all, see COST_VARIANTS)")
    c.add_argument("--cost-tag", default="", help="suffix of the costs CSV name")
    g.add_argument("--runs", nargs="+", help="aggtable: per-collision CSVs to tabulate")
    g.add_argument("--out", help="aggtable: the Markdown file to write")
    args = ap.parse_args()
    if args.part == "aggtable":
        aggregate_dt_table(args.runs, args.out)
        return
    agg_opts = None
    if args.agg_ndt and args.agg_ndt_sliding:
        raise SystemExit("bench_accuracy aggregate: give --agg-ndt (T units) or "
                         "--agg-ndt-sliding (T_s units), not both")
    if any(v is not None for v in (args.agg_n, args.agg_orientations, args.agg_ndt_sliding,
                                   args.agg_ndt, args.agg_ndt_granular, args.agg_b,
                                   args.agg_styles, args.agg_settle, args.agg_jobs)) \
            or args.agg_tag or args.agg_resume:
        ratio = nm.SILICA.period / nm.SILICA.sliding_period
        agg_opts = {"n": args.agg_n, "n_orient": args.agg_orientations,
                    "ndt": ([k * ratio for k in args.agg_ndt_sliding] if args.agg_ndt_sliding
                            else args.agg_ndt),
                    "ndt_granular": args.agg_ndt_granular,
                    "b": args.agg_b, "styles": args.agg_styles, "settle": args.agg_settle,
                    "tag": args.agg_tag, "jobs": args.agg_jobs, "resume": args.agg_resume}
    ndts = NDT_QUICK if args.quick else NDT_FULL
    t0 = time.perf_counter()
    parts = list(PARTS) if args.part == "all" else ([] if args.part == "plot" else [args.part])
    thresholds = None
    for p in parts:
        log(f"[{p}]")
        if p == "restitution":
            _, rows = part_restitution(ndts, args.quick, thresholds)
        elif p == "aggregate":
            _, rows = part_aggregate(ndts, args.quick, agg_opts)
        elif p == "costs":
            _, rows = part_costs(ndts, args.quick, args.cost_variants, args.cost_tag)
        else:
            _, rows = PARTS[p](ndts, args.quick)
        if p == "threshold":
            thresholds = rows
    if not args.no_plot:
        plot_and_table(args.agg_tag)
    log(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
