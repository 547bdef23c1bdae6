"""Structure metrics of aggregates (definitions in docs/aggregates.md, "Structure metrics").

Conventions (see docs/aggregates.md):

* centre of mass: weighted by monomer mass (r_i^3 for a common density);
* ``rg_point``:  Rg = sqrt(sum m_i |x_i - x_cm|^2 / sum m_i), monomers as point masses;
* ``rg_solid``:  Rg = sqrt(sum m_i (|x_i - x_cm|^2 + 3/5 r_i^2) / sum m_i), monomers as
  solid spheres (their own sqrt(3/5) r_i included);
* ``r_out``: radius of the smallest sphere *about the centre of mass* enclosing all
  monomer surfaces, max(|x_i - x_cm| + r_i);
* ``sigma``: projected area (union of the monomer disks) averaged over isotropic random
  orientations; ``r_sigma = sqrt(sigma/pi)``; ``phi_sigma = sum r_i^3 / r_sigma^3``
  (= N (r0/R_sigma)^3 for equal monomers); ``phi_out = sum r_i^3 / r_out^3``;
* coordination: contacts per monomer, a contact being a centre distance <=
  (r_i + r_j)(1 + contact_rtol);
* elongation f_el = d_max / d_min: the largest over the smallest caliper (Feret)
  diameter of each projection, averaged over the same orientations as sigma.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError, cKDTree

from .core import (Aggregate, AggregateError, check_int, check_positive, check_range, make_rng,
                   random_rotation)


def _as_arrays(agg):
    if isinstance(agg, Aggregate):
        return agg.positions, agg.radii
    try:
        pos, rad = agg
    except (TypeError, ValueError):
        raise AggregateError("metrics: expected an Aggregate or a (positions, radii) pair, "
                             f"got {type(agg).__name__}") from None
    a = Aggregate(pos, rad)
    return a.positions, a.radii


def center_of_mass(agg) -> np.ndarray:
    """Mass-weighted centre (3,), weights r_i^3 (common density)."""
    p, r = _as_arrays(agg)
    w = r ** 3
    return (p * w[:, None]).sum(axis=0) / w.sum()


def rg_point(agg) -> float:
    """Point-mass radius of gyration sqrt(sum m_i |x_i - x_cm|^2 / M)."""
    p, r = _as_arrays(agg)
    w = r ** 3
    c = (p * w[:, None]).sum(axis=0) / w.sum()
    return float(np.sqrt((w * ((p - c) ** 2).sum(axis=1)).sum() / w.sum()))


def rg_solid(agg) -> float:
    """Solid-sphere radius of gyration sqrt(sum m_i (|x_i - x_cm|^2 + 3/5 r_i^2) / M)."""
    p, r = _as_arrays(agg)
    w = r ** 3
    c = (p * w[:, None]).sum(axis=0) / w.sum()
    return float(np.sqrt((w * (((p - c) ** 2).sum(axis=1) + 0.6 * r ** 2)).sum() / w.sum()))


def r_out(agg) -> float:
    """Radius of the smallest sphere about the centre of mass enclosing all monomers."""
    p, r = _as_arrays(agg)
    c = center_of_mass((p, r))
    return float((np.sqrt(((p - c) ** 2).sum(axis=1)) + r).max())


def contact_pairs(agg, contact_rtol: float = 1e-6) -> np.ndarray:
    """Pairs (i < j) with |x_i - x_j| <= (r_i + r_j)(1 + contact_rtol), shape (M, 2)."""
    p, r = _as_arrays(agg)
    if len(p) < 2:
        return np.empty((0, 2), dtype=np.intp)
    tree = cKDTree(p)
    pairs = tree.query_pairs(2 * r.max() * (1 + contact_rtol), output_type="ndarray")
    if len(pairs) == 0:
        return pairs.reshape(0, 2)
    d = np.sqrt(((p[pairs[:, 0]] - p[pairs[:, 1]]) ** 2).sum(axis=1))
    return pairs[d <= (r[pairs[:, 0]] + r[pairs[:, 1]]) * (1 + contact_rtol)]


def coordination(agg, contact_rtol: float = 1e-6) -> tuple[float, np.ndarray]:
    """Mean coordination number (contacts per monomer) and the per-monomer counts (N,)."""
    p, _ = _as_arrays(agg)
    pairs = contact_pairs(agg, contact_rtol)
    z = np.bincount(pairs.ravel(), minlength=len(p))
    return float(z.mean()) if len(p) else 0.0, z


def n_components(agg, contact_rtol: float = 1e-6) -> int:
    """Number of connected pieces of the contact graph (1 for a connected aggregate)."""
    p, _ = _as_arrays(agg)
    pairs = contact_pairs(agg, contact_rtol)
    n = len(p)
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return int(connected_components(g, directed=False)[0])


def max_overlap(agg) -> float:
    """Largest overlap (r_i + r_j - |x_i - x_j|) / (r_i + r_j) over all pairs (<= 0 if
    nothing overlaps; 0 for touching pairs)."""
    p, r = _as_arrays(agg)
    if len(p) < 2:
        return 0.0
    pairs = cKDTree(p).query_pairs(2 * r.max(), output_type="ndarray")
    if len(pairs) == 0:
        return -np.inf
    s = r[pairs[:, 0]] + r[pairs[:, 1]]
    d = np.sqrt(((p[pairs[:, 0]] - p[pairs[:, 1]]) ** 2).sum(axis=1))
    return float(((s - d) / s).max())


# --------------------------------------------------------------------------- projected area
def _union_area_lattice(xy: np.ndarray, r: np.ndarray, h: float, shift: np.ndarray) -> float:
    """Area of a union of disks by counting points of a square lattice (spacing h, offset
    ``shift`` in [0, h)^2) that lie in any disk.  Unbiased over a uniform random shift."""
    lo = xy.min(axis=0) - r.max() - h
    origin = lo - np.mod(lo - shift, h)
    k = int(np.ceil(2 * r.max() / h)) + 2
    dims = np.ceil((xy.max(axis=0) + r.max() + h - origin) / h).astype(np.int64) + 2
    grid = np.zeros(int(dims[0]) * int(dims[1]), dtype=bool)
    base = np.floor((xy - r[:, None] - origin) / h).astype(np.int64)
    off = np.arange(k)
    r2 = r * r
    # process in blocks to bound memory: per block (m, k, k) candidate points
    blk = max(1, 2_000_000 // (k * k))
    for s in range(0, len(xy), blk):
        b = base[s:s + blk]
        ix = b[:, 0:1] + off[None, :]                    # (m, k)
        iy = b[:, 1:2] + off[None, :]
        gx = origin[0] + ix * h - xy[s:s + blk, 0:1]     # (m, k) offsets from centre
        gy = origin[1] + iy * h - xy[s:s + blk, 1:2]
        inside = gx[:, :, None] ** 2 + gy[:, None, :] ** 2 <= r2[s:s + blk, None, None]
        flat = (ix[:, :, None] * dims[1] + iy[:, None, :])[inside]
        grid[flat] = True
    return float(np.count_nonzero(grid)) * h * h


def _feret_ratio(xy: np.ndarray, r: np.ndarray, n_angles: int = 180) -> float:
    """Largest over smallest caliper diameter of a union of disks (equal radii exact;
    mixed radii use the hull of centres plus the largest radius)."""
    pts = xy
    if len(xy) >= 4:
        try:
            pts = xy[ConvexHull(xy).vertices]
        except QhullError:    # collinear projection
            pts = xy
    a = np.arange(n_angles) * (np.pi / n_angles)
    u = np.stack([np.cos(a), np.sin(a)], axis=1)
    proj = pts @ u.T
    w = proj.max(axis=0) - proj.min(axis=0) + 2 * r.max()
    return float(w.max() / w.min())


class ProjectedArea:
    """Orientation-averaged projected area with its statistical error.

    Parameters
    ----------
    rtol : float
        Target relative standard error of the mean area; orientations are added in batches
        of ``batch`` until it is reached (and at least ``min_orientations`` were used).
    resolution : float or None
        Lattice spacing h in units of the smallest monomer radius (default: 0.25 for
        N <= 20000, 0.5 above; the estimate is unbiased for any h because the lattice is
        shifted at random for every orientation, h only sets the noise).
    min_orientations, max_orientations, batch : int
        Orientation counts.
    seed : int, Generator or None
        Seed of the orientations and lattice shifts (default 0: reproducible).

    Notes
    -----
    Each orientation is a uniform random rotation; the monomer disks are projected on
    the xy plane and the area of their union is counted on a randomly shifted square
    lattice.  The reported error is the standard error of the mean over orientations
    (which includes the lattice noise).  If ``max_orientations`` is reached before
    ``rtol``, ``converged`` is False and the achieved error is reported, not hidden.
    """

    def __init__(self, rtol: float = 0.005, resolution: float | None = None,
                 min_orientations: int = 32, max_orientations: int = 4096, batch: int = 16,
                 seed=0):
        self.rtol = check_positive("ProjectedArea", "rtol", rtol)
        self.resolution = None if resolution is None else check_positive(
            "ProjectedArea", "resolution", resolution)
        self.min_orientations = check_int("ProjectedArea", "min_orientations", min_orientations, 2)
        self.max_orientations = check_int("ProjectedArea", "max_orientations", max_orientations,
                                          self.min_orientations)
        self.batch = check_int("ProjectedArea", "batch", batch, 1)
        self.seed = seed
        self._res = None

    def compute(self, agg) -> "ProjectedArea":
        """Measure ``agg`` (an Aggregate or (positions, radii)); returns self."""
        p, r = _as_arrays(agg)
        rng = make_rng(self.seed)
        n = len(p)
        res = self.resolution if self.resolution is not None else (0.25 if n <= 20000 else 0.5)
        h = res * float(r.min())
        c = p - center_of_mass((p, r))
        areas, ferets = [], []
        while True:
            for _ in range(self.batch):
                R = random_rotation(rng)
                xy = c @ R[:2].T
                areas.append(_union_area_lattice(xy, r, h, rng.random(2) * h))
                ferets.append(_feret_ratio(xy, r))
            m = len(areas)
            mean = float(np.mean(areas))
            err = float(np.std(areas, ddof=1) / np.sqrt(m))
            if m >= self.min_orientations and (err <= self.rtol * mean):
                converged = True
                break
            if m >= self.max_orientations:
                converged = False
                break
        self._res = dict(sigma=mean, sigma_err=err, n_orientations=m, converged=converged,
                         volume_sum=float((r ** 3).sum()),
                         resolution=h, areas=np.array(areas), elongation=float(np.mean(ferets)),
                         elongation_err=float(np.std(ferets, ddof=1) / np.sqrt(m)),
                         rtol=self.rtol)
        return self

    def _get(self, k):
        if self._res is None:
            raise AggregateError("ProjectedArea: call compute(aggregate) first")
        return self._res[k]

    @property
    def sigma(self) -> float:
        """Mean projected area (m^2)."""
        return self._get("sigma")

    @property
    def sigma_err(self) -> float:
        """Standard error of ``sigma`` (m^2)."""
        return self._get("sigma_err")

    @property
    def r_sigma(self) -> float:
        """R_sigma = sqrt(sigma / pi) (m)."""
        return float(np.sqrt(self.sigma / np.pi))

    @property
    def converged(self) -> bool:
        """Whether the target rtol was reached."""
        return self._get("converged")

    @property
    def phi_sigma(self) -> float:
        """phi_sigma = sum r_i^3 / r_sigma^3 of the measured aggregate."""
        return self._get("volume_sum") / self.r_sigma ** 3

    @property
    def areas(self) -> np.ndarray:
        """Projected area of each orientation used (m^2); ``sigma`` is their mean."""
        return self._get("areas")

    @property
    def n_orientations(self) -> int:
        """Number of orientations used."""
        return self._get("n_orientations")

    @property
    def elongation(self) -> float:
        """Mean d_max/d_min of the projections."""
        return self._get("elongation")

    @property
    def results(self) -> dict:
        """All results as a dict (copy)."""
        self._get("sigma")
        return dict(self._res)


def projected_area(agg, rtol: float = 0.005, seed=0, **kw) -> tuple[float, float]:
    """Orientation-averaged projected area and its standard error (m^2); see
    :class:`ProjectedArea`."""
    pa = ProjectedArea(rtol=rtol, seed=seed, **kw).compute(agg)
    return pa.sigma, pa.sigma_err


# --------------------------------------------------------------------------- profiles & fits
def _ball_sphere_volume(R: float, d: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Volume of the part of spheres (centre distance d, radius a) inside a ball of
    radius R centred on the origin."""
    v = np.zeros_like(d)
    full = d + a <= R
    v[full] = 4 / 3 * np.pi * a[full] ** 3
    inner = (d + R <= a) & ~full          # ball inside sphere
    v[inner] = 4 / 3 * np.pi * R ** 3
    part = ~full & ~inner & (d < R + a)
    dd, aa = d[part], a[part]
    v[part] = (np.pi * (R + aa - dd) ** 2 *
               (dd * dd + 2 * dd * aa - 3 * aa * aa + 2 * dd * R + 6 * aa * R - 3 * R * R)
               / (12 * dd))
    return v


def density_profile(agg, n_bins: int = 40, r_max: float | None = None):
    """Radial filling-factor profile phi(r) about the centre of mass.

    The monomer volume inside each spherical shell is computed exactly (sphere-ball
    intersection volumes), so phi(r) is the true volume fraction of the shell.

    Parameters
    ----------
    agg : Aggregate or (positions, radii)
    n_bins : int
        Number of equal-width shells.
    r_max : float, optional
        Outer radius (default R_out).

    Returns
    -------
    r_mid : ndarray (n_bins,)
        Shell mid radii (m).
    phi : ndarray (n_bins,)
        Filling factor of each shell.
    edges : ndarray (n_bins + 1,)
        Shell edges (m).
    """
    p, r = _as_arrays(agg)
    n_bins = check_int("density_profile", "n_bins", n_bins, 1)
    c = center_of_mass((p, r))
    d = np.sqrt(((p - c) ** 2).sum(axis=1))
    rm = float((d + r).max()) if r_max is None else check_positive("density_profile", "r_max", r_max)
    edges = np.linspace(0.0, rm, n_bins + 1)
    cum = np.array([_ball_sphere_volume(R, d, r).sum() if R > 0 else 0.0 for R in edges])
    shell = 4 / 3 * np.pi * np.diff(edges ** 3)
    return 0.5 * (edges[1:] + edges[:-1]), np.diff(cum) / shell, edges


def core_filling_factor(agg, fraction: float = 0.5, radius: float | None = None) -> float:
    """Filling factor of the core: monomer volume inside a ball about the centre of mass
    divided by the ball's volume.

    The ball's radius is ``fraction`` R_out (default half the outer radius) unless
    ``radius`` (m) is given.  Monomers cut by the ball's surface count with the exact
    volume of their part inside it (sphere-sphere intersection), so the value is the
    true volume fraction of the ball.
    """
    p, r = _as_arrays(agg)
    c = center_of_mass((p, r))
    d = np.sqrt(((p - c) ** 2).sum(axis=1))
    if radius is None:
        fraction = check_range("core_filling_factor", "fraction", fraction, 0.0, 1.0)
        radius = fraction * float((d + r).max())
    else:
        radius = check_positive("core_filling_factor", "radius", radius)
    return float(_ball_sphere_volume(radius, d, r).sum() / (4 / 3 * np.pi * radius ** 3))


def core_profile(agg, fractions=None):
    """Cumulative filling factor phi(< f R_out) inside balls of radius f R_out about the
    centre of mass (exact partial volumes, as :func:`core_filling_factor`).

    Parameters
    ----------
    agg : Aggregate or (positions, radii)
    fractions : array_like, optional
        Radii in units of R_out, in (0, 1] (default 0.05, 0.10, ..., 1.0).

    Returns
    -------
    fractions : ndarray
    phi : ndarray
        phi(< f R_out) for each fraction; phi at f = 0.5 is the core filling factor.
    """
    p, r = _as_arrays(agg)
    f = np.arange(1, 21) / 20 if fractions is None else np.atleast_1d(
        np.asarray(fractions, dtype=float))
    if f.size == 0 or not np.all((f > 0) & (f <= 1)):
        raise AggregateError(f"core_profile: fractions={fractions!r} must lie in (0, 1]")
    c = center_of_mass((p, r))
    d = np.sqrt(((p - c) ** 2).sum(axis=1))
    ro = float((d + r).max())
    phi = np.array([_ball_sphere_volume(x * ro, d, r).sum() / (4 / 3 * np.pi * (x * ro) ** 3)
                    for x in f])
    return f, phi


def fit_fractal_growth(n, rg, r0: float, n_min: float = 16, n_max: float | None = None) -> dict:
    """Fit N = kf (Rg/r0)^Df to a growth sequence by least squares in log-log.

    Parameters
    ----------
    n, rg : array_like
        Sizes and radii of gyration (m) of the growth sequence (``aggregate.history``).
    r0 : float
        Monomer radius (m).
    n_min, n_max : float
        Fit range in N (inclusive); default from 16 to the largest N.

    Returns
    -------
    dict
        ``df``, ``kf``, ``df_err`` (standard error of the slope), ``n_range`` (the fit
        range actually used), ``n_points``.
    """
    n = np.asarray(n, dtype=float); rg = np.asarray(rg, dtype=float)
    n_max = n.max() if n_max is None else n_max
    m = (n >= n_min) & (n <= n_max) & (rg > 0)
    if m.sum() < 3:
        raise AggregateError(f"fit_fractal_growth: only {int(m.sum())} growth points in "
                             f"N in [{n_min}, {n_max}]; need >= 3 (lower n_min or grow larger)")
    x = np.log(rg[m] / r0); y = np.log(n[m])
    A = np.stack([x, np.ones_like(x)], axis=1)
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    df, lk = coef
    dof = max(len(x) - 2, 1)
    s2 = float(((y - A @ coef) ** 2).sum() / dof)
    cov = s2 * np.linalg.inv(A.T @ A)
    return dict(df=float(df), kf=float(np.exp(lk)), df_err=float(np.sqrt(cov[0, 0])),
                n_range=(float(n[m].min()), float(n[m].max())), n_points=int(m.sum()),
                method="growth sequence, N = kf (Rg_point/r0)^Df")


def fit_fractal_profile(agg, r_min: float | None = None, r_max: float | None = None) -> dict:
    """Fractal dimension from the cumulative mass-radius relation M(<r) ~ r^Df.

    Fits log(number of monomer volumes inside r) against log r between ``r_min``
    (default 2 r0) and ``r_max`` (default Rg_point, inside the outer cut-off).

    Returns
    -------
    dict
        ``df``, ``df_err``, ``k_m`` (prefactor of N(<r) = k_m (r/r0)^Df: *not* kf, which
        is defined through Rg) and the fit range ``r_range`` (m).
    """
    p, r = _as_arrays(agg)
    r0 = float(r.mean())
    c = center_of_mass((p, r))
    d = np.sqrt(((p - c) ** 2).sum(axis=1))
    lo = 2 * r0 if r_min is None else r_min
    hi = rg_point((p, r)) if r_max is None else r_max
    if not hi > lo * 1.5:
        raise AggregateError(f"fit_fractal_profile: fit range [{lo:.3g}, {hi:.3g}] m is too "
                             "short (aggregate too small); give r_min/r_max explicitly")
    R = np.geomspace(lo, hi, 20)
    v0 = 4 / 3 * np.pi * r0 ** 3
    Nr = np.array([_ball_sphere_volume(x, d, r).sum() / v0 for x in R])
    keep = Nr > 0          # a fractal's centre of mass may lie in empty space
    if keep.sum() < 5:
        raise AggregateError("fit_fractal_profile: fewer than 5 radii with monomers inside "
                             f"[{lo:.3g}, {hi:.3g}] m; give r_min/r_max explicitly")
    R, Nr = R[keep], Nr[keep]
    lo = float(R[0])
    x, y = np.log(R / r0), np.log(Nr)
    A = np.stack([x, np.ones_like(x)], axis=1)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    s2 = float(((y - A @ coef) ** 2).sum() / max(len(x) - 2, 1))
    cov = s2 * np.linalg.inv(A.T @ A)
    return dict(df=float(coef[0]), df_err=float(np.sqrt(cov[0, 0])), k_m=float(np.exp(coef[1])),
                r_range=(float(lo), float(hi)), method="mass-radius profile about the centre of mass")


# --------------------------------------------------------------------------- all together
def measure(agg, rtol: float = 0.005, seed=0, contact_rtol: float = 1e-6,
            profile_bins: int = 20) -> dict:
    """All structure metrics of one aggregate as a JSON-friendly dict (SI units).

    Keys: ``n``, ``center_of_mass``, ``rg_point``, ``rg_solid``, ``r_out``, ``sigma``,
    ``sigma_err``, ``sigma_rtol``, ``sigma_converged``, ``n_orientations``, ``r_sigma``,
    ``phi_sigma``, ``phi_sigma_err``, ``phi_out``, ``coordination``, ``n_components``,
    ``max_overlap``, ``elongation``, ``profile`` (``r``, ``phi``), ``phi_core`` (filling
    factor inside half the outer radius, :func:`core_filling_factor`), and ``fractal_growth``
    (if the aggregate has a growth history with >= 3 points above N = 16) and
    ``fractal_profile`` (if the aggregate is large enough).
    """
    p, r = _as_arrays(agg)
    pa = ProjectedArea(rtol=rtol, seed=seed).compute((p, r))
    vsum = float((r ** 3).sum())
    rs = pa.r_sigma
    phis = pa.phi_sigma
    ro = r_out((p, r))
    zbar, _ = coordination((p, r), contact_rtol)
    rm, phi, _ = density_profile((p, r), profile_bins)
    out = dict(n=len(p), center_of_mass=center_of_mass((p, r)).tolist(),
               rg_point=rg_point((p, r)), rg_solid=rg_solid((p, r)), r_out=ro,
               sigma=pa.sigma, sigma_err=pa.sigma_err, sigma_rtol=rtol,
               sigma_converged=pa.converged, n_orientations=pa.n_orientations,
               r_sigma=rs, phi_sigma=phis,
               phi_sigma_err=1.5 * phis * pa.sigma_err / pa.sigma,
               phi_out=vsum / ro ** 3, coordination=zbar,
               n_components=n_components((p, r), contact_rtol), max_overlap=max_overlap((p, r)),
               elongation=pa.elongation, profile=dict(r=rm.tolist(), phi=phi.tolist()),
               phi_core=core_filling_factor((p, r)))
    if isinstance(agg, Aggregate) and "n" in agg.history and "rg" in agg.history:
        try:
            out["fractal_growth"] = fit_fractal_growth(agg.history["n"], agg.history["rg"],
                                                       float(r.mean()))
        except AggregateError:
            pass
    try:
        out["fractal_profile"] = fit_fractal_profile((p, r))
    except AggregateError:
        pass
    return out
