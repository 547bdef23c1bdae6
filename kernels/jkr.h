// Normal contact of adhesive elastic spheres: JKR with Dominik-Tielens hysteresis,
// asperity loss at contact creation and weak normal damping.
//
// Host-independent physics kernel (no LAMMPS or LIGGGHTS types): stateless functions on plain
// structs, any consistent unit system. Equations: docs/contact-model.md
// sections 1-3 (Dominik & Tielens 1995, 1997; Wada et al. 2007; Paszun & Dominik 2008).
//
// Sign convention: F > 0 is repulsive; the force on grain i is +F n_c with n_c = (x_i - x_j)/d.
// delta = r_i + r_j - d is the overlap (delta < 0: surfaces apart). F = +dU/d(delta).
#pragma once

#include <cmath>

// The hot path inlined into the host's loop, the rare paths kept out of it (all kernels).
#if defined(__GNUC__) || defined(__clang__)
#define DUSTAGG_ALWAYS_INLINE inline __attribute__((always_inline))
#define DUSTAGG_NOINLINE __attribute__((noinline))
#else
#define DUSTAGG_ALWAYS_INLINE inline
#define DUSTAGG_NOINLINE
#endif

namespace dustagg {
namespace jkr {

static constexpr double PI = 3.14159265358979323846;
static constexpr double CBRT6 = 1.8171205928321397;      // 6^(1/3)
static constexpr double X_BREAK = 0.30285343213869;    // 6^(-2/3): a/a0 where the contact breaks
static constexpr double S_BREAK = 0.55032120814910446;   // 6^(-1/3) = sqrt(X_BREAK)
static constexpr double X_FORM = 0.7631428283688879;      // (2/3)^(2/3): a/a0 at formation, delta = 0
static constexpr double X_MAXTENSION = 0.6299605249474366; // 2^(-2/3): F = -Fc

// Effective material of one contact (already mixed for unlike grains).
struct Material {
  double gamma; // surface energy per surface (work of adhesion w = 2 gamma)
  double Estar; // 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j
};

// Derived scales of one contact: depend only on R and the material.
struct Scales {
  double R;      // reduced radius r_i r_j/(r_i + r_j) (= r for a sphere on a flat wall)
  double a0;     // equilibrium contact radius (9 pi gamma R^2 / E*)^(1/3)
  double delta0; // equilibrium overlap a0^2/(3R)
  double deltac; // critical separation a0^2/(2 6^(1/3) R): breaks at delta < -deltac
  double Fc;     // pull-off force 3 pi gamma R
  double kn;     // normal stiffness at equilibrium (6/5)(9 pi gamma R^2 E*^2)^(1/3)
  double U0;     // energy unit 4 6^(1/3) Fc deltac of U(a)
  double per_delta; // R/a0^2: delta in units of a0^2/R (reduced_root()'s argument), by a product
};

// contact-model.md section 1
inline Scales scales(const Material &m, double R)
{
  Scales s;
  s.R = R;
  const double q = 9.0 * PI * m.gamma * R * R; // 9 pi gamma R^2
  s.a0 = std::cbrt(q / m.Estar);
  s.delta0 = s.a0 * s.a0 / (3.0 * R);
  s.deltac = s.a0 * s.a0 / (2.0 * CBRT6 * R);
  s.Fc = 3.0 * PI * m.gamma * R;
  s.kn = 1.2 * std::cbrt(q * m.Estar * m.Estar);
  s.U0 = 4.0 * CBRT6 * s.Fc * s.deltac;
  s.per_delta = R / (s.a0 * s.a0);
  return s;
}

// F(a) = 4 Fc [ (a/a0)^3 - (a/a0)^(3/2) ]
inline double force(const Scales &s, double a)
{
  const double x = a / s.a0;
  return 4.0 * s.Fc * (x * x * x - x * std::sqrt(x));
}

// delta(a) = (a0^2/R) [ (a/a0)^2 - (2/3)(a/a0)^(1/2) ]
inline double overlap(const Scales &s, double a)
{
  const double x = a / s.a0;
  return s.a0 * s.a0 / s.R * (x * x - (2.0 / 3.0) * std::sqrt(x));
}

// Polynomial of U(a) in x = a/a0, without the 4 6^(1/3) Fc deltac factor.
inline double energy_shape(double x)
{
  return 0.8 * x * x * x * x * x - (4.0 / 3.0) * x * x * x * std::sqrt(x) + x * x / 3.0;
}
static constexpr double ENERGY_SHAPE_FORM = -0.11647739529817305;  // energy_shape(X_FORM)
static constexpr double ENERGY_SHAPE_BREAK = 0.012229360181091213; // energy_shape(X_BREAK)

// Elastic + surface energy of the contact, zero at formation (delta = 0, a/a0 = X_FORM), so
// that creating a contact at touching surfaces costs nothing and `pe` of grains just in
// contact is 0. Breaking at -deltac releases U(X_BREAK) = 0.9355 Fc deltac (the hysteresis
// loss of one form/break cycle); U(deltac) - U(delta0) = 1.5426 Fc deltac.
inline double energy(const Scales &s, double a)
{
  return s.U0 * (energy_shape(a / s.a0) - ENERGY_SHAPE_FORM);
}

// U at the break point delta = -deltac: 0.9355 Fc deltac.
inline double energy_at_break(const Scales &s)
{
  return s.U0 * (ENERGY_SHAPE_BREAK - ENERGY_SHAPE_FORM);
}

// True once the displacement-controlled break point is passed (delta < -deltac).
inline bool breaks(const Scales &s, double delta) { return delta < -s.deltac; }

// ---- delta -> a ------------------------------------------------------------------------
// The contact radius for overlap delta >= -deltac is the physical root of
// a^4 - 2 R delta a^2 - 4 pi gamma R^2 a / E* + R^2 delta^2 = 0. With s = sqrt(a/a0) and
// d = delta R/a0^2 this is the larger root of s^4 - (2/3)s - d = 0, a universal function s(d)
// (s >= 6^(-1/3); double root at delta = -deltac, d = D_BREAK, where s(d) has a square-root end).

static constexpr double D_BREAK = -0.27516060407455223; // -1/(2 6^(1/3)): delta = -deltac

// The root by Ferrari's closed form with clamped radicands, then Newton polishing (g convex,
// so a step from the right never overshoots). d >= D_BREAK (smaller d gives the break point).
inline double root_closed_form(double d)
{
  // resolvent cubic y^3 + d y - 1/18 = 0 (from s^4 + p s + q, p = -2/3, q = -d): its
  // largest real root y > 0 splits the quartic into (s^2 + y)^2 = 2y (s - p/(4y))^2.
  double y;
  const double qq = 1.0 / 36.0; // half of 1/18
  const double disc = qq * qq + d * d * d / 27.0;
  if (disc >= 0.0) {
    const double sq = std::sqrt(disc);
    y = std::cbrt(qq + sq) + std::cbrt(qq - sq);
  } else { // three real roots (d < 0): the largest, y = 2 sqrt(-d/3) cos(acos(c)/3)
    double c = (3.0 * (-1.0 / 18.0) / (2.0 * d)) * std::sqrt(-3.0 / d);
    c = c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c);
    y = 2.0 * std::sqrt(-d / 3.0) * std::cos(std::acos(c) / 3.0);
  }
  if (y < 1e-300) y = 1e-300;
  const double r2y = std::sqrt(2.0 * y);
  double rad = -2.0 * y + (4.0 / 3.0) / r2y; // -2y - 2p/sqrt(2y)
  if (rad < 0.0) rad = 0.0;
  double sr = 0.5 * (r2y + std::sqrt(rad));
  if (sr < S_BREAK) sr = S_BREAK;
  // Newton polish on g(s) = s^4 - (2/3) s - d; g' = 4 s^3 - 2/3 vanishes at the break point.
  for (int it = 0; it < 3; ++it) {
    const double s3 = sr * sr * sr;
    const double g = s3 * sr - (2.0 / 3.0) * sr - d;
    const double gp = 4.0 * s3 - 2.0 / 3.0;
    if (gp <= 1e-8) break;
    const double step = g / gp;
    sr -= step;
    if (sr < S_BREAK) sr = S_BREAK;
    if (std::fabs(step) <= 1e-16 * sr) break;
  }
  return sr;
}

// The root as a function of u = sqrt(d - D_BREAK), well conditioned down to the break point
// where the closed form loses half its digits (double root): with the double root factored
// out, s^4 - (2/3)s - D_BREAK = (s - S_BREAK)^2 (s^2 + 2 S_BREAK s + 3 S_BREAK^2), so
// e = s - S_BREAK solves phi(e) = e sqrt(Q(S_BREAK + e)) - u = 0 with phi' >= sqrt(6) S_BREAK:
// Newton from the closed form. Builds the table below (and is its test reference).
inline double root_of_u(double u)
{
  if (!(u > 0.0)) return S_BREAK;
  double e = root_closed_form(D_BREAK + u * u) - S_BREAK;
  const double e_small = u / (std::sqrt(6.0) * S_BREAK); // the limit u -> 0
  if (e < 0.5 * e_small) e = e_small;
  for (int it = 0; it < 20; ++it) {
    const double sr = S_BREAK + e;
    const double q = sr * sr + 2.0 * S_BREAK * sr + 3.0 * S_BREAK * S_BREAK;
    const double sq = std::sqrt(q);
    const double phi = e * sq - u;
    const double dphi = sq + e * (sr + S_BREAK) / sq; // Q' = 2 s + 2 S_BREAK
    const double step = phi / dphi;
    e -= step;
    if (std::fabs(step) <= 1e-17 * (S_BREAK + e)) break;
  }
  return S_BREAK + e;
}

// The same root without root finding: s as a function of u = sqrt(d - D_BREAK), which is
// smooth (analytic) down to the break point u = 0, tabulated as cubic Hermite polynomials on
// N uniform intervals of u in [0, U_MAX] (d up to 15.7, delta up to 47 delta0: any contact of
// the model's validity range); beyond, the closed form. Compressed contacts (d in [0, 4)) take a
// second table in d itself, which needs no square root (the latency of one on every contact's
// force). The maximum error of s is stated and tested in tests/cpp/test_jkr.cpp
// (RootTable...: 2.3e-13 in s, 5.4e-13 Fc in F over -deltac..40 delta0; the closed form it
// replaces lost up to 1.5e-9 in s near the break point).
class RootTable {
 public:
  static constexpr int N = 2048;
  static constexpr double U_MAX = 4.0;
  static const RootTable &get()
  {
    static const RootTable t; // built once, thread-safe (C++11 static initialisation)
    return t;
  }
  // s(d) for d >= D_BREAK (d below it gives the break point)
  double s(double d) const
  {
    if (d >= 0.0) { // compression (nearly every contact): the table in d, no square root
      const double q = d * INV_HD;
      if (q < (double) ND) return piece(dcoef, q);
    }
    const double w = d - D_BREAK;
    const double u = w > 0.0 ? std::sqrt(w) : 0.0;
    const double q = u * INV_H;
    if (!(q < (double) N)) return root_closed_form(d);
    return piece(coef, q);
  }

 private:
  static constexpr double H = U_MAX / N, INV_H = N / U_MAX;
  // the second table, in d itself on [0, ND HD) = [0, 4) (delta from 0 to 12 delta0): s is
  // smooth there (the break point's square root lies at d = D_BREAK < 0), so the square root
  // of u is not needed; the step 1/1024 keeps the error below that of the table in u (the
  // error of cubic Hermite interpolation ~ h^4 max|s''''|/384 is largest at d = 0, nearest to
  // the break point: 1.4e-13 in s)
  static constexpr int ND = 4096;
  static constexpr double HD = 1.0 / 1024.0, INV_HD = 1024.0;
  double coef[4 * N];
  double dcoef[4 * ND];

  // the cubic of interval floor(q) at its fraction q - floor(q)
  static double piece(const double *table, double q)
  {
    const int k = (int) q;
    const double t = q - k;
    const double *c = &table[4 * k];
    return c[0] + t * (c[1] + t * (c[2] + t * c[3]));
  }

  // cubic Hermite pieces on n intervals of width h from the nodes' values and slopes,
  // node(k, value, slope) for k = 0 .. n
  template <class Node> static void hermite(double *table, int n, double h, Node node)
  {
    double s0, p0;
    node(0, s0, p0);
    for (int k = 0; k < n; ++k) {
      double s1, p1;
      node(k + 1, s1, p1);
      double *c = &table[4 * k];
      c[0] = s0;
      c[1] = h * p0;
      c[2] = 3.0 * (s1 - s0) - h * (2.0 * p0 + p1);
      c[3] = 2.0 * (s0 - s1) + h * (p0 + p1);
      s0 = s1;
      p0 = p1;
    }
  }
  DUSTAGG_NOINLINE RootTable() // (once: kept out of the loops that call get())
  {
    // in u: the root and ds/du = 2u/g'(s), g' = 4 s^3 - 2/3 (at u = 0: 1/(sqrt(6) S_BREAK))
    hermite(coef, N, H, [](int k, double &sr, double &p) {
      const double u = k * H;
      sr = k == 0 ? S_BREAK : root_of_u(u);
      p = k == 0 ? 1.0 / (std::sqrt(6.0) * S_BREAK) : 2.0 * u / (4.0 * sr * sr * sr - 2.0 / 3.0);
    });
    // in d: the root and ds/dd = 1/g'(s) (> 0.5 for d >= 0)
    hermite(dcoef, ND, HD, [](int k, double &sr, double &p) {
      sr = root_of_u(std::sqrt(k * HD - D_BREAK));
      p = 1.0 / (4.0 * sr * sr * sr - 2.0 / 3.0);
    });
  }
};

// s = sqrt(a/a0) at overlap delta >= -deltac (the table)
inline double reduced_root(const Scales &s, double delta)
{
  return RootTable::get().s(delta * s.per_delta);
}

inline double contact_radius(const Scales &s, double delta)
{
  const double r = reduced_root(s, delta);
  return s.a0 * r * r;
}

// The force and energy from s = sqrt(a/a0) (no square root): F = 4 Fc (s^6 - s^3),
// U = 4 6^(1/3) Fc deltac [ (4/5) s^10 - (4/3) s^7 + (1/3) s^4 ] - U(formation).
inline double force_s(const Scales &s, double r)
{
  const double r3 = r * r * r;
  return 4.0 * s.Fc * (r3 * r3 - r3);
}
inline double energy_s(const Scales &s, double r)
{
  const double r2 = r * r, r4 = r2 * r2, r3 = r2 * r;
  return s.U0 * (r4 * (0.8 * r4 * r2 - (4.0 / 3.0) * r3 + 1.0 / 3.0) - ENERGY_SHAPE_FORM);
}

// ---- section 2: asperity flattening at contact creation --------------------------------

// Energy removed from the normal relative motion when a contact forms with normal relative
// kinetic energy e_imp = 1/2 m_mu v_n^2: E_asp = Yh pi a_max^2, capped at e_imp, with
// F_eq (Tsai et al. 1990) and a_max the JKR contact radius at load F_eq.
inline double asperity_loss(const Material &m, const Scales &s, double yh, double e_imp)
{
  if (yh <= 0.0 || e_imp <= 0.0) return 0.0;
  const double R = s.R;
  const double feq = std::pow(2.5, 0.6) * std::pow(e_imp, 0.6) * std::pow(R, 0.2) *
                     std::pow(m.Estar, 0.4);
  const double six = 6.0 * PI * m.gamma * R;
  const double amax3 =
      3.0 * R / (4.0 * m.Estar) * (feq + six + std::sqrt(six * six + 2.0 * six * feq));
  const double amax = std::cbrt(amax3);
  const double e = yh * PI * amax * amax;
  return e < e_imp ? e : e_imp;
}

// Normal relative velocity change (approach speed v_n > 0 before) that removes e_loss from
// the normal relative kinetic energy 1/2 m_mu v_n^2: returns the new approach speed.
inline double speed_after_loss(double mu, double vn, double e_loss)
{
  const double e_imp = 0.5 * mu * vn * vn;
  const double e_left = e_imp - e_loss;
  return e_left > 0.0 ? std::sqrt(2.0 * e_left / mu) : 0.0;
}

// ---- section 3: weak normal damping ---------------------------------------------------

// Oscillation period of a bonded pair, T = 2 pi sqrt(m_mu/k_n).
inline double period(const Scales &s, double mu) { return 2.0 * PI * std::sqrt(mu / s.kn); }

// Default coefficient: removes 95 % of a bonded pair's vibration energy in 100 periods,
// c = m_mu ln(20) / (100 T), times a user scale (0 turns damping off).
inline double damping_coefficient(const Scales &s, double mu, double scale)
{
  static constexpr double LN20 = 2.995732273553991; // ln(20)
  return scale * mu * LN20 / (100.0 * period(s, mu));
}

} // namespace jkr
} // namespace dustagg
