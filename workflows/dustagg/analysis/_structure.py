"""Adapter to the structure metrics of :mod:`dustagg.aggregates.metrics`.

The metrics themselves (φ_σ, R_out, Rg) live in ``dustagg.aggregates.metrics`` (one concept,
one place); this module only maps their API onto what the fragment analysis needs, so if
that API changes only :func:`fragment_structure` has to follow.
"""

from __future__ import annotations

import importlib

import numpy as np

__all__ = ["fragment_structure", "metrics_module"]


def metrics_module():
    """Import :mod:`dustagg.aggregates.metrics`, or explain why it is missing."""
    try:
        return importlib.import_module("dustagg.aggregates.metrics")
    except ImportError as exc:
        raise ImportError(
            "dustagg.analysis: per-fragment structure (phi_sigma, R_out, Rg) needs "
            f"dustagg.aggregates.metrics, which could not be imported ({exc}); compute fragments "
            "without positions/radii to skip the structure metrics"
        ) from exc


def _pick(mod, *names):
    for name in names:
        fn = getattr(mod, name, None)
        if callable(fn):
            return fn
    raise ImportError(
        f"dustagg.analysis._structure: dustagg.aggregates.metrics has none of {names}; "
        "update the adapter dustagg/analysis/_structure.py to the metrics API"
    )


def fragment_structure(positions, radii, n_orientations: int = 200, seed=0) -> dict:
    """φ_σ, R_out and Rg of one fragment, computed by :mod:`dustagg.aggregates.metrics`.

    Parameters
    ----------
    positions : ndarray, shape (n, 3)
        Monomer centres.
    radii : ndarray, shape (n,)
        Monomer radii (same length unit).
    n_orientations : int
        Random orientations for the orientation-averaged projected area σ.
    seed : int or None
        Seed of those orientations.

    Returns
    -------
    dict
        ``{"phi_sigma": float, "R_out": float, "Rg": float}``; R_out and Rg in the length unit
        of ``positions``. Rg includes each monomer's own sqrt(3/5) r (``rg_solid``);
        φ_σ = Σ r³ / R_σ³ with R_σ from ``n_orientations`` random projections.
    """
    mod = metrics_module()
    p = np.asarray(positions, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64)
    rg = _pick(mod, "rg_solid", "radius_of_gyration", "rg")  # includes sqrt(3/5) r per monomer
    rout = _pick(mod, "r_out", "outer_radius")
    n_or = max(2, int(n_orientations))
    area = mod.ProjectedArea(min_orientations=n_or, max_orientations=n_or,
                             batch=min(16, n_or), seed=seed).compute((p, r))
    phi_sigma = area.phi_sigma
    return {"phi_sigma": phi_sigma, "R_out": float(rout((p, r))), "Rg": float(rg((p, r)))}
