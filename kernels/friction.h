// Tangential degrees of freedom of a contact: sliding, rolling and twisting with the contact
// pointers of Wada et al. (2007, ApJ 661, 320), Dominik & Tielens (1995, 1996, 1997).
//
// Host-independent physics kernel (no LAMMPS or LIGGGHTS types): stateless inline functions
// on plain structs and the per-contact record (a flat block of doubles), any consistent unit
// system. Equations: docs/friction.md and docs/contact-model.md section 4 ("doc 4" below).
//
// Per-contact record (the same offsets as dustagg::Record in contact.h):
//   rec[NI..NI+2]  contact pointer n_i of grain i, unit vector in the lab frame
//   rec[NJ..NJ+2]  pair: contact pointer n_j of grain j, unit vector in the lab frame
//                  wall: anchor A of the contact point, a position in the wall's frame
//   rec[PHI]       twisting angle phi
//   rec[UT..UT+2]  the springs' elastic energies at the last evaluation (written by it)
// Grain-grain records are in canonical orientation (i = lower atom ID). A host that sees the
// contact from the other atom swaps the roles of i and j (n_i <-> n_j, n_c -> -n_c); it never
// negates a pointer. phi = int (w_i - w_j).n_c dt is invariant under that swap.
//
// Calling sequence per contact and step (see also the comment of evaluate_pair()):
//   on creation:   init_pair() / init_wall()           (no rotation in the creation step)
//   every step:    rotate_pair() / rotate_wall()       once per time step, never in setup()
//                  evaluate_pair() / evaluate_wall()   forces, torques, inelastic update
//   on breaking:   nothing here: each evaluation leaves the springs' energy in the record
//                  (rec[UT..UT+2] = Record::UT, contact.h; the next inelastic event's loss
//                  needs it too, event_loss()), and book_break() (contact.h) moves it into
//                  the dissipation channels however the end of the contact is found
#pragma once

#include "jkr.h"
#include "material.h"

#include <cmath>
#include <string>


namespace dustagg {
namespace friction {

static constexpr double PI = jkr::PI;

// An inelastic event is triggered when |disp|^2 > crit^2 (1 + TRIGGER_TOL). The update sets
// |disp| = crit to round-off, but zeta and xi are differences of vectors of length r ~ 1e3
// zeta_crit, so they carry a relative round-off of ~1e-13: without the tolerance a contact
// held at its plateau would register (zero-energy) events from round-off alone. The elastic
// energy the tolerance leaves in a spring is at most 1e-10 of 1/2 k crit^2 and is not lost.
static constexpr double TRIGGER_TOL = 1e-10;

// Offsets in the per-contact record (must equal dustagg::Record::NI, NJ, PHI, UT of
// contact.h). rec[UT + channel] holds the springs' energies of the previous evaluation (the
// host writes them after every evaluation), which the loss of an inelastic event needs.
enum : int { NI = 0, NJ = 3, PHI = 6, UT = 11 };

// Energy channels of friction::Result::u / ::dissipated. They are in the order of
// dustagg::Energy (ROLL, SLIDE, TWIST and D_ROLL, D_SLIDE, D_TWIST are consecutive there), so
// a host maps channel c to Energy::ROLL + c (elastic) and Energy::D_ROLL + c (dissipated).
enum Channel : int { ROLL = 0, SLIDE = 1, TWIST = 2, NCHANNEL = 3 };

// Bits of the value returned by evaluate_*(): which inelastic events happened.
enum Event : int { EVENT_ROLL = 1, EVENT_SLIDE = 2, EVENT_TWIST = 4 };

// ---- small vector helpers ---------------------------------------------------------------

inline double dot(const double *a, const double *b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline void cross(const double *a, const double *b, double *c)
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// ---- options and parameters -------------------------------------------------------------

// User options (host units). Validate with check() before use.
struct Options {
  bool roll = true;  // rolling dof on
  bool slide = true; // sliding dof on
  bool twist = true; // twisting dof on
  // Critical rolling displacement, doc 4 table: 2 nm (Heim et al. 1999). No default because it
  // is a length in host units: XI_CRIT_SI (material.h) times UnitFactors::length.
  double xi_crit = 0.0;
  // Stiffness multipliers (1 = doc 4). Seizinger, Speith & Kley (2012, A&A 541, A59) use
  // k_r x 8 and k_s x 2.5: see seizinger2012(). The critical displacements are not scaled.
  double roll_scale = 1.0, slide_scale = 1.0, twist_scale = 1.0;
  // Stiffness varying with the current contact radius a (x = a/a0); off = doc 4 at a = a0:
  //   k_s(a)    = 8 G* a = k_s x              Mindlin (1949): tangential stiffness of a
  //                                           circular contact of radius a
  //   zeta_c(a) = (2-nu)/(16 pi) a = zeta_c x Dominik & Tielens (1996): the same derivation at a
  //   k_t(a)    = (16/3) G_red a^3 = k_t x^3  torsion of a circular contact (Johnson 1985,
  //                                           Contact Mechanics, section 7.4)
  //   k_r(a)    = k_r x^(3/2)                 the rolling moment of a loaded JKR contact grows as
  //                                           (a/a0)^(3/2) (Dominik & Tielens 1995, Phil. Mag.
  //                                           A 72, 783, their loaded-contact generalisation)
  // xi_crit and phi_crit stay fixed. Note: with this option U = 1/2 k(a)|disp|^2 depends on the
  // overlap, and the normal force -dU/d(delta) it implies is NOT applied (doc 4 gives none), so
  // energy is exchanged with the normal motion unaccounted: use it for comparison runs.
  bool scale_with_a = false;
};

// The stiffer rolling and sliding of Seizinger et al. (2012): k_r x 8, k_s x 2.5.
inline Options seizinger2012(Options o)
{
  o.roll_scale *= 8.0;
  o.slide_scale *= 2.5;
  return o;
}

// Validation of the options: nullptr if valid, otherwise the rule broken.
inline const char *check(const Options &o)
{
  if (o.roll && !(o.xi_crit > 0.0))
    return "critical rolling displacement xi_crit must be > 0 (default 2 nm in host units)";
  if (!(o.roll_scale > 0.0) || !(o.slide_scale > 0.0) || !(o.twist_scale > 0.0))
    return "stiffness multipliers must be > 0 (switch a degree of freedom off instead)";
  return nullptr;
}

// The keywords of `fix rolling/dt ID group rolling/dt KEY VALUE ...` (arg: the words after the
// style), the one parser of every host. `number(text, value)` reads a number as the host does
// (false: not a number). Sets opt (Seizinger stiffness applied) and xi_default (true: xi_crit
// to be set from XI_CRIT_SI by the host). Returns an empty string, or the error message.
template <class Number>
inline std::string parse_options(int narg, const char *const *arg, Number number, Options &opt,
                                 bool &xi_default)
{
  const std::string cmd = "fix rolling/dt";
  bool seizinger = false;
  for (int iarg = 0; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    if (key != "roll" && key != "slide" && key != "twist" && key != "xi_crit" &&
        key != "stiffness" && key != "scale_with_a" && key != "roll_scale" &&
        key != "slide_scale" && key != "twist_scale")
      return cmd + ": unknown keyword '" + key + "' (allowed: roll, slide, twist, xi_crit, "
             "stiffness, scale_with_a, roll_scale, slide_scale, twist_scale)";
    if (iarg + 2 > narg) return cmd + ": keyword " + key + " needs a value";
    const std::string val = arg[iarg + 1];
    std::string err;
    auto onoff = [&](const char *on, const char *off) -> bool {
      if (val == on) return true;
      if (val != off) err = cmd + ": " + key + " '" + val + "' must be " + on + " or " + off;
      return false;
    };
    if (key == "roll")
      opt.roll = onoff("on", "off");
    else if (key == "slide")
      opt.slide = onoff("on", "off");
    else if (key == "twist")
      opt.twist = onoff("on", "off");
    else if (key == "scale_with_a")
      opt.scale_with_a = onoff("yes", "no");
    else if (key == "stiffness")
      seizinger = !onoff("dt", "seizinger2012");
    else if (key == "xi_crit") {
      if (val == "default") {
        xi_default = true;
      } else {
        if (!number(val, opt.xi_crit))
          return cmd + ": xi_crit '" + val + "' must be default or a length > 0";
        if (!(opt.xi_crit > 0.0))
          return cmd + ": xi_crit " + val + " must be > 0 (a length; default 2 nm)";
        xi_default = false;
      }
    } else {
      double x;
      if (!number(val, x)) return cmd + ": " + key + " '" + val + "' must be a number > 0";
      if (!(x > 0.0)) return cmd + ": " + key + " " + val + " must be > 0";
      if (key == "roll_scale") opt.roll_scale = x;
      if (key == "slide_scale") opt.slide_scale = x;
      if (key == "twist_scale") opt.twist_scale = x;
    }
    if (!err.empty()) return err;
  }
  if (seizinger) opt = seizinger2012(opt);
  return std::string();
}

// Per-contact-type constants (depend on the mixed material and R only): build once per type
// pair for like grains, or per contact for polydisperse grains (a few multiplications).
struct Params {
  bool roll, slide, twist, scale_with_a;
  double R;         // reduced radius (r_i for a wall)
  double inv_a0;    // 1/a0 (for scale_with_a)
  double kr;        // k_r = 4 Fc/R              (times roll_scale)
  double ks;        // k_s = 8 G* a0             (times slide_scale)
  double kt;        // k_t = (16/3) G_red a0^3   (times twist_scale)
  double xi_crit;   // critical rolling displacement
  double zeta_crit; // zeta_crit = (2-nu)/(16 pi) a0
  double phi_crit;  // phi_crit = 1/(16 pi)
};

inline Params make_params(const MixedMaterial &m, const jkr::Scales &s, const Options &o)
{
  Params p;
  p.roll = o.roll;
  p.slide = o.slide;
  p.twist = o.twist;
  p.scale_with_a = o.scale_with_a;
  p.R = s.R;
  p.inv_a0 = 1.0 / s.a0;
  p.kr = o.roll_scale * 4.0 * s.Fc / s.R;                                 // doc 4: k_r = 4 Fc/R
  p.ks = o.slide_scale * 8.0 * m.Gstar * s.a0;                            // k_s = 8 G* a0
  p.kt = o.twist_scale * (16.0 / 3.0) * m.Gred * s.a0 * s.a0 * s.a0;      // (16/3) G_red a0^3
  p.xi_crit = o.xi_crit;
  p.zeta_crit = (2.0 - m.nu) / (16.0 * PI) * s.a0;                        // (2-nu)/(16 pi) a0
  p.phi_crit = 1.0 / (16.0 * PI);                                         // 1/(16 pi)
  return p;
}

// Stiffnesses and critical values at the current contact radius a.
struct Springs {
  double kr, ks, kt, xi_crit, zeta_crit, phi_crit;
};

inline Springs springs(const Params &p, double a)
{
  Springs k{p.kr, p.ks, p.kt, p.xi_crit, p.zeta_crit, p.phi_crit};
  if (p.scale_with_a) {
    const double x = a * p.inv_a0;
    k.ks *= x;                // 8 G* a        (Mindlin 1949)
    k.zeta_crit *= x;         // (2-nu)/(16 pi) a
    k.kt *= x * x * x;        // (16/3) G_red a^3
    k.kr *= x * std::sqrt(x); // 4 Fc/R (a/a0)^(3/2)
  }
  return k;
}

// ---- result -----------------------------------------------------------------------------

struct Result {
  double f[3];  // force on i (pair: j gets -f; wall: the wall gets -f)
  double ti[3]; // torque on i
  double tj[3]; // torque on j (pair); 0 for a wall
  double u[NCHANNEL];          // elastic energies 1/2 k |disp|^2 after the update, by Channel
  double dissipated[NCHANNEL]; // elastic energy removed by this call's inelastic events
  int events;                  // Event bits
};

inline void clear(Result &r)
{
  for (int k = 0; k < 3; ++k) r.f[k] = r.ti[k] = r.tj[k] = 0.0;
  for (int c = 0; c < NCHANNEL; ++c) r.u[c] = r.dissipated[c] = 0.0;
  r.events = 0;
}

// ---- contact creation -------------------------------------------------------------------

// Doc 4: at creation n_i = -n_c, n_j = +n_c, all displacements zero.
inline void init_pair(double *rec, const double *nc)
{
  for (int k = 0; k < 3; ++k) {
    rec[NI + k] = -nc[k];
    rec[NJ + k] = nc[k];
  }
  rec[PHI] = 0.0;
  rec[UT] = rec[UT + 1] = rec[UT + 2] = 0.0;
}

// Wall: n_i = -n_w; the anchor is the grain's contact point x - r_i n_w, with x the grain
// centre in the wall's frame (lab position minus the wall's reference point, which moves with
// the wall: a wall moving at constant velocity keeps its anchors).
inline void init_wall(double *rec, const double *x, const double *nw, double ri)
{
  for (int k = 0; k < 3; ++k) {
    rec[NI + k] = -nw[k];
    rec[NJ + k] = x[k] - ri * nw[k];
  }
  rec[PHI] = 0.0;
  rec[UT] = rec[UT + 1] = rec[UT + 2] = 0.0;
}

// ---- pointer rotation -------------------------------------------------------------------

// The rotation of a grain over one step as a matrix: the exact solution of dn/dt = w x n for
// constant w over dt (Rodrigues' formula), R = I + s1 [o]x + s2 [o]x^2 with o = w dt,
// [o]x^2 = o o^T - t^2 I, s1 = sin t / t, s2 = (1 - cos t)/t^2, t = |o|. For t^2 < 1e-4 both
// coefficients come from their Taylor series to t^6 (error < 3e-22), so the usual case costs
// no sqrt, sin or cos. The pair loop builds it once per grain and step and applies it to each
// of the grain's contact pointers (rotate_by); orthonormal to round-off, so the pointers keep
// unit length without rescaling.
DUSTAGG_ALWAYS_INLINE void rotation_matrix(const double *w, double dt, double *m)
{
  const double o[3] = {w[0] * dt, w[1] * dt, w[2] * dt};
  const double t2 = dot(o, o);
  double s1, s2;
  if (t2 < 1e-4) {
    // sin t / t = 1 - t^2/6 + t^4/120 - t^6/5040, (1 - cos t)/t^2 = 1/2 - t^2/24 + t^4/720
    // - t^6/40320 (Horner form with the coefficients as constants: no division)
    s1 = 1.0 + t2 * (-1.0 / 6.0 + t2 * (1.0 / 120.0 - t2 * (1.0 / 5040.0)));
    s2 = 0.5 + t2 * (-1.0 / 24.0 + t2 * (1.0 / 720.0 - t2 * (1.0 / 40320.0)));
  } else {
    const double t = std::sqrt(t2);
    s1 = std::sin(t) / t;
    s2 = (1.0 - std::cos(t)) / t2;
  }
  const double d = 1.0 - s2 * t2;
  m[0] = d + s2 * o[0] * o[0];
  m[1] = s2 * o[0] * o[1] - s1 * o[2];
  m[2] = s2 * o[0] * o[2] + s1 * o[1];
  m[3] = s2 * o[1] * o[0] + s1 * o[2];
  m[4] = d + s2 * o[1] * o[1];
  m[5] = s2 * o[1] * o[2] - s1 * o[0];
  m[6] = s2 * o[2] * o[0] - s1 * o[1];
  m[7] = s2 * o[2] * o[1] + s1 * o[0];
  m[8] = d + s2 * o[2] * o[2];
}

inline void rotate_by(double *n, const double *m)
{
  const double x = n[0], y = n[1], z = n[2];
  n[0] = m[0] * x + m[1] * y + m[2] * z;
  n[1] = m[3] * x + m[4] * y + m[5] * z;
  n[2] = m[6] * x + m[7] * y + m[8] * z;
}

// One pointer rotated by w dt and renormalised (walls, tests).
inline void rotate(double *n, const double *w, double dt)
{
  if (w[0] == 0.0 && w[1] == 0.0 && w[2] == 0.0) return;
  double m[9];
  rotation_matrix(w, dt, m);
  rotate_by(n, m);
  const double inv = 1.0 / std::sqrt(dot(n, n));
  for (int k = 0; k < 3; ++k) n[k] *= inv;
}

// One time step of the pointers and the twisting angle of a grain-grain contact (doc 4):
//   dn_i/dt = w_i x n_i,  dn_j/dt = w_j x n_j,  phi += (w_i - w_j).n_c dt.
// Call once per step, with the angular velocities of the step's drift (in velocity Verlet the
// half-step w(t + dt/2) that the force computation sees) and n_c of the new positions. Do not
// call it in a host's setup()/re-evaluation of a step that is already advanced, nor in the
// step the contact is created. Pointers are left alone when rolling and sliding are off, phi
// when twisting is off.
// `mi`, `mj`: the grains' rotation_matrix() of this step, when the host keeps them (else the
// pointers are rotated one by one).
DUSTAGG_ALWAYS_INLINE void rotate_pair(const Params &p, double *rec, const double *nc, const double *wi,
                        const double *wj, double dt, const double *mi = nullptr,
                        const double *mj = nullptr)
{
  if (p.roll || p.slide) {
    if (mi && mj) {
      rotate_by(rec + NI, mi);
      rotate_by(rec + NJ, mj);
    } else {
      rotate(rec + NI, wi, dt);
      rotate(rec + NJ, wj, dt);
    }
  }
  if (p.twist) {
    const double dw[3] = {wi[0] - wj[0], wi[1] - wj[1], wi[2] - wj[2]};
    rec[PHI] += dot(dw, nc) * dt;
  }
}

// Wall: the wall does not rotate; phi += w_i.n_w dt (n_w points from the wall to the grain,
// the wall plays j with n_c = n_w).
inline void rotate_wall(const Params &p, double *rec, const double *nw, const double *wi,
                        double dt)
{
  if (p.roll || p.slide) rotate(rec + NI, wi, dt);
  if (p.twist) rec[PHI] += dot(wi, nw) * dt;
}

// ---- displacements ----------------------------------------------------------------------

struct Displacements {
  double zeta[3]; // sliding, perpendicular to n_c
  double xi[3];   // rolling
  double phi;     // twisting
  double Dn;      // (r_i n_i - r_j n_j).n_c = zeta0.n_c - (r_i + r_j)   (pair only)
};

// Doc 4, pair:
//   zeta0 = r_i n_i - r_j n_j + (r_i + r_j) n_c,  zeta = zeta0 - (zeta0.n_c) n_c,
//   xi = R (n_i + n_j).
// zeta is evaluated as D - (D.n_c) n_c with D = r_i n_i - r_j n_j (the (r_i + r_j) n_c term
// has no tangential part).
DUSTAGG_ALWAYS_INLINE Displacements pair_displacements(const double *rec, const double *nc, double ri,
                                        double rj, double R)
{
  Displacements s;
  const double *ni = rec + NI, *nj = rec + NJ;
  double D[3];
  for (int k = 0; k < 3; ++k) D[k] = ri * ni[k] - rj * nj[k];
  s.Dn = dot(D, nc);
  for (int k = 0; k < 3; ++k) {
    s.zeta[k] = D[k] - s.Dn * nc[k];
    s.xi[k] = R * (ni[k] + nj[k]);
  }
  s.phi = rec[PHI];
  return s;
}

// Wall (the wall is j with r_j -> infinity, n_j = n_w fixed, R = r_i):
//   zeta = P_w (x + r_i n_i - A),  P_w = 1 - n_w n_w,   xi = r_i (n_i + n_w),
// x the grain centre and A the anchor, both in the wall's frame.
inline Displacements wall_displacements(const double *rec, const double *x, const double *nw,
                                        double ri)
{
  Displacements s;
  const double *ni = rec + NI, *A = rec + NJ;
  double z0[3];
  for (int k = 0; k < 3; ++k) z0[k] = x[k] + ri * ni[k] - A[k];
  const double zn = dot(z0, nw);
  for (int k = 0; k < 3; ++k) {
    s.zeta[k] = z0[k] - zn * nw[k];
    s.xi[k] = ri * (ni[k] + nw[k]);
  }
  s.phi = rec[PHI];
  s.Dn = 0.0;
  return s;
}

// ---- inelastic updates (doc 4, "Inelastic limit") ---------------------------------------
//
// Doc 4 moves the pointers by multiples of Delta = (1 - crit/|disp|) disp and renormalises,
// with a correction factor for the renormalisation given in the appendix of Wada et al.
// (2007). We did not reproduce that appendix; instead the update is constructed so that it is
// exact without any correction factor:
//  * Each pointer is split into its tangential part t = n - (n.e) e and its normal component
//    n.e (e = n_c for a pair, n_w for a wall). The doc's shifts are applied to t, and the
//    pointer is renormalised by re-solving its normal component, n' = t' + sgn(n.e)
//    sqrt(1 - |t'|^2) e, instead of scaling n' radially. The shifts of doc 4 then act exactly
//    on the tangential quantities zeta, xi_t = R(t_i + t_j): sliding sets zeta to exactly
//    zeta_crit zeta/|zeta| and leaves xi_t unchanged; rolling leaves zeta exactly unchanged.
//  * Rolling: xi also has a (second-order) normal part xi_n = R(n_i + n_j).n_c fixed by the
//    renormalisation. The shift is Delta = (1 - lambda) xi_t with the scalar lambda solved,
//    by fixed-point iteration, from lambda^2 |xi_t|^2 + xi_n(lambda)^2 = xi_crit^2, so that
//    |xi| = xi_crit after renormalisation to round-off (the iteration contracts by a factor of
//    order |xi|/R per step; it starts from lambda = xi_crit/|xi|, the doc's Delta).
//  * Sliding changes the normal part xi_n of xi by at most |xi| |Delta|/(r_i + r_j) (a
//    second-order change of |xi|); that energy change is booked into the sliding channel, so
//    the energy balance stays exact. Sliding is therefore applied before rolling.

// n <- t + sgn sqrt(1 - |t|^2) e (t perpendicular to e); |t| >= 1 is clamped to a unit t.
inline void set_tangential(double *n, const double *t, const double *e, double sgn)
{
  const double tt = dot(t, t);
  if (tt < 1.0) {
    const double c = sgn * std::sqrt(1.0 - tt);
    for (int k = 0; k < 3; ++k) n[k] = t[k] + c * e[k];
  } else {
    const double inv = 1.0 / std::sqrt(tt);
    for (int k = 0; k < 3; ++k) n[k] = t[k] * inv;
  }
}

inline double sign_of(double v) { return v < 0.0 ? -1.0 : 1.0; }

// Pair sliding: t_i -= Delta/(r_i + r_j), t_j += Delta/(r_i + r_j) (doc 4).
inline void slide_pair(double *rec, const double *nc, double ri, double rj,
                       const Displacements &s, double zeta_crit)
{
  double *ni = rec + NI, *nj = rec + NJ;
  const double z = std::sqrt(dot(s.zeta, s.zeta));
  const double g = (1.0 - zeta_crit / z) / (ri + rj); // Delta/(r_i + r_j) = g zeta
  const double ci = dot(ni, nc), cj = dot(nj, nc);
  double ti[3], tj[3];
  for (int k = 0; k < 3; ++k) {
    ti[k] = ni[k] - ci * nc[k] - g * s.zeta[k];
    tj[k] = nj[k] - cj * nc[k] + g * s.zeta[k];
  }
  set_tangential(ni, ti, nc, sign_of(ci));
  set_tangential(nj, tj, nc, sign_of(cj));
}

// Pair rolling: t_i -= Delta/r_i, t_j -= Delta/r_j with Delta = (1 - lambda) xi_t (doc 4 and
// the solve above).
inline void roll_pair(double *rec, const double *nc, double ri, double rj, double R,
                      double xi_crit)
{
  double *ni = rec + NI, *nj = rec + NJ;
  const double ci = dot(ni, nc), cj = dot(nj, nc);
  const double si = sign_of(ci), sj = sign_of(cj);
  double ti[3], tj[3], xt[3];
  for (int k = 0; k < 3; ++k) {
    ti[k] = ni[k] - ci * nc[k];
    tj[k] = nj[k] - cj * nc[k];
    xt[k] = R * (ti[k] + tj[k]);
  }
  const double xt2 = dot(xt, xt);
  const double xc2 = xi_crit * xi_crit;
  const double xn = R * (ci + cj);
  // |xi_t| = 0 cannot be corrected tangentially (only possible for grossly wrong pointers):
  // lambda = 0 then removes what can be removed.
  double lam = 0.0;
  double ti2[3], tj2[3];
  auto normal_part = [&](double l) {
    const double m = 1.0 - l;
    for (int k = 0; k < 3; ++k) {
      ti2[k] = ti[k] - m * xt[k] / ri;
      tj2[k] = tj[k] - m * xt[k] / rj;
    }
    const double qi = dot(ti2, ti2), qj = dot(tj2, tj2);
    const double ai = qi < 1.0 ? std::sqrt(1.0 - qi) : 0.0;
    const double aj = qj < 1.0 ? std::sqrt(1.0 - qj) : 0.0;
    // R (si ai + sj aj), without cancellation in the usual case si = -sj
    if (si != sj && ai + aj > 0.0) return R * sj * (qi - qj) / (ai + aj);
    return R * (si * ai + sj * aj);
  };
  if (xt2 > 1e-30 * xc2) {
    lam = xi_crit / std::sqrt(xt2 + xn * xn);
    // contracts by ~(|xi|/R)^2 per iteration from an error ~(|xi|/R)^2: 2-4 iterations
    for (int it = 0; it < 20; ++it) {
      const double yn = normal_part(lam);
      const double rest = xc2 - yn * yn;
      const double next = rest > 0.0 ? std::sqrt(rest / xt2) : 0.0;
      const double change = std::fabs(next - lam);
      lam = next;
      if (change <= 1e-15 * lam) break;
    }
  }
  normal_part(lam);
  set_tangential(ni, ti2, nc, si);
  set_tangential(nj, tj2, nc, sj);
}

// Wall sliding: the wall side takes the whole shift (r_j -> infinity): A += Delta.
inline void slide_wall(double *rec, const Displacements &s, double zeta_crit)
{
  const double z = std::sqrt(dot(s.zeta, s.zeta));
  const double g = 1.0 - zeta_crit / z;
  for (int k = 0; k < 3; ++k) rec[NJ + k] += g * s.zeta[k];
}

// Wall rolling: t_i -> lambda t_i and A -> A - (1 - lambda) r_i t_i (the wall's share of
// Delta for r_j -> infinity), so zeta is unchanged. With n_i.n_w < 0,
// |xi|^2 = r_i^2 |n_i + n_w|^2 = 2 r_i^2 (1 - sqrt(1 - lambda^2 |t_i|^2)) = xi_crit^2 has the
// closed-form solution lambda^2 |t_i|^2 = h (2 - h), h = xi_crit^2/(2 r_i^2).
inline void roll_wall(double *rec, const double *nw, double ri, double xi_crit)
{
  double *ni = rec + NI, *A = rec + NJ;
  const double ci = dot(ni, nw);
  double t[3];
  for (int k = 0; k < 3; ++k) t[k] = ni[k] - ci * nw[k];
  const double q = dot(t, t);
  if (!(q > 0.0)) return;
  const double h = xi_crit * xi_crit / (2.0 * ri * ri);
  // pointer on the wall's side of the grain centre (n_i.n_w > 0) is not physical: flatten it
  const double lam = ci < 0.0 ? std::sqrt(h * (2.0 - h) / q) : 0.0;
  if (lam >= 1.0) return;
  const double m = 1.0 - lam;
  for (int k = 0; k < 3; ++k) {
    A[k] -= m * ri * t[k];
    t[k] *= lam;
  }
  set_tangential(ni, t, nw, -1.0);
}

// Twisting: |phi| > phi_crit sets phi = sign(phi) phi_crit (doc 4; both signs).
inline void twist_limit(double *rec, double phi_crit)
{
  rec[PHI] = rec[PHI] < 0.0 ? -phi_crit : phi_crit;
}

// ---- elastic energies -------------------------------------------------------------------

// 1/2 k_r |xi|^2, 1/2 k_s |zeta|^2, 1/2 k_t phi^2 (doc 4 potentials), 0 for dofs that are off.
inline void energies(const Params &p, const Springs &k, const Displacements &s, double *u)
{
  u[ROLL] = p.roll ? 0.5 * k.kr * dot(s.xi, s.xi) : 0.0;
  u[SLIDE] = p.slide ? 0.5 * k.ks * dot(s.zeta, s.zeta) : 0.0;
  u[TWIST] = p.twist ? 0.5 * k.kt * s.phi * s.phi : 0.0;
}

// Energy stored in the tangential springs of a pair record (by Channel), recomputed from the
// pointers (the record's Record::UT holds the same numbers from the last evaluation, which is
// what book_break() books when the contact ends).
inline void energy_pair(const Params &p, const double *rec, const double *nc, double ri,
                        double rj, double a, double *u)
{
  energies(p, springs(p, a), pair_displacements(rec, nc, ri, rj, p.R), u);
}

inline void energy_wall(const Params &p, const double *rec, const double *x, const double *nw,
                        double ri, double a, double *u)
{
  energies(p, springs(p, a), wall_displacements(rec, x, nw, ri), u);
}

// The loss of an inelastic event of one spring, consistent with the integrator. The spring
// had energy u_prev = k x_o^2/2 at the previous evaluation (after that step's update), the
// drift took it to the trial u_trial = k x_t^2/2 beyond its limit, and the update leaves
// u_after = k x_c^2/2 (x_c = the limit). The drop u_trial - u_after is not what the grains
// lost: velocity Verlet moved them through the step with the mean of the spring's forces at
// the two evaluations, k (x_o + x_c)/2, so the work they did on the spring is
// k (x_o + x_c)(x_t - x_o)/2, of which u_after - u_prev is stored; the rest,
//   D = k (x_o + x_c)(x_t - x_c)/2 = (sqrt(u_trial) - sqrt(u_after)) (sqrt(u_prev) + sqrt(u_after)),
// is the loss (exact for a displacement that keeps its direction over the step; a direction
// that turns by an angle theta changes it at order theta^2). Booking the drop instead
// overstates every event by k (x_t - x_c)(x_t - x_o)/2, a first-order error in dt that does
// not average out: a contact sliding at its limit with speed v books an extra k (v dt)^2/2
// per step, i.e. the run appears to gain energy (issue 16: +1.4e-2 of the impact energy in
// an energetic 2 x 200 collision at dt = deltac/v). As dt -> 0 the two agree.
inline double event_loss(double u_prev, double u_trial, double u_after)
{
  return (std::sqrt(u_trial) - std::sqrt(u_after)) * (std::sqrt(u_prev) + std::sqrt(u_after));
}

// After an inelastic update left displacements `s`: the loss of the spring of `channel`
// (event_loss, with its energy u_prev of the previous evaluation) plus the change of the other
// tangential spring (a sliding update changes xi at second order, a rolling update leaves
// zeta unchanged) go to `channel`; u is updated.
inline void book_event(const Params &p, const Springs &k, const Displacements &s, int channel,
                       int event, const double *u_prev, double *u, Result &r)
{
  double un[NCHANNEL];
  energies(p, k, s, un);
  const int other = channel == SLIDE ? ROLL : SLIDE;
  r.dissipated[channel] +=
      event_loss(u_prev[channel], u[channel], un[channel]) + (u[other] - un[other]);
  u[SLIDE] = un[SLIDE];
  u[ROLL] = un[ROLL];
  r.events |= event;
}

// Twisting limit and its booking (pair and wall alike; event_loss).
inline void twist_event(const Springs &k, double *rec, Displacements &s, double *u, Result &r)
{
  if (!(std::fabs(s.phi) > k.phi_crit * (1.0 + TRIGGER_TOL))) return;
  twist_limit(rec, k.phi_crit);
  s.phi = rec[PHI];
  const double un = 0.5 * k.kt * s.phi * s.phi;
  r.dissipated[TWIST] += event_loss(rec[UT + TWIST], u[TWIST], un);
  u[TWIST] = un;
  r.events |= EVENT_TWIST;
}

// ---- evaluation -------------------------------------------------------------------------

// Steps (1)-(3) of evaluate_pair() (below) when a limit is exceeded: out of line, rare. Adds
// the events' losses to dis[], returns their Event bits.
DUSTAGG_NOINLINE inline int pair_events(const Params &p, const Springs &k, double *rec,
                                        const double *nc, double ri, double rj,
                                        Displacements &s, double *u, double *dis)
{
  Result r;
  clear(r);
  // (1) sliding
  if (p.slide && dot(s.zeta, s.zeta) > k.zeta_crit * k.zeta_crit * (1.0 + TRIGGER_TOL)) {
    slide_pair(rec, nc, ri, rj, s, k.zeta_crit);
    s = pair_displacements(rec, nc, ri, rj, p.R);
    book_event(p, k, s, SLIDE, EVENT_SLIDE, rec + UT, u, r);
  }
  // (2) rolling
  if (p.roll && dot(s.xi, s.xi) > k.xi_crit * k.xi_crit * (1.0 + TRIGGER_TOL)) {
    roll_pair(rec, nc, ri, rj, p.R, k.xi_crit);
    s = pair_displacements(rec, nc, ri, rj, p.R);
    book_event(p, k, s, ROLL, EVENT_ROLL, rec + UT, u, r);
  }
  // (3) twisting
  if (p.twist) twist_event(k, rec, s, u, r);
  for (int c = 0; c < NCHANNEL; ++c) dis[c] += r.dissipated[c];
  return r.events;
}

// Tangential forces and torques of a grain-grain contact, after the inelastic update.
//   rec     the contact's record (canonical orientation, or swapped roles), updated in place
//   nc      (x_i - x_j)/d;  d = |x_i - x_j|;  ri, rj the radii
//   a       current contact radius (> 0; rec[Record::A] of the normal evaluation of this step;
//           only used with scale_with_a)
// p must be built with R = r_i r_j/(r_i + r_j) of this pair (make_params(m, jkr::scales(m, R))).
// Order: (1) sliding limit, (2) rolling limit (it leaves zeta exactly unchanged), (3) twisting
// limit; each event's loss (event_loss: the integrator's work minus what stays stored) goes
// to its channel; (4) the
// forces and torques from the potentials at the updated state (doc 4):
//   sliding:  F_i = -k_s ((r_i + r_j - zeta0.n_c)/d) zeta = k_s (Dn/d) zeta,
//             M_i = -r_i k_s n_i x zeta,   M_j = +r_j k_s n_j x zeta
//   rolling:  M_i = -k_r R n_i x xi,       M_j = -k_r R n_j x xi
//   twisting: M_i = -k_t phi n_c,          M_j = +k_t phi n_c
// The force on j is -F_i. F_i, M_i, M_j are -dU/dx_i and -dU/d(rotation angle) of
// U = 1/2 k_s |zeta|^2 + 1/2 k_r |xi|^2 + 1/2 k_t phi^2, so linear and angular momentum are
// conserved (x_i x F_i + x_j x F_j + M_i + M_j = 0).
// pair_step() is the body: it ADDS F_i to f, M_i to ti, M_j to tj and the losses to dis (by
// Channel), SETS the spring energies u (by Channel), and returns the Event bits; the hosts'
// loop (contact.h) calls it on its own accumulators, evaluate_pair() on a cleared Result.
DUSTAGG_ALWAYS_INLINE int pair_step(const Params &p, double *rec, const double *nc, double d,
                                    double ri, double rj, double a, double *f, double *ti,
                                    double *tj, double *u, double *dis)
{
  if (!(p.roll || p.slide || p.twist)) {
    u[ROLL] = u[SLIDE] = u[TWIST] = 0.0;
    rec[UT] = rec[UT + 1] = rec[UT + 2] = 0.0;
    return 0;
  }
  const Springs k = springs(p, a);
  Displacements s = pair_displacements(rec, nc, ri, rj, p.R);
  energies(p, k, s, u);
  // (1)-(3): the elastic path tests the three limits at once; pair_events() (out of line,
  // rare) re-tests them in order, each after the previous update
  int events = 0;
  if ((p.slide && dot(s.zeta, s.zeta) > k.zeta_crit * k.zeta_crit * (1.0 + TRIGGER_TOL)) ||
      (p.roll && dot(s.xi, s.xi) > k.xi_crit * k.xi_crit * (1.0 + TRIGGER_TOL)) ||
      (p.twist && std::fabs(s.phi) > k.phi_crit * (1.0 + TRIGGER_TOL)))
    events = pair_events(p, k, rec, nc, ri, rj, s, u, dis);
  for (int c = 0; c < NCHANNEL; ++c) rec[UT + c] = u[c]; // the next event's u_prev
  // (4) forces and torques; the sliding and rolling torques share one cross product per
  // grain: M_i = -n_i x (r_i k_s zeta + k_r R xi), M_j = n_j x (r_j k_s zeta - k_r R xi)
  if (p.slide || p.roll) {
    const double *ni = rec + NI, *nj = rec + NJ;
    double qi[3] = {0.0, 0.0, 0.0}, qj[3] = {0.0, 0.0, 0.0};
    if (p.slide) {
      const double fs = k.ks * s.Dn / d; // -k_s (r_i + r_j - zeta0.n_c)/d
      const double ksi = ri * k.ks, ksj = rj * k.ks;
      for (int m = 0; m < 3; ++m) {
        f[m] += fs * s.zeta[m];
        qi[m] = ksi * s.zeta[m];
        qj[m] = ksj * s.zeta[m];
      }
    }
    if (p.roll) {
      const double kR = k.kr * p.R;
      for (int m = 0; m < 3; ++m) {
        qi[m] += kR * s.xi[m];
        qj[m] -= kR * s.xi[m];
      }
    }
    double c[3];
    cross(ni, qi, c);
    for (int m = 0; m < 3; ++m) ti[m] -= c[m];
    cross(nj, qj, c);
    for (int m = 0; m < 3; ++m) tj[m] += c[m];
  }
  if (p.twist) {
    const double mt = k.kt * s.phi;
    for (int m = 0; m < 3; ++m) {
      ti[m] -= mt * nc[m];
      tj[m] += mt * nc[m];
    }
  }
  return events;
}

// The same into a Result (cleared first). Returns the Event bits.
DUSTAGG_ALWAYS_INLINE int evaluate_pair(const Params &p, double *rec, const double *nc,
                                        double d, double ri, double rj, double a, Result &r)
{
  clear(r);
  r.events = pair_step(p, rec, nc, d, ri, rj, a, r.f, r.ti, r.tj, r.u, r.dissipated);
  return r.events;
}

// Tangential forces and torques of a grain on a flat rigid wall (R = r_i, Params built with
// jkr::scales(material, r_i)).
//   x    grain centre in the wall's frame (lab position minus the wall's moving reference
//        point): the anchor A in rec[NJ] is a fixed point of the wall's frame
//   nw   unit wall normal pointing from the wall to the grain (plays n_c)
// Same order as evaluate_pair(); the wall plays j with r_j -> infinity and n_j = n_w fixed:
//   sliding:  F_i = -k_s zeta,  M_i = -r_i k_s n_i x zeta    (wall limit of the pair formula)
//   rolling:  M_i = -k_r r_i n_i x xi
//   twisting: M_i = -k_t phi n_w
// The wall gets -F_i; torques on the wall are not computed (tj = 0).
inline int evaluate_wall(const Params &p, double *rec, const double *x, const double *nw,
                         double ri, double a, Result &r)
{
  clear(r);
  if (!(p.roll || p.slide || p.twist)) {
    rec[UT] = rec[UT + 1] = rec[UT + 2] = 0.0;
    return 0;
  }
  const Springs k = springs(p, a);
  Displacements s = wall_displacements(rec, x, nw, ri);
  double u[NCHANNEL];
  energies(p, k, s, u);
  if (p.slide && dot(s.zeta, s.zeta) > k.zeta_crit * k.zeta_crit * (1.0 + TRIGGER_TOL)) {
    slide_wall(rec, s, k.zeta_crit); // moves only A: xi unchanged
    s = wall_displacements(rec, x, nw, ri);
    book_event(p, k, s, SLIDE, EVENT_SLIDE, rec + UT, u, r);
  }
  if (p.roll && dot(s.xi, s.xi) > k.xi_crit * k.xi_crit * (1.0 + TRIGGER_TOL)) {
    roll_wall(rec, nw, ri, k.xi_crit);
    s = wall_displacements(rec, x, nw, ri);
    book_event(p, k, s, ROLL, EVENT_ROLL, rec + UT, u, r);
  }
  if (p.twist) twist_event(k, rec, s, u, r);
  for (int c = 0; c < NCHANNEL; ++c) r.u[c] = rec[UT + c] = u[c];
  const double *ni = rec + NI;
  double c[3];
  if (p.slide) {
    for (int m = 0; m < 3; ++m) r.f[m] -= k.ks * s.zeta[m];
    cross(ni, s.zeta, c);
    for (int m = 0; m < 3; ++m) r.ti[m] -= ri * k.ks * c[m];
  }
  if (p.roll) {
    cross(ni, s.xi, c);
    for (int m = 0; m < 3; ++m) r.ti[m] -= k.kr * ri * c[m];
  }
  if (p.twist) {
    const double mt = k.kt * s.phi;
    for (int m = 0; m < 3; ++m) r.ti[m] -= mt * nw[m];
  }
  return r.events;
}

// ---- time step --------------------------------------------------------------------------

// Doc 4: the sliding period T_s = 2 pi sqrt(m/k_s).
inline double sliding_period(double m, double ks) { return 2.0 * PI * std::sqrt(m / ks); }

// Fraction of the shortest oscillation period used by recommended_dt(). Velocity Verlet is
// stable for w dt < 2 (dt < T/pi); at dt = T/50 (w dt = 0.126) the energy of a harmonic mode
// fluctuates by about (w dt)^2/8 = 0.2 % and its frequency is off by (w dt)^2/24 = 0.07 %.
static constexpr double DT_FRACTION = 1.0 / 50.0;

// Recommended time step for like grains of radius r and density rho of material m (pair
// contacts and contacts with a wall of the same material), options o. Uses the true
// small-amplitude frequencies of the contact modes of two free grains, which are faster than
// the doc's T_s: with mass m_g, inertia I = (2/5) m_g r^2, reduced mass mu = m_g/2,
//   sliding  w^2 = k_s (1/mu + r^2/I + r^2/I) = 7 k_s/m_g   (wall: k_s (1/m_g + r^2/I))
//   rolling  w^2 = k_r R^2 (2/I)                            (wall: k_r r^2/I)
//   twisting w^2 = k_t (2/I)                                (wall: k_t/I)
//   normal   w^2 = k_n/mu                                   (wall: k_n/m_g)
// and returns DT_FRACTION times the shortest period (stiffness scaling with a is evaluated
// at a = a0).
inline double recommended_dt(const MixedMaterial &m, const Options &o, double r, double rho)
{
  const double mg = 4.0 / 3.0 * PI * rho * r * r * r;
  const double I = 0.4 * mg * r * r;
  double w2max = 0.0;
  for (int wall = 0; wall < 2; ++wall) {
    const double R = wall ? r : 0.5 * r;
    const jkr::Scales s = jkr::scales(m.jkr, R);
    const Params p = make_params(m, s, o);
    const double inv_mu = wall ? 1.0 / mg : 2.0 / mg;
    const double inv_I = wall ? 1.0 / I : 2.0 / I;
    const double rr_I = wall ? r * r / I : 2.0 * r * r / I;
    double w2 = s.kn * inv_mu;
    if (p.slide && p.ks * (inv_mu + rr_I) > w2) w2 = p.ks * (inv_mu + rr_I);
    if (p.roll && p.kr * R * R * inv_I > w2) w2 = p.kr * R * R * inv_I;
    if (p.twist && p.kt * inv_I > w2) w2 = p.kt * inv_I;
    if (w2 > w2max) w2max = w2;
  }
  return DT_FRACTION * 2.0 * PI / std::sqrt(w2max);
}

} // namespace friction
} // namespace dustagg
