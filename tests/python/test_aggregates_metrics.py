"""Metrics against known answers (sphere, dimer, chain, close-packed cluster), against brute
force on small aggregates, and structural trends of the builders."""

import numpy as np
import pytest
from scipy.integrate import quad

from dustagg.aggregates import (Aggregate, ProjectedArea, build_bcca, build_bpca, build_chain,
                                build_close_packed, build_rbd_cake, center_of_mass, coordination,
                                density_profile, fit_fractal_growth, fit_fractal_profile, measure,
                                n_components, r_out, rg_point, rg_solid)
from dustagg.aggregates.metrics import _union_area_lattice


def _lens(s, r=1.0):
    """Overlap area of two disks of radius r at centre distance s (s < 2r)."""
    return 2 * r * r * np.arccos(s / (2 * r)) - 0.5 * s * np.sqrt(4 * r * r - s * s)


def chain_mean_area(n, r=1.0):
    """Exact orientation-averaged projected area of a straight chain of n touching spheres:
    union of collinear disks at spacing s = 2 r sin(theta) is pi r^2 + (n-1)(pi r^2 - lens(s))."""
    f = lambda mu: np.pi * r * r + (n - 1) * (np.pi * r * r - _lens(2 * r * np.sqrt(1 - mu * mu), r))
    return quad(f, 0, 1, epsabs=1e-12)[0]


def test_single_sphere():
    a = Aggregate(np.zeros((1, 3)), [2.0])
    assert rg_point(a) == 0.0
    assert rg_solid(a) == pytest.approx(np.sqrt(0.6) * 2.0, rel=1e-14)
    assert r_out(a) == 2.0
    pa = ProjectedArea(rtol=0.003).compute(a)
    assert pa.sigma == pytest.approx(4 * np.pi, abs=4 * pa.sigma_err), \
        f"sphere: expected sigma = 4 pi = {4 * np.pi:.5f}, got {pa.sigma:.5f} +- {pa.sigma_err:.1e}"
    assert pa.converged and pa.sigma_err <= 0.003 * pa.sigma
    assert pa.elongation == pytest.approx(1.0, abs=1e-12)
    # the areas of every orientation used: sigma is their mean, sigma_err their standard error
    assert len(pa.areas) == pa.n_orientations and pa.areas.mean() == pa.sigma
    assert pa.areas.std(ddof=1) / np.sqrt(len(pa.areas)) == pytest.approx(pa.sigma_err, rel=1e-12)
    # phi_sigma of one sphere of radius 2: 8 / (sigma/pi)^(3/2), 1 to the area's error
    assert pa.phi_sigma == pytest.approx(8.0 / (pa.sigma / np.pi) ** 1.5, rel=1e-12)
    assert pa.phi_sigma == pytest.approx(1.0, abs=2 * 1.5 * pa.sigma_err / pa.sigma)


def test_dimer_known_answers():
    a = build_chain(2, 1.0)
    assert rg_point(a) == pytest.approx(1.0, rel=1e-14)
    assert rg_solid(a) == pytest.approx(np.sqrt(1.6), rel=1e-14)
    assert r_out(a) == pytest.approx(2.0, rel=1e-14)
    zbar, z = coordination(a)
    assert zbar == 1.0 and list(z) == [1, 1]
    exact = chain_mean_area(2)
    pa = ProjectedArea(rtol=0.002, max_orientations=20000).compute(a)
    assert pa.sigma == pytest.approx(exact, abs=4 * pa.sigma_err), \
        f"dimer: expected sigma = {exact:.5f}, got {pa.sigma:.5f} +- {pa.sigma_err:.1e}"


def test_chain_area_each_orientation_and_mean():
    n = 6
    c = build_chain(n, 1.0)
    rng = np.random.default_rng(0)
    # per orientation: lattice count vs exact union of collinear disks (shift-averaged)
    for _ in range(5):
        mu = rng.random()
        s = 2 * np.sqrt(1 - mu * mu)
        xy = np.stack([np.arange(n) * s, np.zeros(n)], axis=1)
        exact = np.pi + (n - 1) * (np.pi - _lens(s))
        est = np.mean([_union_area_lattice(xy, np.ones(n), 0.1, rng.random(2) * 0.1)
                       for _ in range(20)])
        assert est == pytest.approx(exact, rel=3e-3), f"chain at s={s:.3f}: {est} vs {exact}"
    pa = ProjectedArea(rtol=0.004, max_orientations=20000).compute(c)
    exact = chain_mean_area(n)
    assert pa.sigma == pytest.approx(exact, abs=4 * pa.sigma_err)
    # chain: Rg^2 = (n^2 - 1)/3 r0^2 for spacing 2 r0; R_out = n r0; elongation > 1
    assert rg_point(c) == pytest.approx(np.sqrt((n * n - 1) / 3.0), rel=1e-13)
    assert r_out(c) == pytest.approx(n, rel=1e-13)
    assert pa.elongation > 2.0


def test_close_packed_cuboctahedron():
    a = build_close_packed(13, 1.0, lattice="fcc")
    assert np.allclose(center_of_mass(a), 0, atol=1e-14)
    assert rg_point(a) == pytest.approx(np.sqrt(12 * 4 / 13), rel=1e-12)
    assert r_out(a) == pytest.approx(3.0, rel=1e-12)
    zbar, z = coordination(a)
    assert z[0] == 12 and sorted(z[1:]) == [5] * 12 and zbar == pytest.approx(72 / 13)
    assert n_components(a) == 1


def test_area_against_monte_carlo_brute_force():
    """Lattice union area vs independent Monte Carlo darts for one projection of a BPCA."""
    a = build_bpca(200, 1.0, seed=9)
    xy = a.positions[:, :2]
    rng = np.random.default_rng(1)
    lo, hi = xy.min(0) - 1, xy.max(0) + 1
    pts = lo + rng.random((200000, 2)) * (hi - lo)
    # brute force: every dart against every disk
    inside = np.zeros(len(pts), bool)
    for c in xy:
        inside |= ((pts - c) ** 2).sum(1) <= 1.0
    box = np.prod(hi - lo)
    p = inside.mean()
    mc, mc_err = p * box, np.sqrt(p * (1 - p) / len(pts)) * box
    lat = np.mean([_union_area_lattice(xy, np.ones(200), 0.25, rng.random(2) * 0.25)
                   for _ in range(8)])
    assert lat == pytest.approx(mc, abs=4 * mc_err + 0.002 * mc)


def test_rg_rout_against_brute_force_mixed_radii():
    rng = np.random.default_rng(3)
    p = rng.normal(size=(40, 3)); r = rng.uniform(0.5, 1.5, 40)
    w = r ** 3 / (r ** 3).sum()
    c = (p * w[:, None]).sum(0)
    assert np.allclose(center_of_mass((p, r)), c)
    assert rg_point((p, r)) == pytest.approx(np.sqrt((w * ((p - c) ** 2).sum(1)).sum()))
    assert rg_solid((p, r)) == pytest.approx(np.sqrt((w * (((p - c) ** 2).sum(1) + 0.6 * r * r)).sum()))
    assert r_out((p, r)) == pytest.approx(max(np.linalg.norm(p[i] - c) + r[i] for i in range(40)))
    pairs = [(i, j) for i in range(40) for j in range(i + 1, 40)
             if np.linalg.norm(p[i] - p[j]) <= (r[i] + r[j]) * (1 + 1e-6)]
    zbar, z = coordination((p, r))
    assert zbar == pytest.approx(2 * len(pairs) / 40)


def test_density_profile_solid_sphere_cluster():
    a = build_close_packed(2000, 1.0, lattice="fcc")
    r, phi, edges = density_profile(a, n_bins=10)
    # total monomer volume is recovered exactly
    vol = (phi * 4 / 3 * np.pi * np.diff(edges ** 3)).sum()
    assert vol == pytest.approx(2000 * 4 / 3 * np.pi, rel=1e-9)
    # close packing: the inner shells hold phi = pi/sqrt(18) = 0.7405 on average
    assert np.mean(phi[2:6]) == pytest.approx(np.pi / np.sqrt(18), rel=0.03)


def test_fit_fractal_growth_exact_law():
    n = np.arange(3, 500)
    rg = 1.0 * (n / 1.3) ** (1 / 1.8)
    f = fit_fractal_growth(n, rg, 1.0, n_min=10)
    assert f["df"] == pytest.approx(1.8, rel=1e-10) and f["kf"] == pytest.approx(1.3, rel=1e-9)
    assert f["n_range"] == (10.0, 499.0)


def test_measure_keys_and_units():
    a = build_bpca(100, 0.6e-6, seed=1)
    m = measure(a, rtol=0.01)
    for k in ("n", "center_of_mass", "rg_point", "rg_solid", "r_out", "sigma", "sigma_err",
              "r_sigma", "phi_sigma", "phi_out", "coordination", "elongation", "profile",
              "fractal_growth", "n_components", "max_overlap"):
        assert k in m, k
    assert m["n"] == 100 and m["n_components"] == 1
    assert m["r_sigma"] == pytest.approx(np.sqrt(m["sigma"] / np.pi))
    assert m["phi_sigma"] == pytest.approx(100 * (0.6e-6 / m["r_sigma"]) ** 3)
    assert m["phi_out"] == pytest.approx(100 * (0.6e-6 / m["r_out"]) ** 3)
    assert m["rg_solid"] > m["rg_point"]


# --------------------------------------------------------------------------- trends
def test_bpca_phi_sigma_trend():
    """phi_sigma of BPCA falls with N from the compact few-monomer value towards the bulk
    value ~0.1-0.15 (measured: 0.24 at N=100, 0.16 at 10^3, 0.12 at 10^4, 0.11 at 10^5)."""
    phis = []
    for n in (30, 300, 3000):
        vals = []
        for s in range(2):
            a = build_bpca(n, 1.0, seed=s)
            vals.append(n / ProjectedArea(rtol=0.01).compute(a).r_sigma ** 3)
        phis.append(np.mean(vals))
    assert phis[0] > phis[1] > phis[2], f"phi_sigma(N=30, 300, 3000) = {phis}"
    assert 0.11 < phis[2] < 0.17, f"phi_sigma(3000) = {phis[2]:.3f}"


def test_bcca_fractal_dimension_published_range():
    """Df of BCCA from the growth sequence, N in [16, 2048], mean Rg of 6 clusters:
    published 1.88 (Arakawa et al. 2019), 1.90 (Tazaki et al. 2016)."""
    runs = [build_bcca(2048, 1.0, seed=s) for s in range(6)]
    n = runs[0].history["n"]
    rg = np.mean([r.history["rg"] for r in runs], axis=0)
    f = fit_fractal_growth(n, rg, 1.0, n_min=16)
    assert 1.80 <= f["df"] <= 2.0, f"BCCA Df = {f['df']:.3f} (fit N in {f['n_range']})"


def test_rbd_filling_factor():
    a = build_rbd_cake(6000, 1.0, seed=1)
    phi = float(a.history["phi_cake"])
    assert 0.13 <= phi <= 0.18, f"RBD bulk phi = {phi:.3f}, expected near 0.15"


def test_profile_fit_bcca_fractal():
    a = build_bcca(4096, 1.0, seed=3)
    f = fit_fractal_profile(a)
    assert 1.5 < f["df"] < 2.4 and f["r_range"][1] == pytest.approx(rg_point(a))
