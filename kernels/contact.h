// One contact, evaluated: geometry, order of evaluation, and what is stored per contact.
//
// Host-independent (no LAMMPS/LIGGGHTS types). The host styles loop over pairs, find the
// per-contact record in their contact store and call evaluate_pair() / evaluate_wall();
// every formula lives in jkr.h (normal) and friction.h (tangential).
#pragma once

#include "friction.h"
#include "jkr.h"

#include <cmath>

namespace dustagg {

// The per-contact record: one flat block of doubles per contact, kept by the host's contact
// store across neighbor rebuilds, migration and restarts. Grain-grain records are written in
// the canonical orientation of the pair (i = lower atom ID, j = higher): the same bytes sit
// on both atoms (kernels/contact_store.h: one of them updated in a step, the other brought up
// to date before it is read), so a contact seen from the other atom swaps roles, never
// negates pointers.
struct Record {
  enum : int {
    NI = 0,    // contact pointer of i (3), unit vector in the lab frame, rotated with omega_i
    NJ = 3,    // contact pointer of j (3) (for a wall: the contact point's anchor on the wall)
    PHI = 6,   // twisting angle
    DELTA = 7, // overlap at the last evaluation (output only)
    A = 8,     // contact radius at the last evaluation (output only)
    FN = 9,    // normal force at the last evaluation (output only)
    U = 10,    // elastic energy of the normal contact at the last evaluation
    UT = 11,   // elastic energies of the rolling, sliding, twisting springs (3), last evaluation
    SIZE = 14
  };
};

// Dissipation channels and elastic energies, in the order every host reports them.
struct Energy {
  enum : int {
    // elastic (stored) energies
    NORMAL = 0,
    ROLL,
    SLIDE,
    TWIST,
    // dissipated energies (cumulative)
    D_BREAK, // hysteresis of forming and breaking contacts
    D_ASPERITY,
    D_DAMPING,
    D_ROLL,
    D_SLIDE,
    D_TWIST,
    COUNT
  };
  static constexpr int FIRST_DISSIPATED = D_BREAK;
};

// friction.h works on the same record and reports its energies in the order of Energy.
static_assert(int(Record::NI) == int(friction::NI) && int(Record::NJ) == int(friction::NJ) &&
                  int(Record::PHI) == int(friction::PHI) && int(Record::UT) == int(friction::UT),
              "friction.h and Record disagree on the contact-pointer offsets");
static_assert(Energy::ROLL + friction::SLIDE == Energy::SLIDE &&
                  Energy::ROLL + friction::TWIST == Energy::TWIST &&
                  Energy::D_ROLL + friction::SLIDE == Energy::D_SLIDE &&
                  Energy::D_ROLL + friction::TWIST == Energy::D_TWIST,
              "friction.h channels must map onto Energy::ROLL.. and Energy::D_ROLL..");

// Global options of the normal model.
struct NormalOptions {
  double yh = 0.0;          // asperity parameter Y*h (energy/area); 0 = no asperity loss
  double damping_scale = 1; // multiple of the default damping coefficient; 0 = off
  // size-dependent asperity loss (option `asperity_size q a_ref`, docs/contact-model.md
  // section 2): a contact of equilibrium contact radius a0 has Y*h (a0/a_ref)^q; q = 0: off
  double size_q = 0.0;
  double size_a_ref = 0.0; // length; > 0 when size_q != 0
};

// The asperity parameter of a contact with scales s: Y*h, or Y*h (a0/a_ref)^q with the size
// law (a0: the JKR equilibrium contact radius of the contact, jkr::Scales::a0).
inline double asperity_yh(const NormalOptions &opt, const jkr::Scales &s)
{
  if (opt.size_q == 0.0 || opt.yh <= 0.0) return opt.yh;
  return opt.yh * std::pow(s.a0 / opt.size_a_ref, opt.size_q);
}

// The grains of one pair, canonical orientation (i = lower ID).
struct Grains {
  double dx[3];        // x_i - x_j
  const double *vi, *vj;
  const double *wi, *wj; // angular velocities (may be null when friction is off)
  double ri, rj;
  double mi, mj;
};

enum class Status { APART, CREATED, IN_CONTACT, BROKEN };

struct Result {
  Status status;
  double f[3];   // force on i; j gets -f
  double ti[3];  // torque on i
  double tj[3];  // torque on j
  double dvi[3]; // wall contacts: velocity change of i at creation or break
  double nc[3];  // unit normal (x_i - x_j)/d, pairs
  double d;      // centre distance d = |x_i - x_j|, pairs (with nc: reused by
                 // evaluate_pair_friction() and, at a break, by the pair loop)
  // pairs: normal relative velocity (< 0) of a contact created while approaching, whose
  // creation impulse the host resolves after its loop (kernels/pair_loop.h, ContactKicks)
  double approach;
  double fn;              // scalar normal force (JKR + damping), > 0 repulsive
  double e[Energy::COUNT]; // elastic energies now; dissipated energies of this step

  Result() { clear(); } // everything zero
  // The pair loop's: only what evaluate_normal() may leave unwritten and the loop reads is
  // zero (status, approach, the energies); f, nc, d and fn are written by every evaluation
  // that returns a contact, ti and tj are zeroed by the loop where friction adds to them.
  struct ForPairLoop {};
  explicit Result(ForPairLoop) : status(Status::APART), approach(0.0)
  {
    for (double &x : e) x = 0.0;
  }
  void clear()
  {
    status = Status::APART;
    for (int k = 0; k < 3; ++k) f[k] = ti[k] = tj[k] = dvi[k] = nc[k] = 0.0;
    d = approach = fn = 0.0;
    for (double &x : e) x = 0.0;
  }
};

inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// A contact that ends (broken, or found gone by a host's sweep) takes the elastic energy it
// held at its last evaluation out of `pe`: the normal part into D_BREAK, the springs' into
// D_ROLL, D_SLIDE, D_TWIST. `share` is the host's share of the contact (1/2 for each atom's
// copy in a sweep). Adds to e[].
inline void book_break(const double *rec, double share, double *e)
{
  e[Energy::D_BREAK] += share * rec[Record::U];
  for (int c = 0; c < 3; ++c) e[Energy::D_ROLL + c] += share * rec[Record::UT + c];
}

// The normal impulse that creates a contact (section 2 of docs/contact-model.md and the
// "creation instant" there). The surfaces touched at delta = 0 with normal relative velocity
// v_n (< 0: approaching; the half-step velocity the host's force evaluation sees) of two bodies
// of reduced mass mu (a grain on a wall: its mass); the contact is found at overlap delta >= 0,
// where its energy is u = U(delta) (zero at touching) and its normal force fn (> 0 repulsive).
//  (1) asperity flattening at touching: E_asp(E_imp), E_imp = mu v_n^2/2, capped at E_imp;
//  (2) the work -u of the contact force between touching and delta, which the step skipped;
//  (3) the half kick fn dt/2 / mu that the velocity-Verlet host adds after this evaluation.
// The impulse sets v_n such that, after (3), the normal kinetic energy at the step is
// E_imp - E_asp - u: the energy of the continuous motion at this overlap, whatever the phase
// of the step at which the surfaces touched (the integrator's otherwise phase-dependent first-
// order error at creation is gone; the budget closes at the creation step). `half_dt` = dt/2;
// `c_half` = c dt/2 / mu when the host's fn is evaluated with the kicked v_n (damping c: the
// wall), 0 when fn is given (pairs, evaluated before the kick).
// Returns E_asp and sets dvn, the change of v_n (the centre-of-mass and tangential motion keep
// theirs), and `heat`: 0, or the (negative) deficit E_imp - E_asp - u when even that is not
// there (a creation found far inside the repulsive branch: the normal motion stops).
// Not approaching: no impulse, heat = -u (the energy below formation, as a break channel).
inline double creation_impulse(const jkr::Material &mat, const jkr::Scales &s, double yh,
                               double mu, double vn, double u, double fn, double half_dt,
                               double c_half, double &dvn, double &heat)
{
  dvn = 0.0;
  heat = 0.0;
  if (!(vn < 0.0)) {
    heat = -u;
    return 0.0;
  }
  const double eimp = 0.5 * mu * vn * vn;
  const double eloss = yh > 0.0 ? jkr::asperity_loss(mat, s, yh, eimp) : 0.0;
  double ek = eimp - eloss - u;
  if (ek < 0.0) {
    heat = ek;
    ek = 0.0;
  }
  const double w = -std::sqrt(2.0 * ek / mu); // normal velocity at the step, after (3)
  dvn = (w - fn / mu * half_dt) / (1.0 - c_half) - vn;
  return eloss;
}

// The normal impulse at the break of a contact (the counterpart of creation_impulse). A
// contact is found broken (delta < -deltac) at the first force evaluation after its surfaces
// passed -deltac; velocity Verlet had given the velocities half a step of its last force f_prev
// (> 0 repulsive) after that evaluation, at overlap delta_prev with energy u_prev, and the
// contact released its u_break = U(-deltac) as the hysteresis loss somewhere inside the step.
// v_n (> 0: separating) is the half-step normal relative velocity the host now sees. The
// impulse sets v_n such that the normal kinetic energy is that at the last step, (v_n -
// f_prev dt/2 / mu)^2 mu/2, plus the work u_prev - u_break the contact did from delta_prev to
// -deltac: the energy of the continuous motion, whatever the phase of the step at which the
// contact broke. Returns the break heat to book (u_break, plus the negative deficit when the
// kinetic energy is not there, a contact stretched by other forces: the normal motion stops)
// and sets dvn, the change of v_n (centre-of-mass and tangential motion keep theirs).
inline double break_impulse(double mu, double vn, double u_prev, double f_prev,
                            double u_break, double half_dt, double &dvn)
{
  const double vp = vn - f_prev / mu * half_dt; // normal velocity at the last step
  double ek = 0.5 * mu * vp * vp + u_prev - u_break, heat = u_break;
  if (ek < 0.0) {
    heat += ek;
    ek = 0.0;
  }
  const double w = std::copysign(std::sqrt(2.0 * ek / mu), vp);
  dvn = w - vn;
  return heat;
}

// The damping coefficient jkr::damping_coefficient(s, m_i m_j/(m_i + m_j), scale) of the last
// pair a loop evaluated, reused while the next pair has the same masses, scales and scale (like
// grains: nearly every pair; the same value, without its two divisions and square root).
struct DampingMemo {
  double kn = -1.0, mi = -1.0, mj = -1.0, scale = -1.0, c = 0.0;
  DUSTAGG_ALWAYS_INLINE double get(const jkr::Scales &s, double m_i, double m_j, double sc)
  {
    if (m_i != mi || m_j != mj || s.kn != kn || sc != scale) {
      kn = s.kn;
      mi = m_i;
      mj = m_j;
      scale = sc;
      c = jkr::damping_coefficient(s, m_i * m_j / (m_i + m_j), sc);
    }
    return c;
  }
};

// Normal JKR contact of two grains. `s` are the scales of R = r_i r_j/(r_i + r_j) (hosts cache
// them for monodisperse types). `rec` is the record of an existing contact or, when `exists`
// is false, scratch space that becomes the record if the contact forms.
// Returns the status; the host creates/deletes its record accordingly.
// `initial`: the host is setting a run up (no time passes): a contact created now is part of
// the initial state (read_data, create_atoms, displace_atoms), not an event of the dynamics, so
// it books no snap-in or asperity energy and gets no kick; its U is elastic energy from the
// start. (Contacts restored by read_restart already exist.)
// `memo`: a loop's DampingMemo (or none: computed for this pair).
DUSTAGG_ALWAYS_INLINE Status evaluate_normal(const jkr::Material &mat, const jkr::Scales &s,
                              const NormalOptions &opt, const Grains &g, bool exists, double *rec,
                              Result &res, bool initial = false, DampingMemo *memo = nullptr)
{
  const double rsq = dot3(g.dx, g.dx);
  const double rsum = g.ri + g.rj;
  if (!exists && rsq > rsum * rsum) return res.status = Status::APART;
  const double d = std::sqrt(rsq);
  const double delta = rsum - d;
  const double inv = 1.0 / d;
  const double nc[3] = {g.dx[0] * inv, g.dx[1] * inv, g.dx[2] * inv};
  for (int k = 0; k < 3; ++k) res.nc[k] = nc[k];
  res.d = d;
  if (exists && jkr::breaks(s, delta)) { // res.nc, res.d set: the host's break impulse
    book_break(rec, 1.0, res.e);
    return res.status = Status::BROKEN;
  }
  const double dv[3] = {g.vi[0] - g.vj[0], g.vi[1] - g.vj[1], g.vi[2] - g.vj[2]};
  const double vn = dot3(dv, nc); // > 0: separating
  const double r = jkr::reduced_root(s, delta); // sqrt(a/a0), kernels/jkr.h RootTable
  const double a = s.a0 * r * r;
  const double u = jkr::energy_s(s, r);
  if (!exists) {
    res.status = Status::CREATED;
    for (int k = 0; k < 3; ++k) {
      rec[Record::NI + k] = -nc[k];
      rec[Record::NJ + k] = nc[k];
    }
    rec[Record::PHI] = 0.0;
    rec[Record::UT] = rec[Record::UT + 1] = rec[Record::UT + 2] = 0.0;
    // approaching: the creation impulse (creation_impulse) is the host's to resolve after its
    // loop, with the velocities the step's earlier creations leave (pair_loop.h); otherwise
    // the energy below formation is booked as heat
    if (!initial) {
      if (vn < 0.0)
        res.approach = vn;
      else
        res.e[Energy::D_BREAK] = -u;
    }
  } else {
    res.status = Status::IN_CONTACT;
  }
  const double fjkr = jkr::force_s(s, r);
  DampingMemo here; // without a loop's memo: computed for this pair
  const double c = opt.damping_scale > 0.0 ? (memo ? *memo : here).get(s, g.mi, g.mj, opt.damping_scale) : 0.0;
  const double fdamp = -c * vn;
  res.fn = fjkr + fdamp;
  for (int k = 0; k < 3; ++k) res.f[k] = res.fn * nc[k];
  res.e[Energy::NORMAL] = u;
  res.e[Energy::D_DAMPING] = c * vn * vn; // power; the host multiplies by dt
  rec[Record::DELTA] = delta;
  rec[Record::A] = a;
  rec[Record::FN] = res.fn;
  rec[Record::U] = u;
  return res.status;
}

// Normal JKR contact of a grain with a flat wall (R = r_i, m_mu = m_i). `h` is the distance
// of the grain centre from the wall plane, `nw` the unit normal pointing from the wall to the
// grain, `vrel` the grain velocity relative to the wall.
inline Status evaluate_wall_normal(const jkr::Material &mat, const NormalOptions &opt, double h,
                                   const double *nw, const double *vrel, double ri, double mi,
                                   bool exists, double *rec, Result &res,
                                   bool initial = false, double dt = 0.0)
{
  const double delta = ri - h;
  if (!exists && delta < 0.0) return res.status = Status::APART;
  const jkr::Scales s = jkr::scales(mat, ri);
  double vn = dot3(vrel, nw);
  if (exists && jkr::breaks(s, delta)) {
    book_break(rec, 1.0, res.e);
    if (!initial) { // the break impulse, applied at once by the host (res.dvi)
      double dvn;
      res.e[Energy::D_BREAK] = break_impulse(mi, vn, rec[Record::U], rec[Record::FN],
                                             jkr::energy_at_break(s), 0.5 * dt, dvn);
      for (int k = 0; k < 3; ++k) res.dvi[k] = dvn * nw[k];
    }
    return res.status = Status::BROKEN;
  }
  const double r = jkr::reduced_root(s, delta);
  const double a = s.a0 * r * r;
  const double u = jkr::energy_s(s, r);
  if (!exists) {
    res.status = Status::CREATED;
    for (int k = 0; k < 3; ++k) {
      rec[Record::NI + k] = -nw[k];
      rec[Record::NJ + k] = 0.0;
    }
    rec[Record::PHI] = 0.0;
    rec[Record::UT] = rec[Record::UT + 1] = rec[Record::UT + 2] = 0.0;
  }
  const double c = opt.damping_scale > 0.0 ? jkr::damping_coefficient(s, mi, opt.damping_scale) : 0.0;
  const double fjkr = jkr::force_s(s, r);
  if (!exists) {
    if (!initial) { // a grain meets one wall once: its kick is applied at once by the host
      double dvn;
      const double hdt = 0.5 * dt;
      res.e[Energy::D_ASPERITY] =
          creation_impulse(mat, s, asperity_yh(opt, s), mi, vn, u, fjkr, hdt, c * hdt / mi, dvn,
                           res.e[Energy::D_BREAK]);
      for (int k = 0; k < 3; ++k) res.dvi[k] = dvn * nw[k];
      vn += dvn;
    }
  } else {
    res.status = Status::IN_CONTACT;
  }
  res.fn = fjkr - c * vn;
  for (int k = 0; k < 3; ++k) res.f[k] = res.fn * nw[k];
  res.e[Energy::NORMAL] = u;
  res.e[Energy::D_DAMPING] = c * vn * vn;
  rec[Record::DELTA] = delta;
  rec[Record::A] = a;
  rec[Record::FN] = res.fn;
  rec[Record::U] = u;
  return res.status;
}

// ---- tangential degrees of freedom (friction.h), after the normal evaluation -------------
//
// Order per contact and step: evaluate_normal() (or _wall_normal()) first, then this, with the
// status it returned, the same record and (pairs) the same Result, whose n_c and d it reuses:
//   CREATED     friction::init_*(): pointers at rest, no rotation in the creation step, no force
//   IN_CONTACT  rotate the pointers by one step (only when `stepping`: never in a host's setup,
//               which re-evaluates a step that is already advanced), then friction::evaluate_*()
//   BROKEN      nothing: book_break() already moved the springs' energy of the last
//               evaluation (Record::UT) into D_ROLL, D_SLIDE, D_TWIST
// The forces and torques are added to res.f / res.ti / res.tj (canonical orientation), the
// elastic energies to res.e[ROLL..TWIST] and this step's inelastic losses to res.e[D_ROLL..].

DUSTAGG_ALWAYS_INLINE void add_friction(const friction::Result &fr, double *rec, Result &res)
{
  for (int k = 0; k < 3; ++k) {
    res.f[k] += fr.f[k];
    res.ti[k] += fr.ti[k];
    res.tj[k] += fr.tj[k];
  }
  for (int c = 0; c < friction::NCHANNEL; ++c) {
    res.e[Energy::ROLL + c] = fr.u[c];
    res.e[Energy::D_ROLL + c] += fr.dissipated[c]; // rec[UT] written by evaluate_wall
  }
}

// Grain-grain contact. g: the grains in canonical orientation (g.wi, g.wj required); dt: the
// time step; p built for R = r_i r_j/(r_i + r_j) of this pair.
// mi, mj: the grains' rotation matrices of this step (friction::rotation_matrix), or null.
// Returns the friction::Event bits of this step's inelastic events (0: res.e[D_ROLL..] are 0).
DUSTAGG_ALWAYS_INLINE int evaluate_pair_friction(const friction::Params &p, Status status,
                                                  bool stepping, double dt, const Grains &g,
                                                  double *rec, Result &res,
                                                  const double *mi = nullptr,
                                                  const double *mj = nullptr)
{
  if (status == Status::APART) return 0;
  if (status == Status::BROKEN) return 0; // its springs' energy was booked by book_break()
  // n_c and d as evaluate_normal() computed them (the same operations: bit-identical)
  const double *nc = res.nc;
  if (status == Status::CREATED) {
    friction::init_pair(rec, nc);
    return 0;
  }
  if (stepping) friction::rotate_pair(p, rec, nc, g.wi, g.wj, dt, mi, mj);
  // straight onto the normal result (res.ti, res.tj, the losses are 0 until here)
  double *u = res.e + Energy::ROLL;
  const int events = friction::pair_step(p, rec, nc, res.d, g.ri, g.rj, rec[Record::A], res.f,
                                         res.ti, res.tj, u, res.e + Energy::D_ROLL);
  return events; // pair_step() wrote u into rec[Record::UT]
}

// Grain-wall contact. xw: grain centre in the wall's frame (lab position minus the wall's
// moving reference point), nw: unit normal from the wall to the grain, wi: angular velocity;
// p built with R = r_i and the grain/wall material.
inline void evaluate_wall_friction(const friction::Params &p, Status status, bool stepping,
                                   double dt, const double *xw, const double *nw,
                                   const double *wi, double ri, double *rec, Result &res)
{
  if (status == Status::APART) return;
  if (status == Status::CREATED) {
    friction::init_wall(rec, xw, nw, ri);
    return;
  }
  if (status == Status::BROKEN) return; // its springs' energy was booked by book_break()
  if (stepping) friction::rotate_wall(p, rec, nw, wi, dt);
  friction::Result fr;
  friction::evaluate_wall(p, rec, xw, nw, ri, rec[Record::A], fr);
  add_friction(fr, rec, res);
}

} // namespace dustagg
