"""dustagg coagulate: config checks, recipe refusal, reproducibility, kill + --resume, study,
outputs. Recipe: presets/recipe_small.json, made by a 30-collision campaign of 32+32-monomer
silica-ism aggregates (presets/recipe_small_campaign.json); the slow test makes a recipe with
a real campaign and runs the model on it."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import dustagg.coagulation as coag
from dustagg.cli import main as dustagg_main
from dustagg.coagulation.config import ConfigError, sha256_file
from dustagg.coagulation.run import prepare, run
from dustagg.coagulation.study import run_study
from dustagg.coagulation.summary import summarise

PRESETS = Path(coag.__file__).parent / "presets"
RECIPE = PRESETS / "recipe_small.json"
DATA = Path(__file__).parent / "test_coagulation_data"


def _cfg(**over):
    cfg = {"recipe": {"path": str(RECIPE), "sha256": sha256_file(RECIPE),
                      "missing_local": "global"},
           "cloud": {"n_cm3": 1e5}, "material": "ice",
           "mc": {"n_star": 30, "w0": 600, "runs": 1, "seed": 3, "chunk_events": 300},
           "t_end_yr": 3e5, "series_per_decade": 4}
    for k, v in over.items():
        d = cfg
        keys = k.split(".")
        for kk in keys[:-1]:
            d = d.setdefault(kk, {})
        d[keys[-1]] = v
    return cfg


@pytest.mark.parametrize("key,value,match", [
    ("colour", "red", "unknown key 'colour'"),
    ("mc.nstar", 10, "unknown key 'mc.nstar'"),
    ("cloud.n_cm3", -1e5, r"cloud.n_cm3 = -100000.0 must be a finite number > 0"),
    ("t_end_yr", -5, r"t_end_yr = -5 must be a finite number > 0"),
    ("output_times_yr", [1e4, 3e5, 1e5], r"strictly increasing; output_times_yr\[2\]"),
    ("output_times_yr", [1e4, 1e6], "after t_end_yr"),
    ("recipe.sha256", "0" * 64, "recipe.sha256 does not match"),
    ("material", "granite", "material = 'granite' must be one of"),
    ("variant", "fluffy", "variant = 'fluffy' must be one of"),
    ("mc.eta_dis", 100, r"mc.eta_dis = 100 must be an integer >= 1 and <= 60"),
    ("a0_m", 0, "a0_m = 0 must be"),
])
def test_bad_config_refused_before_anything_runs(tmp_path, key, value, match):
    out = tmp_path / "out"
    with pytest.raises(ConfigError, match=match):
        prepare(_cfg(**{key: value}), out)
    assert not out.exists()


def test_cli_names_the_key_and_exits_2(tmp_path, capsys):
    cfgf = tmp_path / "c.json"
    cfgf.write_text(json.dumps(_cfg(**{"cloud.T_K": -10})))
    assert dustagg_main(["coagulate", "run", str(cfgf), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "dustagg coagulate run: error: config: cloud.T_K = -10" in err


def test_recipe_lacking_a_needed_table_is_refused(tmp_path):
    with pytest.raises(ValueError, match="lacks the table local/fragmentation"):
        prepare(_cfg(**{"recipe.missing_local": "error"}), tmp_path / "a")
    # a b-averaged recipe where per-b tables are required
    from dustagg.analysis import Recipe
    rec = Recipe.load(RECIPE)
    d = rec.to_dict()
    from dustagg.analysis.recipe import GridTable
    for kind, t in rec.regimes["global"].items():
        ax = [(n, v, s) for n, v, s in t.axes[:2]]
        params = {p: np.nanmean(a, axis=2) for p, a in t.parameters.items()}
        d["regimes"]["global"][kind] = GridTable(ax, params).to_dict()
    d["b_averaged"] = True
    f = tmp_path / "avg.json"
    f.write_text(json.dumps(d))
    cfg = _cfg(**{"recipe.path": str(f), "recipe.sha256": sha256_file(f),
                  "recipe.require_b_resolved": True})
    with pytest.raises(ValueError, match="per-b tables"):
        prepare(cfg, tmp_path / "b")


def _files(out):
    run_dir = Path(out) / "runs" / "run-000"
    return {p.name: p.read_bytes() for p in sorted(run_dir.iterdir())
            if p.name.startswith("snap-") or p.name == "series.csv"}


def test_same_seed_same_files_mass_conserved(tmp_path):
    a = run(_cfg(), tmp_path / "a", progress=False)[0]
    run(_cfg(), tmp_path / "b", progress=False)
    fa, fb = _files(tmp_path / "a"), _files(tmp_path / "b")
    assert fa.keys() == fb.keys() and len(fa) >= 3
    assert all(fa[k] == fb[k] for k in fa)
    run(_cfg(**{"mc.seed": 4}), tmp_path / "c", progress=False)
    assert _files(tmp_path / "c")["series.csv"] != fa["series.csv"]
    # mass per volume constant to round-off over every snapshot (duplications included)
    rho = []
    for p in sorted((tmp_path / "a" / "runs" / "run-000").glob("snap-*.npz")):
        with np.load(p) as z:
            rho.append(np.sum(z["w"] * z["N"]) / z["V_m3"])
    assert np.ptp(rho) / rho[0] < 1e-12
    c = a["counters"]
    assert c["events"] > 100 and c["hit_and_stick"] > 0 and c["global"] + c["local"] > 0
    assert c["duplications"] > 0 and c["merges"] > 0
    assert a["events_per_s"] > 0


def test_kill_and_resume_gives_the_uninterrupted_files(tmp_path):
    cfg = _cfg(**{"t_end_yr": 1e7, "checkpoint_minutes": 1e-7, "mc.chunk_events": 100})
    ref = tmp_path / "ref"
    run(cfg, ref, progress=False)
    cfgf = tmp_path / "c.json"
    cfgf.write_text(json.dumps(cfg))
    out = tmp_path / "killed"
    env = dict(os.environ)
    proc = subprocess.Popen([sys.executable, "-m", "dustagg.cli", "coagulate", "run", str(cfgf),
                             "--out", str(out), "--quiet"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ck = out / "runs" / "run-000" / "checkpoint.npz"
    t0 = time.time()
    while not ck.is_file() and proc.poll() is None and time.time() - t0 < 120:
        time.sleep(0.05)
    time.sleep(0.3)
    if proc.poll() is not None:
        pytest.fail("the run finished before it could be killed")
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "runs" / "run-000" / "done.json").exists()
    with pytest.raises(FileExistsError, match="--resume"):
        run(cfg, out, progress=False)
    run(cfg, out, resume=True, progress=False)
    fa, fb = _files(ref), _files(out)
    assert fa.keys() == fb.keys()
    assert all(fa[k] == fb[k] for k in fa)


def test_summary_files_and_study(tmp_path):
    run(_cfg(**{"mc.runs": 2}), tmp_path / "s", progress=False)
    files = summarise(tmp_path / "s")
    for name in ("spectra.png", "phi_vs_N.png", "sizes.png", "kappa.png"):
        assert Path(files[name]).stat().st_size > 5000
    spec_lines = (tmp_path / "s" / "summary" / "spectra.csv").read_text().splitlines()
    assert spec_lines[0] == "t_yr,N,N2f_mean_cm3,N2f_std_cm3,runs"
    # the initial spectrum: N^2 f(N) at N = 1 about rho_d/m0 = 3.5e-7 cm^-3 / bin width
    diag = json.loads((tmp_path / "s" / "summary" / "diagnostics.json").read_text())
    assert diag["runs"] == 2 and len(diag["events_per_s"]) == 2
    spec = {"name": "mini", "base": _cfg(**{"t_end_yr": 1e5}),
            "points": [{"label": "n1e5"}, {"label": "n1e6", "cloud.n_cm3": 1e6}]}
    sf = tmp_path / "study.json"
    sf.write_text(json.dumps(spec))
    table = run_study(sf, tmp_path / "study", progress=False)
    rows = table.read_text().splitlines()
    assert len(rows) == 3 and rows[1].startswith("n1e5,") and rows[2].startswith("n1e6,")
    for name in ("study_kappa.png", "study_sizes.png"):
        assert (tmp_path / "study" / name).stat().st_size > 5000
    # denser cloud: faster growth, larger <a>_m at 1e5 yr
    head = rows[0].split(",")
    i = head.index("a_mass_weighted_m_100000yr")
    assert float(rows[2].split(",")[i]) > float(rows[1].split(",")[i])
    mtime = table.stat().st_mtime_ns
    run_study(sf, tmp_path / "study", progress=False)  # resumes: every run already done
    assert table.stat().st_mtime_ns >= mtime
    bad = dict(spec, points=[{"label": "x", "cloud.n_cm3": -1}])
    sf.write_text(json.dumps(bad))
    with pytest.raises(ConfigError, match=r"points\[0\] \(x\): config: cloud.n_cm3"):
        run_study(sf, tmp_path / "study2", progress=False)


@pytest.mark.slow
def test_fixture_campaign_recipe_feeds_the_model(tmp_path):
    """A real 9-collision LAMMPS campaign -> per-b recipe -> a coagulation run on it."""
    from dustagg.coagulation.recipes import recipe_from_campaign
    from dustagg.campaign.launch import run_campaign
    run_campaign(json.loads((DATA / "campaign_spec.json").read_text()), tmp_path / "camp",
                 verbose=False)
    path, sha, rec = recipe_from_campaign(tmp_path / "camp", tmp_path / "recipe.json",
                                          include_capped=True)
    assert not rec.b_averaged and rec.nodes("global", "fragmentation")["axes"][2]["values"].size == 3
    cfg = _cfg(**{"recipe.path": str(path), "recipe.sha256": sha})
    d = run(cfg, tmp_path / "coag", progress=False)[0]
    assert d["counters"]["events"] > 100


def test_slurm_array_script(tmp_path):
    cfgf = tmp_path / "c.json"
    cfgf.write_text(json.dumps(_cfg(**{"mc.runs": 10})))
    assert dustagg_main(["coagulate", "slurm", str(cfgf), "--out", str(tmp_path / "o")]) == 0
    text = (tmp_path / "o" / "slurm" / "array.sh").read_text()
    assert "#SBATCH --array=0-9" in text
    assert "coagulate run" in text and '--run-index "$SLURM_ARRAY_TASK_ID"' in text
    assert "--resume" in text


@pytest.mark.mpi
def test_mpi4py_ensemble_gives_the_files_of_a_serial_run(tmp_path):
    from conftest import mpirun_exe
    cfg = _cfg(**{"mc.runs": 3})
    cfgf = tmp_path / "c.json"
    cfgf.write_text(json.dumps(cfg))
    subprocess.run([mpirun_exe(), "-np", "2", sys.executable, "-m", "dustagg.cli", "coagulate",
                    "ensemble", str(cfgf), "--out", str(tmp_path / "ens")], check=True,
                   timeout=600)
    run(cfg, tmp_path / "ser", progress=False)
    for k in range(3):
        a = Path(tmp_path / "ens" / "runs" / f"run-{k:03d}" / "series.csv").read_bytes()
        b = Path(tmp_path / "ser" / "runs" / f"run-{k:03d}" / "series.csv").read_bytes()
        assert a == b
    assert (tmp_path / "ens" / "summary" / "spectra.png").is_file()


def test_fragment_laws_fitted_from_records():
    from types import SimpleNamespace

    from dustagg.coagulation.physics import a_out_over_a_sigma_nb
    from dustagg.coagulation.recipes import fit_fragment_laws
    from dustagg.materials import get_material
    r0 = get_material("silica-ism").r0
    frags = []
    for k in (2, 3, 5, 8, 12, 20, 30, 50, 80, 120):
        phi = 0.8 * k ** -0.4
        a_sig = r0 * (k / phi) ** (1 / 3)
        frags.append({"n": k, "phi_sigma": phi, "R_out": 1.1 * a_sig * a_out_over_a_sigma_nb(k, phi)})
    frags.append({"n": 900, "phi_sigma": 0.2, "R_out": 1e-5})  # a large fragment: left out
    recs = [SimpleNamespace(N1=500, N2=500, material="silica-ism", fragments=frags)]
    law, rel = fit_fragment_laws(recs)
    assert law["A"] == pytest.approx(0.8, abs=1e-9) and law["B"] == pytest.approx(0.4, abs=1e-9)
    assert law["n_fragments"] == 10
    assert rel["measured_over_fit_median"] == pytest.approx(1.1, abs=1e-9)
    assert fit_fragment_laws([SimpleNamespace(N1=10, N2=10, material="silica-ism",
                                              fragments=frags[:3])]) == (None, None)


def test_the_recipe_study_preset_is_the_study_recipe(tmp_path):
    """presets/pd09_grid.json runs the model on the recipe of the project's recipe study: its
    recipe file is the one `dustagg recipe-study recipe` wrote from the complete global grid's
    and the local study's tables (data/recipe-study/recipe.json, byte for byte), it names every
    cell with 6 b and 6 orientations (36 global, 24 local), the model uses its local tables
    (missing_local = "error", the default), and the config (sha256 included) builds a model."""
    shipped = PRESETS / "recipe_pd09_grid.json"
    tables = Path(__file__).resolve().parents[2] / "data/recipe-study/recipe.json"
    assert shipped.read_bytes() == tables.read_bytes(), (
        "presets/recipe_pd09_grid.json differs from the study's recipe: copy "
        "data/recipe-study/recipe.json and update the sha256 in pd09_grid.json")
    prov = json.loads(shipped.read_text())["provenance"]
    assert prov["complete"] and prov["study"] == "pd09-global"
    assert prov["local_study"] == "pd09-local"
    assert all(c["n_orientations"] == 6 and len(c["b_grid"]) == 6 for c in prov["cells"])
    assert sum(c["regime"] == "global" for c in prov["cells"]) == 36
    assert sum(c["regime"] == "local" for c in prov["cells"]) == 24
    cfg = json.loads((PRESETS / "pd09_grid.json").read_text())
    assert cfg["recipe"].get("missing_local", "error") == "error"
    model = prepare(PRESETS / "pd09_grid.json", tmp_path / "out")
    assert model.recipe_report["local_table"] is True
