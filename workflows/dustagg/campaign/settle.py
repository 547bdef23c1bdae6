"""When a collision's outcome is settled, which fragments can leave the run, and how fast the
remaining pairs can still approach (the rule and its argument: docs/campaigns.md, "Stop
criterion").

Everything here works on one snapshot (atom ids, contact pairs, positions, velocities, mass
weights, radii) and is pure: the runner (:mod:`dustagg.campaign.lammps_runner`) keeps the
history (previous partition, ages of fragments) in its JSON state.

* :func:`fragment_view` -- fragments (connected components of the contact graph) with mass,
  centre of mass X, velocity V and the radius R of the sphere about X that encloses them;
* :func:`predict_encounters` -- pairs of fragments whose enclosing spheres, moving on straight
  lines, touch, and when; :func:`earliest_contact_bound` -- for such a pair, the earliest
  time any of their monomers can touch as rigid spinning bodies; :func:`assess_encounters`
  -- which encounters fall within a horizon and what they mean for the stop and removal;
* :func:`predict_reach` -- pairs of fragments that can reach each other within a horizon
  when each one's sphere grows at its internal speed (what the removal needs);
* :func:`big_partition_change` -- did the partition of the fragments of at least q monomers
  change between two snapshots, and how many monomers moved between small and big fragments
  (re-accretion and erosion);
* :func:`approach_speed` -- the fastest relative speed of two monomers not in contact that can
  meet within a given time (what the timestep must resolve).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..analysis.fragments import contact_components

__all__ = ["FragmentView", "fragment_view", "predict_encounters", "big_partition_change",
           "EncounterReport", "assess_encounters", "earliest_contact_bound", "spin",
           "approach_speed", "member_digest", "predict_reach",
           "rigid_encounter_time"]


@dataclass
class FragmentView:
    """Fragments of one snapshot (index 0 = largest, the order of
    :func:`~dustagg.analysis.fragments.contact_components`)."""

    labels: np.ndarray   # fragment of each atom
    sizes: np.ndarray    # monomers per fragment
    M: np.ndarray        # mass (weights as given)
    X: np.ndarray        # centre of mass (n, 3)
    V: np.ndarray        # centre-of-mass velocity (n, 3)
    R: np.ndarray        # enclosing radius about X (max |x - X| + r)
    W: np.ndarray | None = None   # spin (n, 3) from the monomers' velocities
    x: np.ndarray | None = None   # monomer positions and radii (per atom), for the
    r: np.ndarray | None = None   # monomer-level refinement of the encounters
    U: np.ndarray | None = None   # internal speed: max |v_i - V| over the monomers (0: one)

    @property
    def n(self) -> int:
        return int(self.sizes.size)


def spin(x, v, m, r) -> np.ndarray:
    """Angular velocity of a group of spheres from their centres' velocities about the
    centre of mass: I^-1 L with the centres' (point-mass) inertia I and angular momentum L
    (the spheres' own spins are not in the atom dump), exact for a rigid rotation; least
    squares when I is singular (a monomer: 0, a dimer: no spin about its axis)."""
    x, v, m, r = (np.asarray(a, dtype=float) for a in (x, v, m, r))
    if len(x) < 2:
        return np.zeros(3)
    M = m.sum()
    dx = x - (m[:, None] * x).sum(0) / M
    dv = v - (m[:, None] * v).sum(0) / M
    L = (m[:, None] * np.cross(dx, dv)).sum(0)
    inertia = (m * (dx * dx).sum(1)).sum() * np.eye(3) - (
        m[:, None, None] * dx[:, :, None] * dx[:, None, :]).sum(0)
    return np.linalg.lstsq(inertia, L, rcond=1e-12)[0]


def fragment_view(ids, pairs, x, v, m, r) -> FragmentView:
    labels, n = contact_components(ids, pairs)
    x, v, m, r = (np.asarray(a, dtype=float) for a in (x, v, m, r))
    sizes = np.bincount(labels, minlength=n)
    M = np.bincount(labels, weights=m, minlength=n)
    X = np.stack([np.bincount(labels, weights=m * x[:, k], minlength=n) for k in range(3)], 1)
    V = np.stack([np.bincount(labels, weights=m * v[:, k], minlength=n) for k in range(3)], 1)
    X, V = X / M[:, None], V / M[:, None]
    R = np.zeros(n)
    np.maximum.at(R, labels, np.linalg.norm(x - X[labels], axis=1) + r)
    W = np.zeros((n, 3))
    for f in np.flatnonzero(sizes > 1):
        sel = labels == f
        W[f] = spin(x[sel], v[sel], m[sel], r[sel])
    U = np.zeros(n)
    np.maximum.at(U, labels, np.linalg.norm(v - V[labels], axis=1))
    return FragmentView(labels, sizes, M, X, V, R, W, x, r, U)


def earliest_contact_bound(fv: FragmentView, a: int, b: int) -> float:
    """A lower bound on the time before any monomer of fragment a can touch one of b, both
    moving as rigid bodies (centre-of-mass velocity V, spin W): the relative speed of two
    material points is at most |V_b - V_a| + |W_a| rho_i + |W_b| rho_j (rho: distance from
    the centre of mass), so no pair closes its surface gap g_ij before g_ij / that speed."""
    ia, ib = np.flatnonzero(fv.labels == a), np.flatnonzero(fv.labels == b)
    xa, xb = fv.x[ia], fv.x[ib]
    rho_a = np.linalg.norm(xa - fv.X[a], axis=1)
    rho_b = np.linalg.norm(xb - fv.X[b], axis=1)
    gap = (np.linalg.norm(xa[:, None, :] - xb[None, :, :], axis=2)
           - fv.r[ia][:, None] - fv.r[ib][None, :])
    u = (np.linalg.norm(fv.V[b] - fv.V[a]) + np.linalg.norm(fv.W[a]) * rho_a[:, None]
         + np.linalg.norm(fv.W[b]) * rho_b[None, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(u > 0, np.maximum(gap, 0.0) / u, np.where(gap > 0, np.inf, 0.0))
    return float(t.min())


def rigid_encounter_time(fv: FragmentView, a: int, b: int, horizon: float,
                         max_samples: int = 4000) -> float:
    """First time in [0, horizon] at which a monomer of fragment a can touch one of b when
    both move as rigid bodies (centre-of-mass velocity V, constant spin W), by conservative
    advancement (the next sample after gap / u, u the fastest closing speed of two of their
    monomers, at least horizon / max_samples; a gap within u horizon / max_samples counts as
    touching). Returns
    inf when they do not touch within the horizon (for pairs whose spheres overlap while
    their centres recede, where the speed bound of :func:`earliest_contact_bound` is blind
    to the direction)."""
    ia, ib = np.flatnonzero(fv.labels == a), np.flatnonzero(fv.labels == b)
    da, db = fv.x[ia] - fv.X[a], fv.x[ib] - fv.X[b]
    ra, rb = fv.r[ia], fv.r[ib]
    rho_a = float(np.linalg.norm(da, axis=1).max())
    rho_b = float(np.linalg.norm(db, axis=1).max())
    u = (float(np.linalg.norm(fv.V[b] - fv.V[a])) + float(np.linalg.norm(fv.W[a])) * rho_a
         + float(np.linalg.norm(fv.W[b])) * rho_b)
    if not u > 0:
        gap = (np.linalg.norm((fv.X[b] + db)[None] - (fv.X[a] + da)[:, None], axis=2)
               - ra[:, None] - rb[None, :])
        return 0.0 if gap.min() <= 0 else np.inf
    # conservative advancement: no two monomers close faster than u, so none touches
    # before gap / u; steps never shorter than horizon / max_samples, and a gap within what
    # the bodies can close in such a step counts as touching
    dt_min = horizon / max_samples
    slack = u * dt_min

    def rot(w, t):
        ang = float(np.linalg.norm(w)) * t
        if ang == 0.0:
            return np.eye(3)
        k = np.asarray(w) / np.linalg.norm(w)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        return np.eye(3) + np.sin(ang) * K + (1 - np.cos(ang)) * K @ K

    t = 0.0
    while t <= horizon:
        pa = fv.X[a] + fv.V[a] * t + da @ rot(fv.W[a], t).T
        pb = fv.X[b] + fv.V[b] * t + db @ rot(fv.W[b], t).T
        g = float((cKDTree(pb).query(pa)[0] - ra - rb.max()).min())
        if g <= slack:
            return float(t)
        t += max(g / u, dt_min)
    return np.inf


def predict_encounters(fv: FragmentView):
    """Pairs (a < b) of fragments whose enclosing spheres, on straight lines
    X(t) = X + V t, come within R_a + R_b at some t >= 0.

    Returns ``(a, b, t)`` arrays: t is the first such time (0 when the spheres overlap now
    and the pair does not recede, i.e. (X_b - X_a)·(V_b - V_a) <= 0). A pair whose spheres
    overlap but recede is not an encounter (it separates). Callers split the pairs into
    those meeting within their horizon and the late ones by ``t``.
    """
    n = fv.n
    if n < 2:
        e = np.zeros(0, dtype=np.int64)
        return e, e, np.zeros(0)
    a, b = np.triu_indices(n, 1)
    dx = fv.X[b] - fv.X[a]
    dv = fv.V[b] - fv.V[a]
    s = (dx * dv).sum(axis=1)
    rs = fv.R[a] + fv.R[b]
    d2 = (dx * dx).sum(axis=1)
    v2 = (dv * dv).sum(axis=1)
    overlap = d2 <= rs * rs
    # |dx + dv t|^2 = rs^2: v2 t^2 + 2 s t + d2 - rs^2 = 0, first root for approaching pairs
    disc = s * s - v2 * (d2 - rs * rs)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(v2 > 0, (-s - np.sqrt(np.maximum(disc, 0.0))) / v2, np.inf)
    meet = (s < 0) & (disc >= 0)
    t = np.where(overlap, 0.0, t)
    hit = np.where(overlap, s <= 0, meet)
    return a[hit], b[hit], t[hit]


def predict_reach(X, V, R, U, horizon: float):
    """Pairs (a < b) of fragments that can *reach* each other within ``horizon``: each
    fragment's material is taken to stay inside a sphere about X + V t whose radius grows
    from R at its internal speed U (the fastest monomer relative to the centre of mass), so
    that a break-up, a spin-off or a change of course of the pieces is covered (a piece's
    centre-of-mass velocity is a mass average of its monomers' velocities, so it differs
    from V by at most U). Returns ``(a, b, t)``: the first time t in [0, horizon] at which
    |dX + dV t| <= R_a + R_b + (U_a + U_b) t.
    """
    X, V = np.reshape(X, (-1, 3)), np.reshape(V, (-1, 3))
    R, U = np.asarray(R, dtype=float), np.asarray(U, dtype=float)
    n = len(R)
    if n < 2:
        e = np.zeros(0, dtype=np.int64)
        return e, e, np.zeros(0)
    a, b = np.triu_indices(n, 1)
    d, w = X[b] - X[a], V[b] - V[a]
    rs, us = R[a] + R[b], U[a] + U[b]
    # f(t) = |d + w t|^2 - (rs + us t)^2 = A t^2 + 2 B t + C <= 0 for some t in [0, horizon]
    A = (w * w).sum(1) - us * us
    B = (d * w).sum(1) - rs * us
    C = (d * d).sum(1) - rs * rs
    h = float(horizon)
    t = np.full(len(a), np.inf)
    t[C <= 0] = 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = B * B - A * C
        sq = np.sqrt(np.maximum(disc, 0.0))
        # the smallest root in (0, h]: for A > 0 the first of the two roots (the approach);
        # for A < 0 (the spheres grow faster than they separate) the positive root; A = 0
        # the linear case
        r1 = np.where(A > 0, (-B - sq) / A, np.where(A < 0, (-B + sq) / A, -C / (2 * B)))
        r2 = np.where(A < 0, (-B - sq) / A, np.inf)
    for r in (r1, r2):
        ok = (C > 0) & (disc >= 0) & (r > 0) & (r <= h) & np.isfinite(r)
        t = np.where(ok, np.minimum(t, r), t)
    hit = np.isfinite(t)
    return a[hit], b[hit], t[hit]


def big_partition_change(prev_labels, labels, prev_sizes, sizes, q: int):
    """Compare two partitions of the same atoms (labels per atom, in the same atom order).

    Only atoms in fragments of at least ``q`` monomers in *both* snapshots enter the
    comparison: the partition restricted to them changed if two such atoms were together in
    one and apart in the other (a merger or a split of big fragments). Atoms that are in a
    big fragment in one snapshot and a small one in the other are counted as ``exchanged``
    (monomers accreted by, or eroded from, big fragments).

    Returns ``(changed, exchanged)``.
    """
    prev_labels, labels = np.asarray(prev_labels), np.asarray(labels)
    if prev_labels.shape != labels.shape:
        raise ValueError("big_partition_change: the snapshots have different atoms "
                         f"({prev_labels.size} and {labels.size})")
    big0 = np.asarray(prev_sizes)[prev_labels] >= q
    big1 = np.asarray(sizes)[labels] >= q
    both = big0 & big1
    exchanged = int(np.count_nonzero(big0 != big1))
    if not np.any(both):
        return False, exchanged
    # the map old label -> new label must be a bijection on the common atoms
    pairs = np.unique(np.stack([prev_labels[both], labels[both]], 1), axis=0)
    changed = (np.unique(pairs[:, 0]).size != len(pairs)
               or np.unique(pairs[:, 1]).size != len(pairs))
    return bool(changed), exchanged


def member_digest(member_ids, member_pairs=None) -> str:
    """Digest of a fragment's member ids (and, if given, its sorted contact pairs)."""
    h = hashlib.sha1(np.ascontiguousarray(np.sort(np.asarray(member_ids, dtype=np.int64)))
                     .tobytes())
    if member_pairs is not None:
        p = np.sort(np.asarray(member_pairs, dtype=np.int64).reshape(-1, 2), axis=1)
        p = p[np.lexsort((p[:, 1], p[:, 0]))] if len(p) else p
        h.update(np.ascontiguousarray(p).tobytes())
    return h.hexdigest()


def approach_speed(x, v, r, pairs_index, within_time: float, near: float | None = None) -> float:
    """Fastest relative speed |v_i - v_j| of two monomers not in contact that can touch
    within ``within_time``.

    Candidates are the pairs with a surface gap below u_max · within_time (u_max: twice the
    largest speed about the mean velocity, a bound on every relative speed); pairs in contact
    now (``pairs_index``: rows of atom *indices*) are left out. A candidate counts if its
    straight paths bring the surfaces together within ``within_time``, or if its gap is below
    ``near`` (default: the smaller radius; neighbours in a fragment whose paths are not
    straight). Returns 0 when no pair can touch.
    """
    x, v, r = (np.asarray(a, dtype=float) for a in (x, v, r))
    if len(x) < 2:
        return 0.0
    near = float(r.min()) if near is None else float(near)
    u = np.linalg.norm(v - v.mean(axis=0), axis=1)
    reach = 2.0 * float(u.max()) * within_time
    tree = cKDTree(x)
    cand = tree.query_pairs(2.0 * float(r.max()) + max(reach, near), output_type="ndarray")
    if len(cand) == 0:
        return 0.0
    i, j = cand[:, 0], cand[:, 1]
    if len(pairs_index):
        pi = np.sort(np.asarray(pairs_index, dtype=np.int64).reshape(-1, 2), axis=1)
        n = len(x)
        free = ~np.isin(i * n + j, pi[:, 0] * n + pi[:, 1])
        i, j = i[free], j[free]
    dx, dv = x[j] - x[i], v[j] - v[i]
    rs = r[i] + r[j]
    d2, v2, s = (dx * dx).sum(1), (dv * dv).sum(1), (dx * dv).sum(1)
    gap = np.sqrt(d2) - rs
    disc = s * s - v2 * (d2 - rs * rs)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where((s < 0) & (disc >= 0) & (v2 > 0),
                     (-s - np.sqrt(np.maximum(disc, 0.0))) / v2, np.inf)
    keep = (gap <= near) | (t <= within_time)
    if not np.any(keep):
        return 0.0
    return float(np.sqrt(v2[keep].max()))


#: look-ahead of the rigid test for two big fragments whose spheres overlap while their centres
#: recede: until the spheres separate, at most this many horizons
ENTANGLED_HORIZONS = 10.0


@dataclass
class EncounterReport:
    """What the predicted encounters of a snapshot mean for the stop and the removal."""

    big_meet: bool            # two fragments of >= q monomers meet within the horizon
    pending_accretion: int    # monomers in small fragments meeting something within it
    busy: np.ndarray          # per fragment in the run: an encounter within the horizon, or
                              # (with ``reach``) a fragment that can reach it within it
    late: dict                # encounters after the horizon (counted apart, flagged)
    removed_encounters: int   # within the horizon with a removed fragment (not simulated)
    held_small: list          # (a, b) pairs of small fragments making a big one that the
                              # spheres and the speed bound predict within the horizon


def assess_encounters(fv: FragmentView, horizon: float, q: int, ghosts=None,
                      reach: bool = False, receding: bool = True,
                      overdue=None) -> EncounterReport:
    """Classify the predicted encounters of the fragments of ``fv`` (and of removed
    fragments ``ghosts`` = (X, V, R, sizes[, U]) moved to the same time, which meet nothing
    among themselves) by the horizon and the size threshold ``q``.

    With ``reach``, ``busy`` (what keeps a fragment in the run) also marks every fragment
    that another fragment in the run or a removed one can reach within the horizon with
    growing spheres (:func:`predict_reach`, internal speeds ``fv.U`` and the ghosts' U; a
    fragment that can reach another in the run has its speed bound raised to cover the
    other's velocities, |V_h - V_g| + U_h, since their collision can send pieces off so).

    ``big_meet`` (what holds up the stop) is an encounter within the horizon of two big
    fragments, or of two small ones whose sizes add up to at least q. Two big fragments whose
    spheres overlap while their centres recede are followed by rigid motion until the spheres
    separate (at most ENTANGLED_HORIZONS horizons). Two small ones that would make a big one
    and that the spheres and the speed bound put within the horizon are listed in
    ``held_small``; where ``overdue(a, b)`` says that prediction has held for longer than a
    horizon (the runner's record of the pair), their rigid motion over the horizon decides
    (docs/campaigns.md, "Stop"). ``receding = False``
    leaves out the (costly) rigid-motion test of overlapping spheres whose centres recede:
    for checks at which the stop cannot happen anyway (the runner passes whether the quiet
    conditions hold), so that the decisions are the same."""
    if not (horizon > 0):
        raise ValueError(f"assess_encounters: horizon = {horizon!r} must be > 0")
    n = fv.n
    gx, gv, gr, gs = ghosts[:4] if ghosts is not None else (
        np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64))
    sizes = np.concatenate([fv.sizes, np.asarray(gs, dtype=np.int64)])
    ext = FragmentView(fv.labels, sizes, np.concatenate([fv.M, np.ones(len(gs))]),
                       np.vstack([fv.X, np.reshape(gx, (-1, 3))]),
                       np.vstack([fv.V, np.reshape(gv, (-1, 3))]),
                       np.concatenate([fv.R, np.asarray(gr, dtype=float)]))
    a, b, t = predict_encounters(ext)
    real = a < n  # a < b: at least one of them is in the run
    a, b, t = a[real], b[real], t[real]
    ghost = b >= n
    held_small = []
    if fv.x is not None:  # two fragments in the run: monomer-level bound (rigid, spinning)
        for k in np.flatnonzero(~ghost & (t <= horizon)):
            t[k] = max(t[k], earliest_contact_bound(fv, a[k], b[k]))
        # two small fragments that would make a big one, predicted within the horizon: once
        # that prediction has held for longer than a horizon without their meeting
        # (``overdue(a, b)``), their rigid motion decides
        pair_small = ~ghost & (sizes[a] < q) & (sizes[b] < q) & (sizes[a] + sizes[b] >= q)
        for k in np.flatnonzero(pair_small & (t <= horizon)):
            held_small.append((int(a[k]), int(b[k])))
            if receding and overdue is not None and overdue(int(a[k]), int(b[k])):
                t[k] = max(t[k], rigid_encounter_time(fv, a[k], b[k], horizon))
        # spheres that overlap while their centres recede: a spinning fragment's monomers
        # can still swing into the other's, so these pairs are encounters when their rigid
        # motion brings two monomers together within the horizon (not "separating")
        if n > 1 and receding:
            ia, ib = np.triu_indices(n, 1)
            dx, dv = fv.X[ib] - fv.X[ia], fv.V[ib] - fv.V[ia]
            rs = fv.R[ia] + fv.R[ib]
            d2, s_ = (dx * dx).sum(1), (dx * dv).sum(1)
            rec = (d2 <= rs * rs) & (s_ > 0)
            ra, rb = ia[rec], ib[rec]
            d2, s_, rs, v2 = d2[rec], s_[rec], rs[rec], (dv * dv).sum(1)[rec]
            # two big fragments stay entangled while their spheres overlap: their rigid motion
            # is followed until the spheres separate (at most ENTANGLED_HORIZONS horizons),
            # and a touch in that time counts as within the horizon (a slowly receding,
            # spinning pair can swing together later than a crossing time of the impact)
            t_sep = (-s_ + np.sqrt(np.maximum(s_ * s_ - v2 * (d2 - rs * rs), 0.0))) / v2
            bigpair = (sizes[ra] >= q) & (sizes[rb] >= q)
            look = np.where(bigpair, np.clip(t_sep, horizon, ENTANGLED_HORIZONS * horizon),
                            horizon)
            rt = np.array([earliest_contact_bound(fv, i, j) for i, j in zip(ra, rb)])
            for k in np.flatnonzero(rt <= look):
                rt[k] = max(rt[k], rigid_encounter_time(fv, ra[k], rb[k], look[k]))
            # rigid motion that brings no monomers together within the look-ahead: no
            # encounter (beyond it the pair separates or is not predicted)
            meets = np.isfinite(rt) & (rt <= look)
            ra, rb, rt = ra[meets], rb[meets], np.minimum(rt[meets], horizon)
            a, b = np.concatenate([a, ra]), np.concatenate([b, rb])
            t = np.concatenate([t, rt])
            ghost = np.concatenate([ghost, np.zeros(len(ra), dtype=bool)])
    within = t <= horizon
    sim = within & ~ghost
    busy = np.zeros(n, dtype=bool)
    busy[a[within]] = True
    busy[b[within & ~ghost]] = True
    touched = np.unique(np.concatenate([a[sim], b[sim]]))
    pending = int(sizes[touched][sizes[touched] < q].sum())
    # two big fragments meeting, or two small ones that together make a big one (a change
    # of the number of fragments of >= q monomers)
    big_meet = bool(np.any(sim & (((sizes[a] >= q) & (sizes[b] >= q)) |
                                  ((sizes[a] < q) & (sizes[b] < q) & (sizes[a] + sizes[b] >= q)))))
    late = ~within & ~ghost
    lf = np.unique(np.concatenate([a[late], b[late]]))
    late_info = {"pairs": int(np.count_nonzero(late)),
                 "big_pairs": int(np.count_nonzero(late & (sizes[a] >= q) & (sizes[b] >= q))),
                 "monomers_small": int(sizes[lf][sizes[lf] < q].sum()),
                 # (a pair whose rigid motion was followed to the horizon only has no time)
                 "first_time_s": (float(t[late & np.isfinite(t)].min())
                                  if np.any(late & np.isfinite(t)) else None)}
    if reach:
        gu = np.asarray(ghosts[4], dtype=float) if ghosts is not None and len(ghosts) > 4 \
            else np.zeros(len(gs))
        U = np.concatenate([fv.U if fv.U is not None else np.zeros(n), gu])
        # fragments in the run that can reach each other may collide and leave with any
        # velocity their monomers have between them: each one's bound grows to cover the
        # velocities of those it can reach (one level of such collisions)
        ra, rb, _ = predict_reach(ext.X, ext.V, ext.R, U, horizon)
        both = (ra < n) & (rb < n)
        ia, ib = ra[both], rb[both]
        dvel = np.linalg.norm(ext.V[ib] - ext.V[ia], axis=1)
        Ueff = U.copy()
        np.maximum.at(Ueff, ia, dvel + U[ib])
        np.maximum.at(Ueff, ib, dvel + U[ia])
        ra, rb, _ = predict_reach(ext.X, ext.V, ext.R, Ueff, horizon)
        keep = ra < n
        busy[ra[keep]] = True
        busy[rb[keep & (rb < n)]] = True
    return EncounterReport(big_meet, pending, busy, late_info,
                           int(np.count_nonzero(within & ghost)), held_small)
