"""Tables of the Paszun & Dominik (2009) recipe study in the publication's format.

The study's collisions (:mod:`dustagg.campaign.recipe_study`) are grouped by what the
publication tabulates -- the *family* (target φσ,ini), the energy node and b/b_max -- and not
by the φσ of the individual aggregates (``CampaignStatistics`` groups by those, which would
split a family whose orientations use different seeds into one set per aggregate pair).
Everything else is the project's one implementation:

* per (family, energy, b): :class:`~.statistics.MassDistribution` over the orientations
  (q by the discrete maximum-likelihood fit, M_r, f_pwl, M_G, σ_G, N_f, C_φ, f_miss; the
  definitions of ``docs/outcomes.md``);
* over b: :func:`~.statistics.ring_average` with the ring weights of
  :func:`~.statistics.ring_weights` (``"rings"``), f_miss with w_k, every hit quantity with
  w_k (1 - f_miss,k) renormalised -- exactly as ``CampaignStatistics.b_averaged``. For the six
  b/b_max = 0, 0.25, 0.5, 0.75, 0.875, 0.95 the ring edges are 0, 0.125, 0.375, 0.625,
  0.8125, 0.9125, 1 and w = 0.015625, 0.125, 0.25, 0.26953125, 0.1725, 0.16734375
  (:data:`STUDY_RING_WEIGHTS`).

``M_G_pooled`` and ``sigma_G_pooled`` average over b differently: the large fragments of all
b are pooled, each b weighted by w_k (1 - f_miss,k) N_f,k (its large fragments per hit), so the
value is the mean (spread) of m/M of a large fragment drawn from the ring-weighted hits; it is
defined whenever some b leaves a large fragment (``M_G`` is undefined when any b with hits
leaves none). ``C_phi_pooled`` likewise weights each b by w_k (1 - f_miss,k) (1 - f_pwl,k),
its large-fragment mass per hit (undefined if a b with large-fragment mass has no C_φ).

Error bars (``<name>_err``) are the jackknife over orientations: with K orientation seeds,
θ_(-k) is the same estimate (per b, or b-averaged) from the collisions of every seed but k,
and err = sqrt((K-1)/K Σ_k (θ_(-k) - mean θ_(-·))²) (NaN for K < 2 or when some θ_(-k) is
undefined). For a plain mean over orientations this is the standard error s/sqrt(K); it also
covers the pooled power-law fit and the hit-conditioned ring average.

Local study: the energy axis is E/(N_µ E_br); ``ejecta_per_projectile`` = small-fragment mass
per projectile mass = f_pwl N / N_p (N_p = min(N1, N2)), averaged over b like f_pwl.

Inputs: campaign folders (each run's ``statepoint.json`` holds ``extra.study``,
``extra.family`` and ``extra.energy``) or folders written by :func:`export_study_tables`
(``collisions.csv``, ``fragments.csv``, ``schema.json`` and ``study_index.csv``).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..atomic import atomic_write_json, atomic_write_text, json_safe
from ._errors import AnalysisError
from .record import CollisionRecord, read_record_tables, write_record_tables
from .statistics import (_STAT_KEYS, MassDistribution, _stop_counts, ring_average,
                         ring_weights)

__all__ = ["PUBLISHED_FILE", "published_values", "STUDY_RING_WEIGHTS", "INDEX_COLUMNS",
           "study_index_from_campaign", "write_study_index", "read_study_index", "load_study",
           "study_tables", "study_cost", "study_recipe", "export_study_tables", "side_by_side_markdown", "write_study_report",
           "TABLE_QUANTITIES"]

PUBLISHED_FILE = Path(__file__).with_name("data") / "paszun_dominik_2009_global.csv"
INDEX_COLUMNS = ("run_id", "study", "family", "energy", "b_over_bmax", "orientation_seed")
#: quantities of the tables: the b-averaged ones of CampaignStatistics, f_miss, and (local)
#: the ejected mass per projectile mass
TABLE_QUANTITIES = tuple(_STAT_KEYS) + ("f_miss", "ejecta_per_projectile", "M_G_pooled",
                                        "sigma_G_pooled", "C_phi_pooled")
#: averaged over b with the large fragments pooled (see study_tables), not per hit
_POOLED = ("M_G_pooled", "sigma_G_pooled", "C_phi_pooled")
#: energy axis of each study's tables (the compaction quantity C_phi is also given on
#: E/(N E_roll) for the global study)
STUDY_AXIS = {"pd09-global": "E_over_N_Ebr", "pd09-local": "E_over_Nmu_Ebr"}
_PUBLISHED_B = (0.0, 0.25, 0.5, 0.75, 0.875, 0.95)
#: ring weights of the publication's six b/b_max (sum 1)
STUDY_RING_WEIGHTS = dict(zip(_PUBLISHED_B, ring_weights(_PUBLISHED_B, "rings").tolist()))


# ------------------------------------------------------------------------------ published
def published_values(path=None) -> list[dict]:
    """Rows of the shipped published-values CSV (``#`` lines are its provenance header):
    ``quantity`` (M_G or C_phi), ``energy_axis``, ``energy``, ``energy_index``,
    ``phi_sigma_ini`` and ``value``."""
    path = Path(path or PUBLISHED_FILE)
    lines = [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    out = []
    for row in csv.DictReader(lines):
        out.append({"quantity": row["quantity"], "energy_axis": row["energy_axis"],
                    "energy": float(row["energy"]), "energy_index": int(row["energy_index"]),
                    "phi_sigma_ini": float(row["phi_sigma_ini"]), "value": float(row["value"])})
    return out


# ------------------------------------------------------------------------------ index
def _index_entry(run_id, sp) -> dict | None:
    ex = sp.get("extra") or {}
    if ex.get("study") not in STUDY_AXIS:
        return None
    return {"run_id": run_id, "study": ex["study"], "family": float(ex["family"]),
            "energy": float(ex["energy"]), "b_over_bmax": float(sp["b_over_bmax"]),
            "orientation_seed": int(sp["orientation_seed"])}


def study_index_from_campaign(root) -> dict[str, dict]:
    """run_id -> index entry of every run folder of ``root`` whose state point belongs to the
    study (``extra.study``); other runs are not in the index."""
    root = Path(root)
    out = {}
    for spf in sorted(root.glob("*/statepoint.json")):
        e = _index_entry(spf.parent.name, json.loads(spf.read_text()))
        if e is not None:
            out[e["run_id"]] = e
    return out


def write_study_index(index: Mapping[str, dict], path) -> Path:
    """``study_index.csv`` (columns :data:`INDEX_COLUMNS`), written atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(INDEX_COLUMNS)
    for rid in sorted(index):
        e = index[rid]
        w.writerow([e["run_id"], e["study"], repr(e["family"]), repr(e["energy"]),
                    repr(e["b_over_bmax"]), e["orientation_seed"]])
    return atomic_write_text(path, buf.getvalue())


def read_study_index(path) -> dict[str, dict]:
    """Inverse of :func:`write_study_index`."""
    path = Path(path)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if rows and tuple(rows[0]) != INDEX_COLUMNS:
        raise AnalysisError(f"read_study_index: {path}: columns {list(rows[0])}, expected "
                            f"{list(INDEX_COLUMNS)}")
    return {r["run_id"]: {"run_id": r["run_id"], "study": r["study"],
                          "family": float(r["family"]), "energy": float(r["energy"]),
                          "b_over_bmax": float(r["b_over_bmax"]),
                          "orientation_seed": int(r["orientation_seed"])} for r in rows}


def load_study(sources: Iterable) -> tuple[list[CollisionRecord], dict[str, dict], list]:
    """Records and index of the study from campaign folders and/or exported folders.

    Returns ``(records, index, notes)``; notes name runs left out (unreadable, or not part of
    the study). A run found in several sources counts once.
    """
    from ..campaign.campaign import Campaign

    records, index, notes, seen = [], {}, [], set()
    for src in sources:
        src = Path(src)
        if (src / "study_index.csv").is_file():
            recs, idx = read_record_tables(src), read_study_index(src / "study_index.csv")
        elif src.is_dir():
            errors: list = []
            recs = Campaign(src).records(errors=errors)
            notes += [f"{src}: run {rid} left out: {msg}" for rid, msg in errors]
            idx = study_index_from_campaign(src)
        else:
            raise FileNotFoundError(f"load_study: {src} is neither a campaign folder nor a "
                                    "folder with study_index.csv")
        for r in recs:
            if r.run_id in seen:
                continue
            if r.run_id not in idx:
                notes.append(f"{src}: run {r.run_id} is not part of the study (no extra.study)")
                continue
            seen.add(r.run_id)
            records.append(r)
            index[r.run_id] = idx[r.run_id]
    return records, index, notes


def export_study_tables(roots: Sequence, out) -> dict:
    """Compact tables of the finished study runs of ``roots`` (for committing a slice):
    ``collisions.csv``, ``fragments.csv``, ``schema.json`` (:func:`write_record_tables`) and
    ``study_index.csv``. ``extra.removed.list`` (every removed fragment's members and
    motion, kept in the run folder's ``removed/*.json``) is left out of ``extra``; its counts
    stay."""
    records, index, notes = load_study(roots)
    if not records:
        raise AnalysisError(f"export_study_tables: no finished study runs in {list(roots)}")
    out = Path(out)
    compact = []
    for r in records:
        extra = dict(r.extra)
        if isinstance(extra.get("removed"), dict) and "list" in extra["removed"]:
            # the per-fragment list of removed fragments (removed/*.json of the run folder)
            # is most of a shattered run's record; the counts stay
            extra["removed"] = {k: v for k, v in extra["removed"].items() if k != "list"}
        compact.append(CollisionRecord.from_dict({**r.to_dict(), "extra": extra}))
    files = {k: str(v) for k, v in write_record_tables(compact, out).items()}
    files["study_index"] = str(write_study_index(index, out / "study_index.csv"))
    for n in notes:
        print(f"export: {n}")
    return files


# ------------------------------------------------------------------------------ tables
def _set_stats(recs, md_kwargs) -> dict:
    md = MassDistribution(**md_kwargs).compute(recs)
    d = md.as_dict()
    n_p = min(recs[0].N1, recs[0].N2)
    d["ejecta_per_projectile"] = (d["f_pwl"] * recs[0].N / n_p
                                  if d["f_pwl"] is not None and math.isfinite(d["f_pwl"])
                                  else float("nan"))
    d["M_G_pooled"], d["sigma_G_pooled"] = d["M_G"], d["sigma_G"]   # per b: the same
    d["C_phi_pooled"] = d["C_phi"]
    return d


def _loo(recs, full: dict, md_kwargs) -> dict:
    """Statistics of a leave-one-orientation-out set; q is undefined (NaN) there when its fit
    status differs from the full set's (a fit that became "too few" gives q = 0 by convention,
    which is no estimate of q's scatter)."""
    d = _set_stats(recs, md_kwargs)
    if d["q_fit_status"] != full["q_fit_status"]:
        d["q"] = float("nan")
    return d


def _b_average(per_b: Sequence[dict]) -> dict:
    """Ring average over the rows of one (family, energy), as CampaignStatistics does."""
    b = [r["b_over_bmax"] for r in per_b]
    fm = np.array([r["f_miss"] for r in per_b], dtype=float)
    out = {"f_miss": ring_average(fm, b, "rings")}
    for q in TABLE_QUANTITIES:
        if q == "f_miss" or q in _POOLED:
            continue
        vals = np.array([np.nan if r[q] is None else r[q] for r in per_b], dtype=float)
        out[q] = ring_average(vals, b, "rings", conditional_weights=1 - fm)
    # the large fragments of every b pooled: weights w_k (1 - f_miss,k) N_f,k (large
    # fragments per hit), mean and spread of m/M over that ring-weighted population
    nf = np.nan_to_num(np.array([r["N_f"] for r in per_b], dtype=float))
    c = np.where(np.isfinite(fm), 1 - fm, 0.0) * nf
    mg = np.array([r["M_G"] for r in per_b], dtype=float)
    sg = np.array([r["sigma_G"] for r in per_b], dtype=float)
    mean = ring_average(mg, b, "rings", conditional_weights=c)
    second = ring_average(sg ** 2 + mg ** 2, b, "rings", conditional_weights=c)
    # C_phi with each b weighted by its large-fragment mass per hit: w_k (1 - f_miss,k)
    # (1 - f_pwl,k)
    fp = np.array([np.nan if r["f_pwl"] is None else r["f_pwl"] for r in per_b], dtype=float)
    cm = np.where(np.isfinite(fm), 1 - fm, 0.0) * np.nan_to_num(1 - fp)
    cphi = np.array([np.nan if r["C_phi"] is None else r["C_phi"] for r in per_b], dtype=float)
    cm = np.where(np.isfinite(cphi), cm, np.where(cm > 0, np.nan, 0.0))
    out["C_phi_pooled"] = (float("nan") if np.any(np.isnan(cm)) else
                           ring_average(cphi, b, "rings", conditional_weights=cm))
    out["M_G_pooled"] = mean
    out["sigma_G_pooled"] = (math.sqrt(max(second - mean ** 2, 0.0))
                             if math.isfinite(second) else float("nan"))
    return out


def _jackknife(estimates: Sequence[dict], keys) -> dict:
    K = len(estimates)
    out = {}
    for k in keys:
        v = np.array([e.get(k, np.nan) for e in estimates], dtype=float)
        if K < 2 or not np.all(np.isfinite(v)):
            out[f"{k}_err"] = float("nan")
        else:
            out[f"{k}_err"] = float(math.sqrt((K - 1) / K * np.sum((v - v.mean()) ** 2)))
    return out


def study_tables(records: Sequence[CollisionRecord], index: Mapping[str, dict],
                 include_capped: bool = False, misses_as_fragments: bool = False,
                 **md_kwargs) -> dict:
    """Per-b and b-averaged tables of the study.

    Parameters
    ----------
    records : sequence of CollisionRecord
    index : mapping run_id -> entry (:data:`INDEX_COLUMNS`)
        Every record must have an entry.
    include_capped : bool
        Take capped (unsettled) runs in (default: left out, counted in ``capped_left_out``).
    misses_as_fragments : bool
        Count a miss as an outcome with two fragments (the two aggregates, untouched) instead
        of leaving it out of the fragment statistics (f_miss is then 0 everywhere): a test of
        how the publication may have averaged, not the project's definition.
    **md_kwargs
        Passed to :class:`MassDistribution`.

    Returns
    -------
    dict
        ``per_b`` (one row per study, family, energy, b), ``b_averaged`` (one row per study,
        family, energy; ``b_grid`` and ``b_weights`` say which b and which weights),
        ``capped_left_out``. Each row has every :data:`TABLE_QUANTITIES` entry, its jackknife
        error ``<name>_err``, ``n_orientations``, ``n_collisions``, ``n_hits``, the family's
        ``phi_sigma_ini`` (mean φσ,initial of its collisions' larger aggregates) and the
        mean E/(N E_br), E/(N E_roll), E/(N_µ E_br) of its collisions.
    """
    missing = [r.run_id for r in records if r.run_id not in index]
    if missing:
        raise AnalysisError(f"study_tables: {len(missing)} record(s) without a study index "
                            f"entry, e.g. {missing[:3]}")
    capped = [r for r in records if not r.settled]
    use = list(records) if include_capped else [r for r in records if r.settled]
    if misses_as_fragments:
        use = [CollisionRecord.from_dict({**r.to_dict(), "miss": False}) if r.miss else r
               for r in use]
    if not use:
        raise AnalysisError("study_tables: no settled collisions to tabulate")
    cells: dict[tuple, list] = {}
    for r in use:
        e = index[r.run_id]
        cells.setdefault((e["study"], e["family"], e["energy"], e["b_over_bmax"]), []).append(r)
    fam_phi: dict[tuple, list] = {}
    for r in use:
        e = index[r.run_id]
        if r.phi_sigma_initial is not None:
            fam_phi.setdefault((e["study"], e["family"]), []).append(r.phi_sigma_initial)

    def seeds_of(recs):
        return sorted({index[r.run_id]["orientation_seed"] for r in recs})

    per_b = []
    for key in sorted(cells):
        recs = cells[key]
        row = _meta(key, recs, fam_phi)
        row["b_over_bmax"] = key[3]
        row.update(_set_stats(recs, md_kwargs))
        seeds = seeds_of(recs)
        row["orientations"] = seeds
        row["n_orientations"] = len(seeds)
        loo = []
        for s in seeds:
            sub = [r for r in recs if index[r.run_id]["orientation_seed"] != s]
            loo.append(_loo(sub, row, md_kwargs) if sub else {})
        row.update(_jackknife(loo, TABLE_QUANTITIES))
        per_b.append(row)
    b_avg = []
    groups: dict[tuple, list] = {}
    for row in per_b:
        groups.setdefault((row["study"], row["family"], row["energy"]), []).append(row)
    for key, rows in sorted(groups.items()):
        rows = sorted(rows, key=lambda r: r["b_over_bmax"])
        recs = [r for row in rows for r in cells[key + (row["b_over_bmax"],)]]
        out = _meta(key + (None,), recs, fam_phi)
        bgrid = [row["b_over_bmax"] for row in rows]
        out["b_grid"] = bgrid
        out["b_weights"] = ring_weights(bgrid, "rings").tolist()
        out.update(_b_average(rows))
        seeds = seeds_of(recs)
        out["orientations"] = seeds
        out["n_orientations"] = len(seeds)
        out["n_hits"] = int(sum(row["n_hits"] for row in rows))
        loo = []
        for s in seeds:
            sub_rows = []
            for row in rows:
                sub = [r for r in cells[key + (row["b_over_bmax"],)]
                       if index[r.run_id]["orientation_seed"] != s]
                if not sub:
                    sub_rows = None
                    break
                sub_rows.append({"b_over_bmax": row["b_over_bmax"], **_loo(sub, row, md_kwargs)})
            loo.append(_b_average(sub_rows) if sub_rows else {})
        out.update(_jackknife(loo, TABLE_QUANTITIES))
        b_avg.append(out)
    return {"per_b": per_b, "b_averaged": b_avg, "misses_as_fragments": bool(misses_as_fragments),
            "capped_left_out": 0 if include_capped else len(capped),
            "capped_included": len(capped) if include_capped else 0,
            "b_weighting": "ring weights w_k = e_(k+1)^2 - e_k^2 (edges: midpoints between "
                           "the b nodes, 0 and 1 at the ends); f_miss with w_k, hit quantities "
                           "with w_k (1 - f_miss,k) renormalised",
            "errors": "jackknife over orientation seeds"}


def _meta(key, recs, fam_phi) -> dict:
    study, family, energy, _ = key
    phis = fam_phi.get((study, family), [])
    return {"study": study, "family": family, "energy": energy,
            "energy_axis": STUDY_AXIS[study],
            "phi_sigma_ini": float(np.mean(phis)) if phis else float("nan"),
            "phi_sigma_ini_std": float(np.std(phis, ddof=1)) if len(phis) > 1 else float("nan"),
            "E_br_convention": recs[0].E_br_convention,
            "N1": recs[0].N1, "N2": recs[0].N2, "n_collisions": len(recs),
            "E_over_N_Ebr": float(np.mean([r.E_over_N_Ebr for r in recs])),
            "E_over_N_Eroll": float(np.mean([r.E_over_N_Eroll for r in recs])),
            "E_over_Nmu_Ebr": float(np.mean([r.E_over_Nmu_Ebr for r in recs]))}


def study_cost(records: Sequence[CollisionRecord], index: Mapping[str, dict]) -> list[dict]:
    """Cost per (study, family, energy) from the records' ``extra``: collisions, wall time
    (``wall_s``, summed over a resumed run's attempts) mean / max / sum, steps mean / max, and
    the stop reasons. Wall times are those of the machine and its load at the time."""
    groups: dict[tuple, list] = {}
    for r in records:
        e = index[r.run_id]
        groups.setdefault((e["study"], e["family"], e["energy"]), []).append(r)
    out = []
    for (study, fam, en), recs in sorted(groups.items()):
        wall = np.array([float(r.extra.get("wall_s") or 0.0) for r in recs])
        steps = np.array([float(r.extra.get("steps") or 0.0) for r in recs])
        out.append({"study": study, "family": fam, "energy": en, "n_collisions": len(recs),
                    "N": recs[0].N, "dv": float(np.mean([r.dv for r in recs])),
                    "wall_s_mean": float(wall.mean()), "wall_s_max": float(wall.max()),
                    "wall_s_sum": float(wall.sum()), "steps_mean": float(steps.mean()),
                    "steps_max": float(steps.max()), "stops": _stop_counts(recs)["stops"],
                    "code": code_versions(recs)})
    return out


def code_versions(records: Sequence[CollisionRecord]) -> dict:
    """How many of ``records`` each code version produced: keys ``<git commit[:10]>[+dirty]
    /<plugin sha256>`` from ``extra.code`` (``dustagg.plugin.code_version``), ``"unrecorded"``
    for records written before the runner recorded it. A study whose cells mix versions
    says so in ``cost.csv`` and ``tables.json``."""
    counts: dict[str, int] = {}
    for r in records:
        c = r.extra.get("code")
        if not c:
            key = "unrecorded"
        else:
            key = (f"{(c.get('git_commit') or 'no-git')[:10]}{'+dirty' if c.get('git_dirty') else ''}"
                   f"/{c.get('plugin_sha256') or 'no-plugin'}")
        counts[key] = counts.get(key, 0) + 1
    return dict(sorted(counts.items()))


def study_recipe(tables: dict, study: str = "pd09-global", local_study: str = "pd09-local",
                 local: bool | None = None):
    """A :class:`~.recipe.Recipe` from the b-averaged rows of ``study`` (global regime) and,
    where ``tables`` hold rows of ``local_study``, of the local regime (``local``: None = when
    present, True = required, False = global only); each family at its measured φσ,ini
    (``Recipe.from_statistics``: each regime's rows must fill its (energy, family) grid; the
    local f_pwl becomes ejecta per reduced mass). Its provenance says, per cell and regime, how
    many collisions, hits, orientations and b nodes it holds and whether the grid is the full
    study (6 b, 6 orientations)."""
    from .recipe import Recipe

    def rows_of(name):
        return [dict(r, phi_sigma_initial=r["phi_sigma_ini"]) for r in tables["b_averaged"]
                if r["study"] == name]

    rows = rows_of(study)
    if not rows:
        raise AnalysisError(f"study_recipe: no rows of study {study!r}")
    loc = rows_of(local_study) if local is not False else []
    if local and not loc:
        raise AnalysisError(f"study_recipe: local = True but no rows of study {local_study!r}")
    both = rows + loc
    full = all(r["n_orientations"] == 6 and len(r["b_grid"]) == 6 for r in both)
    prov = {"study": study, "local_study": local_study if loc else None,
            "source": "dustagg recipe-study tables (docs/recipe-study.md)",
            "complete": full, "n_collisions": int(sum(r["n_collisions"] for r in both)),
            "cells": [{"regime": "local" if r["study"] == local_study else "global",
                       "family": r["family"], "energy": r["energy"],
                       "n_collisions": r["n_collisions"], "n_hits": r.get("n_hits"),
                       "n_orientations": r["n_orientations"], "b_grid": r["b_grid"]}
                      for r in both]}
    conv = sorted({r["E_br_convention"] for r in both})
    if len(conv) != 1:
        raise AnalysisError(f"study_recipe: rows use E_br conventions {conv}; a recipe has one")
    return Recipe.from_statistics(rows, E_br_convention=conv[0], local_rows=loc or None,
                                  provenance=prov)


def recipe_from_tables(sources: Sequence, out, local: bool | None = None) -> Path:
    """The study recipe of the ``tables.json`` in each source folder (``dustagg recipe-study
    tables`` output, e.g. the global and the local study's), saved to ``out``."""
    from collections import Counter

    rows = []
    for s in sources:
        f = Path(s) / "tables.json" if Path(s).is_dir() else Path(s)
        if not f.is_file():
            raise AnalysisError(f"recipe-study recipe: {s} has no tables.json (write it with "
                                "`dustagg recipe-study tables`)")
        rows += json.loads(f.read_text())["b_averaged"]
    dup = sorted(k for k, c in Counter((r["study"], r["family"], r["energy"])
                                       for r in rows).items() if c > 1)
    if dup:
        raise AnalysisError(f"recipe-study recipe: cells {dup[:3]} occur in more than one "
                            "source; give each study's tables once")
    return study_recipe({"b_averaged": rows}, local=local).save(Path(out))


# ------------------------------------------------------------------------------ output
def _cell(v, err=None, digits=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    s = f"{v:.{digits}f}" if abs(v) < 100 else f"{v:.3g}"
    if err is not None and isinstance(err, float) and math.isfinite(err):
        s += f" ± {err:.{digits}f}"
    return s


#: published quantity shown beside each of ours
_PUB_OF = {"M_G_pooled": "M_G", "C_phi_pooled": "C_phi"}


def side_by_side_markdown(tables: dict, published: Sequence[dict] | None = None,
                          study: str = "pd09-global") -> str:
    """Markdown tables in the publication's layout (rows: energy nodes; columns: families,
    ours ± jackknife error beside the published value where there is one), b-averaged, for
    q, M_r, M_G, σ_G (E/(N E_br)) and C_φ (E/(N E_roll)); global study nodes of
    :mod:`dustagg.campaign.recipe_study`. Cells not run are ``·``; ``–`` = undefined."""
    from ..campaign.recipe_study import (GLOBAL_ENERGIES, GLOBAL_ENERGIES_EROLL, GLOBAL_FAMILIES,
                                         LOCAL_ENERGIES, LOCAL_FAMILIES)

    glob = study == "pd09-global"
    pub = {}   # the shipped published values are those of the global recipe
    for p in ((published_values() if published is None else published) if glob else ()):
        pub[(p["quantity"], p["energy_index"], p["phi_sigma_ini"])] = p["value"]
    rows = {(r["family"], r["energy"]): r for r in tables["b_averaged"] if r["study"] == study}
    fams = list(GLOBAL_FAMILIES if glob else LOCAL_FAMILIES)
    energies = GLOBAL_ENERGIES if glob else LOCAL_ENERGIES
    quantities = (("M_G", "Gaussian mean mass / total mass M_G", "E/(N E_br)"),
                  ("M_G_pooled", "Gaussian mean mass / total mass, large fragments of all b "
                   "pooled (M_G_pooled)", "E/(N E_br)"),
                  ("C_phi", "φσ/φσ,ini of the large fragments C_φ", "E/(N E_roll)"),
                  ("C_phi_pooled", "φσ/φσ,ini of the large fragments, each b weighted by its "
                   "large-fragment mass (C_phi_pooled)", "E/(N E_roll)"),
                  ("q", "power-law slope q (F ∝ m^q; 0 = too few to fit)", "E/(N E_br)"),
                  ("M_r", "power-law / Gaussian mass ratio M_r", "E/(N E_br)"),
                  ("sigma_G", "Gaussian width / total mass σ_G", "E/(N E_br)"),
                  ("f_miss", "fraction of misses f_miss", "E/(N E_br)")) if glob else (
                  ("ejecta_per_projectile", "ejected (small-fragment) mass / projectile mass",
                   "E/(N_µ E_br)"),
                  ("C_phi", "target φσ/φσ,ini C_φ", "E/(N_µ E_br)"),
                  ("f_miss", "fraction of misses f_miss", "E/(N_µ E_br)"))
    out = []
    for q, title, axis in quantities:
        pq = _PUB_OF.get(q, q)
        has_pub = any(k[0] == pq for k in pub)
        out.append(f"**{title}**, b-averaged (ours ± jackknife error over orientations"
                   + ("; published beside" if has_pub else "; no published values in the "
                      "issue") + ")\n")
        head = [axis] + [f"φσ,ini {f}" + (" (ours / pub.)" if has_pub else "") for f in fams]
        out.append("| " + " | ".join(head) + " |")
        out.append("|" + "---|" * len(head))
        for i, e in enumerate(energies):
            x = GLOBAL_ENERGIES_EROLL[i] if (glob and q.startswith("C_phi")) else e
            cells = [f"{x:.3g}"]
            for f in fams:
                r = rows.get((f, e))
                ours = "·" if r is None else _cell(r[q], r.get(f"{q}_err"))
                if r is not None and (r["n_orientations"] < 6 or len(r["b_grid"]) < 6):
                    ours += f" ({r['n_collisions']} coll., {len(r['b_grid'])} b)"
                if has_pub:
                    p = pub.get((pq, i, f))
                    ours += " / " + ("·" if p is None else f"{p:.3f}")
                cells.append(ours)
            out.append("| " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def _csv(rows, keys) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for r in rows:
        vals = []
        for k in keys:
            v = r.get(k)
            if isinstance(v, (list, tuple)):
                v = ";".join(f"{x:g}" for x in v)
            elif isinstance(v, float):
                v = "" if not math.isfinite(v) else repr(v)
            vals.append("" if v is None else v)
        w.writerow(vals)
    return buf.getvalue()


def write_study_report(sources: Sequence, out, include_capped: bool = False,
                       plots: bool = True, small_fraction: float | None = None,
                       misses_as_fragments: bool = False) -> dict:
    """Tables (``tables.json``, ``per_b.csv``, ``b_averaged.csv``, ``side_by_side.md``,
    ``cost.csv``, ``recipe.json`` when the global rows fill an (energy, family) grid) and,
    with ``plots``, ``quantities_vs_energy_<study>.png`` and
    ``mass_distribution_<study>_<family>.png`` of the study runs in ``sources``.
    ``small_fraction`` moves the small/large split of :class:`MassDistribution` (default ¼;
    C_φ of a record keeps its own m > M/4), to test how the tables depend on it;
    ``misses_as_fragments``: see :func:`study_tables`."""
    records, index, notes = load_study(sources)
    for n in notes:
        print(f"recipe-study tables: {n}")
    if not records:
        raise AnalysisError(f"recipe-study tables: no study runs in {list(sources)}")
    md_kwargs = {} if small_fraction is None else {"small_fraction": float(small_fraction)}
    tables = study_tables(records, index, include_capped=include_capped,
                          misses_as_fragments=misses_as_fragments, **md_kwargs)
    tables["small_fraction"] = md_kwargs.get("small_fraction", 0.25)
    if tables["capped_left_out"]:
        print(f"recipe-study tables: {tables['capped_left_out']} capped run(s) left out "
              "(--include-capped takes them in)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tables["cost"] = study_cost(records, index)
    tables["code_versions"] = code_versions(records)
    if len(tables["code_versions"]) > 1:
        print(f"recipe-study tables: the records come from {len(tables['code_versions'])} code "
              f"versions: {tables['code_versions']}")
    files = {"tables": str(atomic_write_json(out / "tables.json", json_safe(tables)))}
    files["cost"] = str(atomic_write_text(out / "cost.csv", _csv(
        [{**c, "stops": json.dumps(c["stops"]), "code": json.dumps(c["code"])}
         for c in tables["cost"]],
        ["study", "family", "energy", "N", "dv", "n_collisions", "wall_s_mean", "wall_s_max",
         "wall_s_sum", "steps_mean", "steps_max", "stops", "code"])))
    keys = ["study", "family", "phi_sigma_ini", "energy", "energy_axis", "E_over_N_Ebr",
            "E_over_N_Eroll", "E_over_Nmu_Ebr"]
    qk = [x for q in TABLE_QUANTITIES for x in (q, f"{q}_err")]
    files["per_b"] = str(atomic_write_text(out / "per_b.csv", _csv(
        tables["per_b"], keys + ["b_over_bmax", "n_collisions", "n_hits", "n_orientations"]
        + qk + ["q_fit_status", "q_fit_n"])))
    files["b_averaged"] = str(atomic_write_text(out / "b_averaged.csv", _csv(
        tables["b_averaged"], keys + ["b_grid", "b_weights", "n_collisions", "n_hits",
                                      "n_orientations"] + qk)))
    try:
        files["recipe"] = str(study_recipe(tables).save(out / "recipe.json"))
    except AnalysisError as exc:  # no global rows, or not a full (energy, family) grid
        print(f"recipe-study tables: no recipe.json ({exc})")
    md = []
    for study in sorted({r["study"] for r in tables["b_averaged"]}):
        md.append(f"## {study}\n\n" + side_by_side_markdown(tables, study=study))
    files["side_by_side"] = str(atomic_write_text(out / "side_by_side.md", "\n".join(md)))
    if plots:
        files.update(_plots(tables, records, index, out))
    return files


_EXTRA_LABELS = {"ejecta_per_projectile": "ejected (small-fragment) mass / projectile mass",
                 "M_G_pooled": "M_G, large fragments of all b pooled",
                 "sigma_G_pooled": "σ_G, large fragments of all b pooled",
                 "C_phi_pooled": "C_φ, b weighted by large-fragment mass"}


def _plots(tables, records, index, out) -> dict:
    from . import plots as P

    plt = P.plt
    files = {}
    pub = published_values()
    for study in sorted({r["study"] for r in tables["b_averaged"]}):
        glob = study == "pd09-global"
        qs = (("q", "E_over_N_Ebr"), ("M_r", "E_over_N_Ebr"), ("M_G", "E_over_N_Ebr"),
              ("sigma_G", "E_over_N_Ebr"), ("C_phi", "E_over_N_Eroll"),
              ("f_miss", "E_over_N_Ebr"), ("M_G_pooled", "E_over_N_Ebr"),
              ("C_phi_pooled", "E_over_N_Eroll")) if glob else (
              ("ejecta_per_projectile", "E_over_Nmu_Ebr"), ("C_phi", "E_over_Nmu_Ebr"),
              ("f_miss", "E_over_Nmu_Ebr"))
        rows = [r for r in tables["b_averaged"] if r["study"] == study]
        fams = sorted({r["family"] for r in rows})
        fig, axes = plt.subplots(2, 4, figsize=(17, 7.5), constrained_layout=True) if glob \
            else plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
        colours = dict(zip([0.122, 0.155, 0.189, 0.251, 0.07, 0.09, 0.13, 0.16],
                           ["C0", "C1", "C2", "C3", "C0", "C1", "C2", "C3"]))
        for ax, (q, axis) in zip(np.ravel(axes), qs):
            for f in fams:
                rs = sorted((r for r in rows if r["family"] == f), key=lambda r: r[axis])
                x = np.array([r[axis] for r in rs])
                y = np.array([np.nan if r[q] is None else r[q] for r in rs], dtype=float)
                e = np.array([np.nan if r.get(f"{q}_err") is None else r[f"{q}_err"]
                              for r in rs], dtype=float)
                c = colours.get(f, None)
                ax.errorbar(x, y, yerr=np.where(np.isfinite(e), e, 0), fmt="o-", color=c,
                            capsize=3, label=f"ours φσ,ini {f}")
                pp = sorted((p for p in pub if p["quantity"] == _PUB_OF.get(q, q)
                             and p["phi_sigma_ini"] == f),
                            key=lambda p: p["energy"])
                if pp and glob:
                    ax.plot([p["energy"] for p in pp], [p["value"] for p in pp], "s--",
                            mfc="none", color=c, alpha=0.7, label=f"published {f}")
            ax.set_xscale("log")
            ax.set_xlabel(P.LABELS.get(axis, axis))
            ax.set_ylabel(P.LABELS.get(q, _EXTRA_LABELS.get(q, q)))
            ax.legend(fontsize=6)
        fig.suptitle(f"{study}: b-averaged (ring weights), error bars = jackknife over "
                     "orientations; open squares: Paszun & Dominik 2009", fontsize=9)
        path = out / f"quantities_vs_energy_{study}.png"
        P.save_figure(fig, path)
        plt.close(fig)
        files[f"plot_{study}"] = str(path)
        for f in fams:
            groups: dict[float, list] = {}
            for r in records:
                e = index[r.run_id]
                if e["study"] == study and e["family"] == f and (r.settled):
                    groups.setdefault(e["energy"], []).append(r)
            mds, labels = [], []
            whole = []
            for en, recs in sorted(groups.items()):
                md = MassDistribution().compute(recs)
                if md._get("small_rel_mass").size == 0:   # one fragment per hit: a spike at
                    whole.append(f"{en:g}")               # m = M that the histogram's bins
                    continue                              # of m/M cannot draw
                mds.append(md)
                labels.append(f"{STUDY_AXIS[study]} = {en:g}")
            if not mds:
                continue
            fig = P.plot_mass_distributions(mds, labels)
            fig.axes[0].set_title(
                f"{study}, family φσ,ini {f}: fragment mass distribution per energy"
                + (f"\n(not drawn, no small fragment in any hit: {', '.join(whole)})"
                   if whole else ""), fontsize=8)
            path = out / f"mass_distribution_{study}_{f:g}.png"
            P.save_figure(fig, path)
            plt.close(fig)
            files[f"mass_distribution_{study}_{f:g}"] = str(path)
    return files
