"""Aggregate families of a requested filling factor phi_sigma at a given N.

:func:`build_phi_family` chooses one generator parameter (the fractal dimension Df of
tunable PCA/CCA at fixed kf, or kf at fixed Df) so that the mean phi_sigma of an ensemble
of aggregates (one per seed, the project's metric: orientation-averaged projected area,
:class:`~dustagg.aggregates.metrics.ProjectedArea`) lies within a stated relative
tolerance of the target, and reports the achieved mean and its scatter over seeds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core import DEFAULT_R0, AggregateError, InfeasibleError, check_int, check_positive
from ..metrics import ProjectedArea
from .tunable import build_tunable_cca, build_tunable_pca

#: default relative tolerance on the family's mean phi_sigma
PHI_RTOL = 0.02

_FAMILIES = {"tunable-pca": build_tunable_pca, "tunable-cca": build_tunable_cca}
_BOUNDS = {"df": (1.05, 3.0), "kf": (0.3, 6.0)}


@dataclass
class PhiFamily:
    """An ensemble of aggregates whose mean phi_sigma meets a target.

    Attributes: ``aggregates`` (one per seed), ``phi`` (phi_sigma of each), ``target``,
    ``rtol``, ``mean``, ``std`` (scatter over seeds, ddof=1), ``sem`` (standard error of
    the mean), ``family``, ``params`` (the generator's parameters, the chosen one
    included), ``vary`` (which one was chosen), ``trials`` (every (value, mean phi) tried).
    """

    aggregates: list
    phi: np.ndarray
    target: float
    rtol: float
    family: str
    vary: str
    params: dict
    trials: list = field(default_factory=list)

    @property
    def mean(self) -> float:
        return float(np.mean(self.phi))

    @property
    def std(self) -> float:
        return float(np.std(self.phi, ddof=1)) if len(self.phi) > 1 else 0.0

    @property
    def sem(self) -> float:
        return self.std / np.sqrt(len(self.phi))

    def summary(self) -> dict:
        """JSON-ready description: target, tolerance, achieved mean, scatter, parameters."""
        return dict(family=self.family, vary=self.vary, params=dict(self.params),
                    target=self.target, rtol=self.rtol, mean=self.mean, std=self.std,
                    sem=self.sem, n_seeds=len(self.phi), phi=[float(x) for x in self.phi],
                    trials=[[float(a), float(b)] for a, b in self.trials])


def _phi_sigma(agg, rtol_area):
    return ProjectedArea(rtol=rtol_area, seed=0).compute(agg).phi_sigma


def build_phi_family(n: int, phi_sigma: float, *, family: str = "tunable-pca",
                     vary: str = "df", kf: float = 1.6, df: float = 2.0,
                     seeds=range(6), rtol: float = PHI_RTOL, r0: float = DEFAULT_R0,
                     bounds: tuple | None = None, max_iter: int = 14,
                     area_rtol: float = 0.005, **builder_kw) -> PhiFamily:
    """Aggregates of ``n`` monomers whose mean phi_sigma is within ``rtol`` of ``phi_sigma``.

    The generator parameter ``vary`` (``"df"`` at fixed ``kf``, or ``"kf"`` at fixed
    ``df``) is found by bracketing and regula falsi on the mean phi_sigma of the ensemble
    (one aggregate per seed; the same seeds at every trial, so that the trials differ only
    through the parameter).  phi_sigma rises with Df at fixed kf and with kf at fixed Df.

    Parameters
    ----------
    n : int
        Monomers per aggregate.
    phi_sigma : float
        Target mean phi_sigma, in (0, 1).
    family : {"tunable-pca", "tunable-cca"}
        Generator.
    vary : {"df", "kf"}
        Parameter to choose.
    kf, df : float
        The fixed parameter (the other one is ignored).
    seeds : iterable of int
        One aggregate per seed (>= 2 seeds, so that the scatter is defined).
    rtol : float
        Relative tolerance on the mean: |mean - target| <= rtol * target (default 2 %).
    r0 : float
        Monomer radius (m).
    bounds : (lo, hi), optional
        Search interval of the parameter (default Df in [1.05, 3], kf in [0.3, 6]).
    max_iter : int
        Largest number of ensemble builds.
    area_rtol : float
        Relative standard error of each projected area.
    **builder_kw
        Passed on to the builder (e.g. ``law_radius``, ``n_sub``; ``start`` defaults to
        ``"approach"`` so that low Df or kf can be reached).

    Returns
    -------
    PhiFamily
        With ``mean``, ``std``, ``sem`` and every trial.

    Raises
    ------
    AggregateError
        Bad arguments (named, with the value and what is allowed).
    InfeasibleError
        The target lies outside what the generator reaches in ``bounds`` (the message
        gives the reachable range), or ``max_iter`` builds did not meet ``rtol``.
    """
    fn = "build_phi_family"
    n = check_int(fn, "n", n, 3)
    target = check_positive(fn, "phi_sigma", phi_sigma)
    if target >= 1:
        raise AggregateError(f"{fn}: phi_sigma={phi_sigma!r} must lie in (0, 1)")
    if family not in _FAMILIES:
        raise AggregateError(f"{fn}: family={family!r}; allowed: "
                             + ", ".join(repr(k) for k in _FAMILIES))
    if vary not in _BOUNDS:
        raise AggregateError(f"{fn}: vary={vary!r}; allowed: 'df', 'kf'")
    rtol = check_positive(fn, "rtol", rtol)
    seeds = list(seeds)
    if len(seeds) < 2:
        raise AggregateError(f"{fn}: seeds={seeds!r}: give at least 2 seeds")
    max_iter = check_int(fn, "max_iter", max_iter, 2)
    lo, hi = _BOUNDS[vary] if bounds is None else tuple(float(b) for b in bounds)
    if not lo < hi:
        raise AggregateError(f"{fn}: bounds={bounds!r} must be (lo, hi) with lo < hi")
    build = _FAMILIES[family]
    builder_kw.setdefault("start", "approach")
    fixed = dict(kf=check_positive(fn, "kf", kf)) if vary == "df" else dict(
        df=check_positive(fn, "df", df))
    trials, cache = [], {}

    def ensemble(x):
        """(mean phi, aggregates, phis) at parameter x, or None if x is infeasible."""
        if x in cache:
            return cache[x]
        p = dict(fixed, **{vary: x})
        try:
            aggs = [build(n, p["df"], p["kf"], r0, s, **builder_kw) for s in seeds]
        except InfeasibleError:
            cache[x] = None
            return None
        phis = np.array([_phi_sigma(a, area_rtol) for a in aggs])
        cache[x] = (float(phis.mean()), aggs, phis)
        trials.append((x, float(phis.mean())))
        return cache[x]

    def done(x, res):
        return PhiFamily(aggregates=res[1], phi=res[2], target=target, rtol=rtol,
                         family=family, vary=vary, params=dict(fixed, **{vary: x}, n=n, r0=r0,
                                                               **builder_kw), trials=trials)

    def ok(res):
        return abs(res[0] - target) <= rtol * target

    # feasible end points: shrink an infeasible end towards the other one
    ends = []
    for x, other in ((lo, hi), (hi, lo)):
        res = ensemble(x)
        k = 0
        while res is None and k < 6:
            x = x + 0.2 * (other - x)
            res = ensemble(x); k += 1
        if res is None:
            raise InfeasibleError(f"{fn}: {family} with {fixed} cannot be built near "
                                  f"{vary}={x:.4g} (searched from {lo}..{hi})")
        ends.append((x, res))
    (xa, ra), (xb, rb) = ends
    for x, r in ends:
        if ok(r):
            return done(x, r)
    fa, fb = ra[0] - target, rb[0] - target
    if fa * fb > 0:
        raise InfeasibleError(
            f"{fn}: phi_sigma={target:g} is outside the range {family} reaches at N={n} "
            f"with {fixed}: {min(ra[0], rb[0]):.4g}-{max(ra[0], rb[0]):.4g} for {vary} in "
            f"[{xa:.4g}, {xb:.4g}]")
    best = min(ends, key=lambda e: abs(e[1][0] - target))
    for _ in range(max_iter - len(trials)):
        x = xa - fa * (xb - xa) / (fb - fa)          # regula falsi
        x = min(max(x, xa + 0.02 * (xb - xa)), xb - 0.02 * (xb - xa))
        res = ensemble(x)
        if res is None:                  # infeasible inside: bisect towards the feasible end
            x = 0.5 * (xa + xb)
            res = ensemble(x)
            if res is None:
                break
        if abs(res[0] - target) < abs(best[1][0] - target):
            best = (x, res)
        if ok(res):
            return done(x, res)
        f = res[0] - target
        if f * fa < 0:
            xb, fb = x, f
        else:
            xa, fa = x, f
    raise InfeasibleError(
        f"{fn}: no {vary} met phi_sigma={target:g} within rtol={rtol:g} in {len(trials)} "
        f"ensemble builds (closest: {vary}={best[0]:.4g} gives {best[1][0]:.4g}); the seed "
        f"scatter may exceed the tolerance: use more seeds or a larger rtol")
