// Unit tests of the tangential kernel kernels/friction.h (contact-model.md section 4).
//
// Silica grains in SI units throughout (gamma = 0.025 J/m^2, E = 54 GPa, nu = 0.17), unequal
// radii 0.6 um and 0.45 um unless stated, xi_crit = 2 nm. Every expected value is computed
// from the formulas of the model (stiffnesses, inertia, the analytic dissipation of a plateau)
// independently of the kernel's code path.
#include "friction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <string>

using namespace dustagg;
namespace fr = dustagg::friction;
constexpr int NREC = fr::UT + 3; // pointers, phi and the springs' energies (Record::SIZE has more)

// A record set up by hand as if the previous evaluation had seen it (rec[UT] = its springs'
// energies): an inelastic event found now then books the exact energy drop (event_loss with
// u_prev = u_trial), the static limit of the integrator-consistent loss.
static void seen(const fr::Params &p, double *rec, const double *nc, double ri, double rj,
                 double a)
{
  fr::energy_pair(p, rec, nc, ri, rj, a, rec + fr::UT);
}

namespace {

constexpr double PI = 3.14159265358979323846;

// ---- helpers ------------------------------------------------------------------------------

::testing::AssertionResult close(const std::string &what, double expected, double got,
                                 double tol)
{
  if (std::fabs(got - expected) <= tol) return ::testing::AssertionSuccess();
  std::ostringstream s;
  s << std::setprecision(12) << what << ": expected " << expected << ", got " << got
    << " (|difference| " << std::fabs(got - expected) << " > tolerance " << tol << ")";
  return ::testing::AssertionFailure() << s.str();
}

::testing::AssertionResult close_rel(const std::string &what, double expected, double got,
                                     double rel)
{
  return close(what, expected, got, rel * std::fabs(expected));
}

double norm(const double *a) { return std::sqrt(fr::dot(a, a)); }

void axpy(double *y, double s, const double *x)
{
  for (int k = 0; k < 3; ++k) y[k] += s * x[k];
}

// A unit vector perpendicular to e, in direction of the random vector g.
void perpendicular(const double *e, double *g)
{
  const double c = fr::dot(g, e);
  axpy(g, -c, e);
  const double n = norm(g);
  for (int k = 0; k < 3; ++k) g[k] /= n;
}

struct Silica {
  GrainMaterial gm{0.025, 5.4e10, 0.17};
  MixedMaterial mm = mix(gm, gm);
  double rho = 2650.0;
  double ri = 0.6e-6, rj = 0.45e-6;
  double R() const { return ri * rj / (ri + rj); }
  fr::Options options() const
  {
    fr::Options o;
    o.xi_crit = 2e-9;
    return o;
  }
  fr::Params params(const fr::Options &o) const
  {
    return fr::make_params(mm, jkr::scales(mm.jkr, R()), o);
  }
  fr::Params params() const { return params(options()); }
  jkr::Scales scales() const { return jkr::scales(mm.jkr, R()); }
  double mass(double r) const { return 4.0 / 3.0 * PI * rho * r * r * r; }
  double inertia(double r) const { return 0.4 * mass(r) * r * r; }
};

fr::Options only(fr::Options o, bool roll, bool slide, bool twist)
{
  o.roll = roll;
  o.slide = slide;
  o.twist = twist;
  return o;
}

// A pair record with prescribed tangential displacements zeta (perpendicular to nc), the
// tangential part xi_t of xi, and phi: t_i + t_j = xi_t/R, r_i t_i - r_j t_j = zeta.
void make_record(const double *nc, double ri, double rj, const double *zeta, const double *xit,
                 double phi, double *rec)
{
  const double R = ri * rj / (ri + rj);
  double ti[3], tj[3];
  for (int k = 0; k < 3; ++k) {
    const double X = xit[k] / R;
    ti[k] = (zeta[k] + rj * X) / (ri + rj);
    tj[k] = X - ti[k];
  }
  const double ci = -std::sqrt(1.0 - fr::dot(ti, ti)), cj = std::sqrt(1.0 - fr::dot(tj, tj));
  for (int k = 0; k < 3; ++k) {
    rec[fr::NI + k] = ti[k] + ci * nc[k];
    rec[fr::NJ + k] = tj[k] + cj * nc[k];
  }
  rec[fr::PHI] = phi;
}

// Tangential (perpendicular to e) part of v.
void tangential(const double *v, const double *e, double *t)
{
  const double c = fr::dot(v, e);
  for (int k = 0; k < 3; ++k) t[k] = v[k] - c * e[k];
}

// ---- a random elastic state of a pair -----------------------------------------------------

struct PairState {
  double xi[3], xj[3];
  double rec[NREC] = {};
  double nc[3], d;
};

PairState random_state(const Silica &s, const fr::Params &p, std::mt19937 &gen, double frac)
{
  std::normal_distribution<double> g(0.0, 1.0);
  PairState st;
  double dir[3] = {g(gen), g(gen), g(gen)};
  const double dn = norm(dir);
  const double delta = s.scales().delta0; // overlap of the equilibrium contact
  st.d = s.ri + s.rj - delta;
  for (int k = 0; k < 3; ++k) {
    st.nc[k] = dir[k] / dn;
    st.xj[k] = 1e-6 * g(gen);
    st.xi[k] = st.xj[k] + st.d * st.nc[k];
  }
  double z[3] = {g(gen), g(gen), g(gen)}, x[3] = {g(gen), g(gen), g(gen)};
  perpendicular(st.nc, z);
  perpendicular(st.nc, x);
  for (int k = 0; k < 3; ++k) {
    z[k] *= frac * p.zeta_crit;
    x[k] *= frac * p.xi_crit;
  }
  make_record(st.nc, s.ri, s.rj, z, x, -frac * p.phi_crit, st.rec);
  return st;
}

void geometry(const double *xi, const double *xj, double *nc, double &d)
{
  double dx[3];
  for (int k = 0; k < 3; ++k) dx[k] = xi[k] - xj[k];
  d = norm(dx);
  for (int k = 0; k < 3; ++k) nc[k] = dx[k] / d;
}

double total(const double *u) { return u[fr::ROLL] + u[fr::SLIDE] + u[fr::TWIST]; }

} // namespace

// ---- parameters -----------------------------------------------------------------------------

TEST(FrictionParams, SpringsAndCriticalValuesFollowTheDoc)
{
  Silica s;
  const jkr::Scales sc = s.scales();
  const fr::Params p = s.params();
  const double G = s.gm.E / (2.0 * (1.0 + s.gm.nu));
  const double Gstar = 1.0 / (2.0 * (2.0 - s.gm.nu) / G), Gred = G / 2.0;
  EXPECT_TRUE(close_rel("k_r = 4 Fc/R", 4.0 * 3.0 * PI * s.gm.gamma * s.R() / s.R(), p.kr, 1e-14));
  EXPECT_TRUE(close_rel("k_s = 8 G* a0", 8.0 * Gstar * sc.a0, p.ks, 1e-14));
  EXPECT_TRUE(close_rel("k_t = 16/3 G_red a0^3", 16.0 / 3.0 * Gred * std::pow(sc.a0, 3), p.kt,
                        1e-14));
  EXPECT_TRUE(close_rel("zeta_crit", (2.0 - s.gm.nu) / (16.0 * PI) * sc.a0, p.zeta_crit, 1e-14));
  EXPECT_TRUE(close_rel("phi_crit", 1.0 / (16.0 * PI), p.phi_crit, 1e-14));
  EXPECT_TRUE(close_rel("xi_crit", 2e-9, p.xi_crit, 0.0));

  const fr::Params q = s.params(fr::seizinger2012(s.options()));
  EXPECT_TRUE(close_rel("Seizinger 2012 rolling x8", 8.0 * p.kr, q.kr, 1e-14));
  EXPECT_TRUE(close_rel("Seizinger 2012 sliding x2.5", 2.5 * p.ks, q.ks, 1e-14));
  EXPECT_TRUE(close_rel("Seizinger 2012 twisting unchanged", p.kt, q.kt, 0.0));

  fr::Options bad = s.options();
  bad.xi_crit = 0.0;
  EXPECT_NE(fr::check(bad), nullptr) << "xi_crit = 0 with rolling on must be rejected";
  EXPECT_EQ(fr::check(s.options()), nullptr);
}

TEST(FrictionParams, StiffnessScalingWithContactRadius)
{
  Silica s;
  fr::Options o = s.options();
  o.scale_with_a = true;
  const fr::Params p = s.params(o);
  const double a0 = s.scales().a0;
  const fr::Springs k1 = fr::springs(p, a0);
  EXPECT_TRUE(close_rel("k_s at a = a0", p.ks, k1.ks, 1e-15));
  const fr::Springs k2 = fr::springs(p, 2.0 * a0);
  EXPECT_TRUE(close_rel("k_s(2 a0) = 2 k_s (Mindlin)", 2.0 * p.ks, k2.ks, 1e-14));
  EXPECT_TRUE(close_rel("zeta_crit(2 a0)", 2.0 * p.zeta_crit, k2.zeta_crit, 1e-14));
  EXPECT_TRUE(close_rel("k_t(2 a0) = 8 k_t", 8.0 * p.kt, k2.kt, 1e-14));
  EXPECT_TRUE(close_rel("k_r(2 a0) = 2^1.5 k_r", std::pow(2.0, 1.5) * p.kr, k2.kr, 1e-14));
  EXPECT_TRUE(close_rel("xi_crit fixed", p.xi_crit, k2.xi_crit, 0.0));

  // through evaluate_pair: the sliding energy of a fixed zeta doubles at a = 2 a0
  double nc[3] = {0, 0, 1}, z[3] = {0.3 * p.zeta_crit, 0, 0}, x[3] = {0, 0, 0}, rec[NREC] = {};
  make_record(nc, s.ri, s.rj, z, x, 0.0, rec);
  fr::Result r1, r2;
  fr::evaluate_pair(p, rec, nc, s.ri + s.rj, s.ri, s.rj, a0, r1);
  fr::evaluate_pair(p, rec, nc, s.ri + s.rj, s.ri, s.rj, 2.0 * a0, r2);
  EXPECT_TRUE(close_rel("sliding energy at 2 a0", 2.0 * r1.u[fr::SLIDE], r2.u[fr::SLIDE], 1e-12));
}

// ---- pointer rotation -----------------------------------------------------------------------

TEST(FrictionRotate, RodriguesMatchesExactRotationAndStaysUnit)
{
  // rotation of e_x about e_z by t: (cos t, sin t, 0), both branches (series and sin/cos)
  for (double t : {1e-9, 1e-4, 9.99e-3, 1.001e-2, 0.3, 2.5}) {
    double n[3] = {1, 0, 0};
    const double w[3] = {0, 0, t / 0.5};
    fr::rotate(n, w, 0.5);
    std::ostringstream what;
    what << "rotated pointer, angle " << t;
    EXPECT_TRUE(close(what.str() + " x", std::cos(t), n[0], 4.5e-16));
    EXPECT_TRUE(close(what.str() + " y", std::sin(t), n[1], 4.5e-16));
    EXPECT_TRUE(close(what.str() + " |n|", 1.0, norm(n), 4.5e-16));
  }
  // general axis: component along the axis is kept, many small steps = one big step
  std::mt19937 gen(3);
  std::normal_distribution<double> g(0.0, 1.0);
  double n1[3] = {g(gen), g(gen), g(gen)}, w[3] = {g(gen), g(gen), g(gen)};
  const double nn = norm(n1);
  for (double &c : n1) c /= nn;
  double n2[3] = {n1[0], n1[1], n1[2]};
  fr::rotate(n1, w, 0.7);
  for (int i = 0; i < 1000; ++i) fr::rotate(n2, w, 0.7e-3);
  for (int k = 0; k < 3; ++k)
    EXPECT_TRUE(close("1000 small rotations vs one, component " + std::to_string(k), n1[k], n2[k],
                      1e-13));
}

// ---- elastic regime: forces and torques are -dU/d(displacement) -----------------------------

namespace {

double pair_energy(const fr::Params &p, const Silica &s, const double *xi, const double *xj,
                   const double *rec)
{
  double nc[3], d, r[NREC] = {};
  geometry(xi, xj, nc, d);
  for (int k = 0; k < 7; ++k) r[k] = rec[k];
  fr::Result res;
  const int ev = fr::evaluate_pair(p, r, nc, d, s.ri, s.rj, s.scales().a0, res);
  EXPECT_EQ(ev, 0) << "elastic-regime state triggered an inelastic event";
  return total(res.u);
}

void check_gradient(const fr::Options &o, const char *label)
{
  Silica s;
  const fr::Params p = s.params(o);
  std::mt19937 gen(42);
  for (int trial = 0; trial < 5; ++trial) {
    PairState st = random_state(s, p, gen, 0.6);
    fr::Result res;
    double rec[NREC] = {};
    for (int k = 0; k < 7; ++k) rec[k] = st.rec[k];
    fr::evaluate_pair(p, rec, st.nc, st.d, s.ri, s.rj, s.scales().a0, res);
    const double fscale = p.ks * p.zeta_crit;
    const double tscale = s.ri * p.ks * p.zeta_crit + p.kr * p.R * p.xi_crit + p.kt * p.phi_crit;
    const double h = 1e-12, eps = 1e-5;
    for (int k = 0; k < 3; ++k) {
      double xp[3] = {st.xi[0], st.xi[1], st.xi[2]}, xm[3] = {st.xi[0], st.xi[1], st.xi[2]};
      xp[k] += h;
      xm[k] -= h;
      const double fnum =
          -(pair_energy(p, s, xp, st.xj, st.rec) - pair_energy(p, s, xm, st.xj, st.rec)) /
          (2.0 * h);
      EXPECT_TRUE(close(std::string(label) + ": force on i, -dU/dx_i component " +
                            std::to_string(k),
                        fnum, res.f[k], 1e-6 * fscale));
      // rotations of i and of j by +-eps about axis k, through the kernel's own rotation
      for (int g = 0; g < 2; ++g) {
        double up[NREC] = {}, um[NREC] = {};
        for (int m = 0; m < 7; ++m) up[m] = um[m] = st.rec[m];
        double w[3] = {0, 0, 0};
        const double zero[3] = {0, 0, 0};
        w[k] = eps;
        if (g == 0) {
          fr::rotate_pair(p, up, st.nc, w, zero, 1.0);
          w[k] = -eps;
          fr::rotate_pair(p, um, st.nc, w, zero, 1.0);
        } else {
          fr::rotate_pair(p, up, st.nc, zero, w, 1.0);
          w[k] = -eps;
          fr::rotate_pair(p, um, st.nc, zero, w, 1.0);
        }
        const double tnum =
            -(pair_energy(p, s, st.xi, st.xj, up) - pair_energy(p, s, st.xi, st.xj, um)) /
            (2.0 * eps);
        const double tana = g == 0 ? res.ti[k] : res.tj[k];
        EXPECT_TRUE(close(std::string(label) + (g == 0 ? ": torque on i" : ": torque on j") +
                              ", -dU/d(angle) about axis " + std::to_string(k),
                          tnum, tana, 1e-6 * tscale));
      }
    }
  }
}

} // namespace

TEST(FrictionElastic, RollingTorqueIsMinusGradient)
{
  check_gradient(only(Silica().options(), true, false, false), "rolling only");
}
TEST(FrictionElastic, SlidingForceAndTorqueAreMinusGradient)
{
  check_gradient(only(Silica().options(), false, true, false), "sliding only");
}
TEST(FrictionElastic, TwistingTorqueIsMinusGradient)
{
  check_gradient(only(Silica().options(), false, false, true), "twisting only");
}
TEST(FrictionElastic, AllDofsTogetherAreMinusGradient)
{
  check_gradient(Silica().options(), "all dofs");
}

TEST(FrictionElastic, SwitchedOffDofHasNoEffect)
{
  Silica s;
  const fr::Params p = s.params(only(s.options(), false, true, false)); // sliding only
  double nc[3] = {0, 0, 1}, z[3] = {0.2 * p.zeta_crit, 0, 0}, x[3] = {0, 3.0 * p.xi_crit, 0};
  double rec[NREC] = {}, rec0[NREC] = {};
  make_record(nc, s.ri, s.rj, z, x, 5.0 * p.phi_crit, rec);
  for (int k = 0; k < 7; ++k) rec0[k] = rec[k];
  fr::Result r;
  const int ev = fr::evaluate_pair(p, rec, nc, s.ri + s.rj, s.ri, s.rj, s.scales().a0, r);
  EXPECT_EQ(ev, 0) << "rolling/twisting beyond critical but switched off: no event expected";
  for (int k = 0; k < 7; ++k) EXPECT_EQ(rec[k], rec0[k]) << "record word " << k << " changed";
  EXPECT_EQ(r.u[fr::ROLL], 0.0);
  EXPECT_EQ(r.u[fr::TWIST], 0.0);
  EXPECT_TRUE(close_rel("sliding energy", 0.5 * p.ks * z[0] * z[0], r.u[fr::SLIDE], 1e-9));
  // twisting off: rotate_pair leaves phi alone
  const double w[3] = {0, 0, 1.0};
  fr::rotate_pair(p, rec, nc, w, w, 1e-3);
  EXPECT_EQ(rec[fr::PHI], rec0[fr::PHI]);
  // everything off: nothing at all
  const fr::Params off = s.params(only(s.options(), false, false, false));
  fr::evaluate_pair(off, rec, nc, s.ri + s.rj, s.ri, s.rj, s.scales().a0, r);
  EXPECT_EQ(norm(r.f) + norm(r.ti) + norm(r.tj) + total(r.u), 0.0);
}

// ---- energy conservation and frequency of small oscillations (velocity Verlet) -------------

namespace {

struct TwoGrains {
  Silica s;
  fr::Params p;
  double x[2][3] = {{0, 0, 0}, {0, 0, 0}}, v[2][3] = {{0, 0, 0}, {0, 0, 0}};
  double w[2][3] = {{0, 0, 0}, {0, 0, 0}};
  double m[2], I[2], r[2];
  double rec[NREC] = {};
  double nc[3], d;
  fr::Result res;
  int events = 0;
  double dissipated = 0.0; // sum of the evaluations' losses

  explicit TwoGrains(const fr::Options &o) : p(s.params(o))
  {
    r[0] = s.ri;
    r[1] = s.rj;
    for (int g = 0; g < 2; ++g) {
      m[g] = s.mass(r[g]);
      I[g] = s.inertia(r[g]);
    }
    x[0][2] = s.ri + s.rj - s.scales().delta0; // i above j, n_c = e_z
    geometry(x[0], x[1], nc, d);
    fr::init_pair(rec, nc);
    forces();
  }
  void forces()
  {
    geometry(x[0], x[1], nc, d);
    events |= fr::evaluate_pair(p, rec, nc, d, r[0], r[1], s.scales().a0, res);
    dissipated += total(res.dissipated);
  }
  void kick(double h)
  {
    for (int k = 0; k < 3; ++k) {
      v[0][k] += h * res.f[k] / m[0];
      v[1][k] -= h * res.f[k] / m[1];
      w[0][k] += h * res.ti[k] / I[0];
      w[1][k] += h * res.tj[k] / I[1];
    }
  }
  void step(double dt)
  {
    kick(0.5 * dt);
    for (int g = 0; g < 2; ++g) axpy(x[g], dt, v[g]);
    geometry(x[0], x[1], nc, d);
    fr::rotate_pair(p, rec, nc, w[0], w[1], dt);
    forces();
    kick(0.5 * dt);
  }
  double energy() const
  {
    double e = total(res.u);
    for (int g = 0; g < 2; ++g)
      e += 0.5 * m[g] * fr::dot(v[g], v[g]) + 0.5 * I[g] * fr::dot(w[g], w[g]);
    return e;
  }
};

// Integrates n_periods of the predicted period with steps_per_period steps; returns the
// measured period from upward zero crossings of signal() and the largest relative energy
// deviation.
template <class Signal>
void oscillate(TwoGrains &t, double omega, Signal signal, const char *label)
{
  const double T = 2.0 * PI / omega;
  const int steps_per_period = 400, n_periods = 6;
  const double dt = T / steps_per_period;
  const double e0 = t.energy();
  double emax = 0.0, prev = signal(t), first = -1.0, last = -1.0;
  int crossings = 0;
  for (int n = 1; n <= steps_per_period * n_periods; ++n) {
    t.step(dt);
    const double e = std::fabs(t.energy() - e0) / e0;
    if (e > emax) emax = e;
    const double cur = signal(t);
    if (prev < 0.0 && cur >= 0.0) {
      const double tc = (n - 1 + prev / (prev - cur)) * dt;
      if (first < 0.0) first = tc;
      else ++crossings;
      last = tc;
    }
    prev = cur;
  }
  EXPECT_EQ(t.events, 0) << label << ": oscillation below critical displacement was inelastic";
  EXPECT_GE(crossings, n_periods - 2) << label << ": too few oscillations seen";
  const double measured = (last - first) / crossings;
  EXPECT_TRUE(close_rel(std::string(label) + ": oscillation period [s] vs 2 pi/omega", T,
                        measured, 2e-3));
  // velocity Verlet: the energy error oscillates with amplitude ~ (omega dt)^2/8 = 3e-5
  EXPECT_LT(emax, 3e-4) << label << ": relative energy deviation " << emax;
}

} // namespace

TEST(FrictionVerlet, RollingOscillationConservesEnergyAndHasPredictedFrequency)
{
  TwoGrains t(only(Silica().options(), true, false, false));
  // xi = R (n_i + n_j); M_i = -k_r R n_i x xi: omega^2 = k_r R^2 (1/I_i + 1/I_j)
  const double omega = std::sqrt(t.p.kr * t.p.R * t.p.R * (1.0 / t.I[0] + 1.0 / t.I[1]));
  // zero angular momentum, amplitude 0.5 xi_crit: xi_dot = R |w_i - w_j|
  const double rate = 0.5 * t.p.xi_crit * omega / t.p.R;
  const double wi = rate * t.I[1] / (t.I[0] + t.I[1]);
  t.w[0][0] = wi;
  t.w[1][0] = -(rate - wi);
  t.forces();
  oscillate(t, omega, [](const TwoGrains &g) {
    fr::Displacements s = fr::pair_displacements(g.rec, g.nc, g.r[0], g.r[1], g.p.R);
    return s.xi[1];
  }, "rolling");
}

TEST(FrictionVerlet, SlidingOscillationConservesEnergyAndHasPredictedFrequency)
{
  TwoGrains t(only(Silica().options(), false, true, false));
  // zeta = y + r_i th_i + r_j th_j: omega^2 = k_s (1/mu + r_i^2/I_i + r_j^2/I_j)
  const double mu = t.m[0] * t.m[1] / (t.m[0] + t.m[1]);
  const double omega = std::sqrt(
      t.p.ks * (1.0 / mu + t.r[0] * t.r[0] / t.I[0] + t.r[1] * t.r[1] / t.I[1]));
  const double vrel = 0.5 * t.p.zeta_crit * omega; // amplitude 0.5 zeta_crit
  t.v[0][1] = vrel * t.m[1] / (t.m[0] + t.m[1]);
  t.v[1][1] = -vrel * t.m[0] / (t.m[0] + t.m[1]);
  t.forces();
  oscillate(t, omega, [](const TwoGrains &g) {
    fr::Displacements s = fr::pair_displacements(g.rec, g.nc, g.r[0], g.r[1], g.p.R);
    return s.zeta[1];
  }, "sliding");
}

TEST(FrictionVerlet, TwistingOscillationConservesEnergyAndHasPredictedFrequency)
{
  TwoGrains t(only(Silica().options(), false, false, true));
  // phi_ddot = -k_t (1/I_i + 1/I_j) phi
  const double omega = std::sqrt(t.p.kt * (1.0 / t.I[0] + 1.0 / t.I[1]));
  const double rate = 0.5 * t.p.phi_crit * omega;
  const double wi = rate * t.I[1] / (t.I[0] + t.I[1]);
  t.w[0][2] = wi;
  t.w[1][2] = -(rate - wi);
  t.forces();
  oscillate(t, omega, [](const TwoGrains &g) { return g.rec[fr::PHI]; }, "twisting");
}

TEST(FrictionVerlet, AllDofsCoupledConserveEnergy)
{
  TwoGrains t(Silica().options());
  const double mu = t.m[0] * t.m[1] / (t.m[0] + t.m[1]);
  const double omega = std::sqrt(
      t.p.ks * (1.0 / mu + t.r[0] * t.r[0] / t.I[0] + t.r[1] * t.r[1] / t.I[1]));
  const double omega_r = std::sqrt(t.p.kr * t.p.R * t.p.R * (1.0 / t.I[0] + 1.0 / t.I[1]));
  const double omega_t = std::sqrt(t.p.kt * (1.0 / t.I[0] + 1.0 / t.I[1]));
  // each mode at about a fifth of its critical amplitude (rotations also drive sliding)
  t.v[0][1] = 0.1 * t.p.zeta_crit * omega;
  t.w[0][0] = 0.2 * t.p.xi_crit * omega_r / t.p.R;
  t.w[1][1] = std::min(0.2 * t.p.xi_crit * omega_r / t.p.R, 0.1 * t.p.zeta_crit * omega / t.r[1]);
  t.w[0][2] = 0.2 * t.p.phi_crit * omega_t;
  t.forces();
  const double dt = 2.0 * PI / omega / 400.0;
  const double e0 = t.energy();
  double emax = 0.0;
  for (int n = 0; n < 4000; ++n) {
    t.step(dt);
    emax = std::max(emax, std::fabs(t.energy() - e0) / e0);
  }
  EXPECT_EQ(t.events, 0) << "coupled oscillation became inelastic";
  EXPECT_LT(emax, 3e-4) << "coupled oscillation: relative energy deviation " << emax;
}

// Beyond critical under velocity Verlet: the losses of the inelastic events are the work the
// integrator's forces did (friction::event_loss), so kinetic + stored + dissipated energy
// stays the starting energy to second order in dt. Booking the springs' energy drop instead
// (the scheme before issue 16) gains k (x_t - x_c)(x_t - x_o)/2 per event, first order in dt:
// the closure would halve, not quarter, with dt.
namespace {

double inelastic_closure(const fr::Options &o, double amplitude, int steps_per_period,
                         int *events_out)
{
  TwoGrains t(o);
  const double mu = t.m[0] * t.m[1] / (t.m[0] + t.m[1]);
  const double omega = std::sqrt(
      t.p.ks * (1.0 / mu + t.r[0] * t.r[0] / t.I[0] + t.r[1] * t.r[1] / t.I[1]));
  const double omega_r = std::sqrt(t.p.kr * t.p.R * t.p.R * (1.0 / t.I[0] + 1.0 / t.I[1]));
  const double omega_t = std::sqrt(t.p.kt * (1.0 / t.I[0] + 1.0 / t.I[1]));
  // `amplitude` times the critical amplitude of each mode: sliding, rolling and twisting run
  // into their limits, slide or roll at them and oscillate back, again and again
  t.v[0][1] = amplitude * t.p.zeta_crit * omega;
  t.v[0][0] = -0.7 * amplitude * t.p.zeta_crit * omega; // a sliding direction that turns
  t.w[0][0] = amplitude * t.p.xi_crit * omega_r / t.p.R;
  t.w[0][2] = amplitude * t.p.phi_crit * omega_t;
  t.forces();
  const double e0 = t.energy();
  const double dt = 2.0 * PI / omega / steps_per_period;
  double worst = 0.0;
  for (int n = 0; n < 8 * steps_per_period; ++n) {
    t.step(dt);
    worst = std::max(worst, std::fabs(t.energy() + t.dissipated - e0) / e0);
  }
  EXPECT_GT(t.dissipated, 0.05 * e0) << "the inelastic events must matter";
  *events_out = t.events;
  return worst;
}

} // namespace

TEST(FrictionVerlet, InelasticEventsCloseTheBudgetToSecondOrder)
{
  for (const char *dofs : {"slide", "all"}) {
    const bool all = std::string(dofs) == "all";
    const fr::Options o = all ? Silica().options() : only(Silica().options(), false, true, false);
    double c[3];
    int ev = 0;
    const int spp[3] = {25, 50, 100};
    for (int k = 0; k < 3; ++k) c[k] = inelastic_closure(o, 6.0, spp[k], &ev);
    EXPECT_TRUE(ev & fr::EVENT_SLIDE) << dofs << ": no sliding event";
    if (all) EXPECT_EQ(ev, fr::EVENT_SLIDE | fr::EVENT_ROLL | fr::EVENT_TWIST) << dofs;
    // second order: 4x per halving (the first-order scheme gave 2x); with the VV shadow
    // energy's own oscillation (~(omega dt)^2/8) the ratio is 3.3-4.5 here
    std::cout << dofs << ": closures at T/25, T/50, T/100: " << c[0] << " " << c[1] << " "
              << c[2] << "\n";
    EXPECT_GT(c[0] / c[1], 3.0) << dofs << ": closures " << c[0] << " " << c[1] << " " << c[2];
    EXPECT_GT(c[1] / c[2], 3.0) << dofs << ": closures " << c[0] << " " << c[1] << " " << c[2];
    EXPECT_LT(c[2], 2e-3) << dofs << ": closure at T/100";
  }
}

// ---- beyond critical: plateau, critical length after the update, dissipation -----------------

namespace {

struct Prescribed {
  double dissipated[3] = {0, 0, 0};
  int events = 0;
  fr::Result last;
};

void no_update(const double *, double *, double *) {}

// Rotates grains i and j with prescribed angular velocities for n steps of dt (positions
// fixed); update(rec, wi, wj) may adjust them before each step.
template <class Update>
Prescribed drive(const fr::Params &p, const Silica &s, double *rec, const double *nc, double d,
                 const double *wi0, const double *wj0, double dt, int n, Update update)
{
  Prescribed out;
  fr::Result r;
  double wi[3] = {wi0[0], wi0[1], wi0[2]}, wj[3] = {wj0[0], wj0[1], wj0[2]};
  for (int step = 0; step < n; ++step) {
    update(rec, wi, wj);
    fr::rotate_pair(p, rec, nc, wi, wj, dt);
    out.events |= fr::evaluate_pair(p, rec, nc, d, s.ri, s.rj, s.scales().a0, r);
    for (int c = 0; c < 3; ++c) out.dissipated[c] += r.dissipated[c];
  }
  out.last = r;
  return out;
}

Prescribed drive(const fr::Params &p, const Silica &s, double *rec, const double *nc, double d,
                 const double *wi, const double *wj, double dt, int n)
{
  return drive(p, s, rec, nc, d, wi, wj, dt, n, no_update);
}

} // namespace

TEST(FrictionInelastic, RollingPlateauCriticalLengthAndDissipation)
{
  Silica s;
  const fr::Params p = s.params(); // all dofs on: rolling must not cause sliding
  const double nc[3] = {0, 0, 1}, d = s.ri + s.rj - s.scales().delta0;
  double rec[NREC] = {};
  fr::init_pair(rec, nc);
  // pure rolling about e_x: d zeta/dt = 0, i.e. the tangential part of
  // r_i w_i x n_i - r_j w_j x n_j vanishes: w_j,x = w_i,x (r_i n_i.n_c)/(r_j n_j.n_c)
  // (= -w_i,x r_i/r_j to first order); the rolling displacement is s = r_i th_i.
  const double dist = PI / 2.0 * p.R; // the distance of E_roll (Dominik & Tielens 1997)
  const int n = 20000;
  const double dt = 1.0, wx = dist / s.ri / (n * dt);
  const double wi[3] = {wx, 0, 0}, wj[3] = {-wx * s.ri / s.rj, 0, 0};
  const double ri = s.ri, rj = s.rj;
  const Prescribed pr = drive(p, s, rec, nc, d, wi, wj, dt, n,
                              [&](const double *r, double *w_i, double *w_j) {
                                w_j[0] = w_i[0] * ri * fr::dot(r + fr::NI, nc) /
                                         (rj * fr::dot(r + fr::NJ, nc));
                              });
  EXPECT_TRUE(pr.events & fr::EVENT_ROLL) << "no rolling event over a roll of pi R/2";
  EXPECT_FALSE(pr.events & fr::EVENT_SLIDE) << "pure rolling caused sliding";
  const fr::Displacements sd = fr::pair_displacements(rec, nc, s.ri, s.rj, p.R);
  EXPECT_TRUE(close_rel("|xi| after the update vs xi_crit", p.xi_crit, norm(sd.xi), 1e-12));
  // the discrete no-slip prescription leaves an O(dt) residue of zeta
  const double z = norm(sd.zeta);
  EXPECT_LT(z, 1e-3 * p.zeta_crit) << "rolling built up zeta";
  // plateau: |M_i| = k_r R |n_i x xi| = k_r R xi_crit up to the angle of n_i with xi
  // (relative 1e-4), plus the sliding torque r k_s |zeta| of that residue
  const double mr = p.kr * p.R * p.xi_crit;
  EXPECT_TRUE(close("rolling plateau torque on i [N m]", mr, norm(pr.last.ti),
                    1e-4 * mr + s.ri * p.ks * z));
  EXPECT_TRUE(close("rolling plateau torque on j [N m]", mr, norm(pr.last.tj),
                    1e-4 * mr + s.rj * p.ks * z));
  // analytic: plastic rolling over (s - xi_crit) at the moment k_r xi_crit
  const double expected = p.kr * p.xi_crit * (dist - p.xi_crit);
  EXPECT_TRUE(close_rel("rolling dissipation [J] vs k_r xi_c (s - xi_c)", expected,
                        pr.dissipated[fr::ROLL], 0.02));
  const double eroll = 6.0 * PI * PI * s.gm.gamma * p.R * p.xi_crit; // doc 4
  EXPECT_TRUE(close_rel("rolling dissipation [J] vs E_roll - k_r xi_c^2", eroll - p.kr *
                        p.xi_crit * p.xi_crit, pr.dissipated[fr::ROLL], 0.02));
  EXPECT_EQ(pr.dissipated[fr::SLIDE], 0.0);
}

TEST(FrictionInelastic, SlidingPlateauCriticalLengthAndDissipation)
{
  Silica s;
  const fr::Params p = s.params();
  const double nc[3] = {0, 0, 1}, d = s.ri + s.rj - s.scales().delta0;
  double rec[NREC] = {};
  fr::init_pair(rec, nc);
  // pure sliding: th_i = th_j (xi unchanged), zeta = (r_i + r_j) th
  const double dist = 20.0 * p.zeta_crit;
  const int n = 4000;
  const double dt = 1.0, wx = dist / (s.ri + s.rj) / (n * dt);
  const double wi[3] = {wx, 0, 0}, wj[3] = {wx, 0, 0};
  const Prescribed pr = drive(p, s, rec, nc, d, wi, wj, dt, n);
  EXPECT_TRUE(pr.events & fr::EVENT_SLIDE) << "no sliding event over 20 zeta_crit";
  EXPECT_FALSE(pr.events & fr::EVENT_ROLL) << "pure sliding caused rolling";
  const fr::Displacements sd = fr::pair_displacements(rec, nc, s.ri, s.rj, p.R);
  EXPECT_TRUE(close_rel("|zeta| after the update vs zeta_crit", p.zeta_crit, norm(sd.zeta),
                        1e-12));
  // plateau force: k_s ((r_i + r_j - zeta0.n_c)/d) zeta_crit, the factor is (r_i+r_j)/d
  EXPECT_TRUE(close_rel("sliding plateau force [N]",
                        p.ks * p.zeta_crit * (s.ri + s.rj) / d, norm(pr.last.f), 1e-4));
  EXPECT_TRUE(close_rel("sliding plateau torque on i [N m]", s.ri * p.ks * p.zeta_crit,
                        norm(pr.last.ti), 1e-4));
  EXPECT_TRUE(close_rel("sliding plateau torque on j [N m]", s.rj * p.ks * p.zeta_crit,
                        norm(pr.last.tj), 1e-4));
  const double expected = p.ks * p.zeta_crit * (dist - p.zeta_crit);
  EXPECT_TRUE(close_rel("sliding dissipation [J] vs k_s zeta_c (s - zeta_c)", expected,
                        pr.dissipated[fr::SLIDE], 0.02));
}

TEST(FrictionInelastic, TwistingPlateauAndDissipationInBothDirections)
{
  Silica s;
  const fr::Params p = s.params();
  const double nc[3] = {0, 0, 1}, d = s.ri + s.rj;
  for (double sign : {1.0, -1.0}) {
    double rec[NREC] = {};
    fr::init_pair(rec, nc);
    const double total_angle = 4.0 * p.phi_crit;
    const int n = 4000;
    const double wz = sign * total_angle / n;
    const double wi[3] = {0, 0, 0.5 * wz}, wj[3] = {0, 0, -0.5 * wz};
    const Prescribed pr = drive(p, s, rec, nc, d, wi, wj, 1.0, n);
    const std::string dir = sign > 0 ? " (positive)" : " (negative)";
    EXPECT_TRUE(pr.events & fr::EVENT_TWIST) << "no twisting event" << dir;
    EXPECT_TRUE(close("phi after the update" + dir, sign * p.phi_crit, rec[fr::PHI], 1e-15));
    EXPECT_TRUE(close_rel("twisting plateau torque M_i.n_c" + dir, -sign * p.kt * p.phi_crit,
                          pr.last.ti[2], 1e-12));
    EXPECT_TRUE(close_rel("twisting plateau torque M_j.n_c" + dir, sign * p.kt * p.phi_crit,
                          pr.last.tj[2], 1e-12));
    const double expected = p.kt * p.phi_crit * (total_angle - p.phi_crit);
    EXPECT_TRUE(close_rel("twisting dissipation [J]" + dir, expected, pr.dissipated[fr::TWIST],
                          0.02));
    EXPECT_FALSE(pr.events & (fr::EVENT_ROLL | fr::EVENT_SLIDE)) << "twisting rolled/slid" << dir;
  }
  // reversal: +3 phi_c, then -6 phi_c: elastic over 2 phi_c, plastic over 4 phi_c more
  double rec[NREC] = {};
  fr::init_pair(rec, nc);
  const int n = 6000;
  const double w1[3] = {0, 0, 3.0 * p.phi_crit / n}, w2[3] = {0, 0, -6.0 * p.phi_crit / n};
  const double zero[3] = {0, 0, 0};
  const Prescribed a = drive(p, s, rec, nc, d, w1, zero, 1.0, n);
  const Prescribed b = drive(p, s, rec, nc, d, w2, zero, 1.0, n);
  EXPECT_TRUE(close("phi after reversal", -p.phi_crit, rec[fr::PHI], 1e-15));
  EXPECT_TRUE(close_rel("twisting dissipation over +3, -6 phi_c [J]",
                        6.0 * p.kt * p.phi_crit * p.phi_crit,
                        a.dissipated[fr::TWIST] + b.dissipated[fr::TWIST], 0.02));
  // a single event: the exact energy drop
  // (the previous evaluation saw this state: the exact drop, 2 - 1/2)
  fr::init_pair(rec, nc);
  rec[fr::PHI] = -2.0 * p.phi_crit;
  seen(p, rec, nc, s.ri, s.rj, s.scales().a0);
  fr::Result r;
  fr::evaluate_pair(p, rec, nc, d, s.ri, s.rj, s.scales().a0, r);
  EXPECT_TRUE(close("phi clamped from -2 phi_c", -p.phi_crit, rec[fr::PHI], 0.0));
  EXPECT_TRUE(close_rel("energy of one twisting event", 1.5 * p.kt * p.phi_crit * p.phi_crit,
                        r.dissipated[fr::TWIST], 1e-14));
  // one step from rest (u_prev = 0) to -2 phi_c: the torque went 0 -> k_t phi_c, the grains
  // did k_t phi_c (2 phi_c)/2 of work, 1/2 k_t phi_c^2 of it is stored: the loss is
  // 1/2 k_t phi_c^2 (event_loss), not the drop 3/2 k_t phi_c^2 of the old booking
  fr::init_pair(rec, nc);
  rec[fr::PHI] = -2.0 * p.phi_crit;
  fr::evaluate_pair(p, rec, nc, d, s.ri, s.rj, s.scales().a0, r);
  EXPECT_TRUE(close_rel("loss of a twisting event one step from rest",
                        0.5 * p.kt * p.phi_crit * p.phi_crit, r.dissipated[fr::TWIST], 1e-14));
  EXPECT_TRUE(close_rel("the record keeps the springs' energies for the next event",
                        0.5 * p.kt * p.phi_crit * p.phi_crit, rec[fr::UT + fr::TWIST], 1e-14));
}

TEST(FrictionInelastic, EventDissipationIsExactEnergyDrop)
{
  Silica s;
  const fr::Params p = s.params();
  std::mt19937 gen(7);
  for (int trial = 0; trial < 20; ++trial) {
    PairState st = random_state(s, p, gen, 1.0 + 0.1 * trial); // beyond critical
    double u0[3], u1[3];
    fr::energy_pair(p, st.rec, st.nc, s.ri, s.rj, s.scales().a0, u0);
    // the previous evaluation saw this state (no motion since): each event's loss is the
    // exact drop of its spring (event_loss with u_prev = u_trial); the rolling event, which
    // follows the sliding one, starts from the energy the slide left (changed at second
    // order), so the sum is the total drop to that order (1e-7 here), not to round-off
    for (int c = 0; c < 3; ++c) st.rec[fr::UT + c] = u0[c];
    fr::Result r;
    const int ev = fr::evaluate_pair(p, st.rec, st.nc, st.d, s.ri, s.rj, s.scales().a0, r);
    fr::energy_pair(p, st.rec, st.nc, s.ri, s.rj, s.scales().a0, u1);
    if (trial > 0) {
      EXPECT_EQ(ev, fr::EVENT_ROLL | fr::EVENT_SLIDE | fr::EVENT_TWIST) << "trial " << trial;
    }
    EXPECT_TRUE(close_rel("energy before = stored after + dissipated (trial " +
                              std::to_string(trial) + ")",
                          total(u0), total(u1) + total(r.dissipated), 1e-7));
    EXPECT_TRUE(close_rel("twisting loss = its exact drop (trial " + std::to_string(trial) +
                              ")", u0[fr::TWIST] - u1[fr::TWIST], r.dissipated[fr::TWIST],
                          1e-12));
    for (int c = 0; c < 3; ++c)
      EXPECT_TRUE(close_rel("returned elastic energy channel " + std::to_string(c), u1[c],
                            r.u[c], 1e-14));
    const fr::Displacements sd = fr::pair_displacements(st.rec, st.nc, s.ri, s.rj, p.R);
    if (ev & fr::EVENT_ROLL) {
      EXPECT_TRUE(close_rel("|xi| after the update", p.xi_crit, norm(sd.xi), 1e-12));
    }
    if (ev & fr::EVENT_SLIDE) {
      EXPECT_TRUE(close_rel("|zeta| after the update", p.zeta_crit, norm(sd.zeta), 1e-12));
    }
    // the update is idempotent: a second evaluation finds nothing to do
    fr::Result r2;
    EXPECT_EQ(fr::evaluate_pair(p, st.rec, st.nc, st.d, s.ri, s.rj, s.scales().a0, r2), 0)
        << "second evaluation of an updated contact was inelastic again (trial " << trial << ")";
  }
}

// ---- unequal radii: the corrections do not mix ------------------------------------------------

TEST(FrictionInelastic, UnequalRadiiRollingKeepsZetaSlidingKeepsXi)
{
  Silica s;
  s.ri = 0.8e-6;
  s.rj = 0.2e-6;
  const fr::Params p = s.params();
  double nc[3] = {0.3, -0.4, 0.866}, z[3], x[3];
  const double nn = norm(nc);
  for (double &c : nc) c /= nn;
  double gz[3] = {1, 0.2, 0}, gx[3] = {0.1, 1, 0.3};
  perpendicular(nc, gz);
  perpendicular(nc, gx);
  const double d = s.ri + s.rj;
  // rolling event: xi = 1.7 xi_c, zeta = 0.5 zeta_c (not parallel)
  {
    double rec[NREC] = {};
    for (int k = 0; k < 3; ++k) {
      z[k] = 0.5 * p.zeta_crit * gz[k];
      x[k] = 1.7 * p.xi_crit * gx[k];
    }
    make_record(nc, s.ri, s.rj, z, x, 0.0, rec);
    seen(p, rec, nc, s.ri, s.rj, s.scales().a0);
    const fr::Displacements before = fr::pair_displacements(rec, nc, s.ri, s.rj, p.R);
    fr::Result r;
    EXPECT_EQ(fr::evaluate_pair(p, rec, nc, d, s.ri, s.rj, s.scales().a0, r), fr::EVENT_ROLL);
    const fr::Displacements after = fr::pair_displacements(rec, nc, s.ri, s.rj, p.R);
    for (int k = 0; k < 3; ++k)
      EXPECT_TRUE(close("zeta component " + std::to_string(k) + " across a rolling event",
                        before.zeta[k], after.zeta[k], 1e-10 * p.zeta_crit));
    EXPECT_TRUE(close_rel("|xi| after rolling event", p.xi_crit, norm(after.xi), 1e-12));
    double tb[3], ta[3];
    tangential(before.xi, nc, tb);
    tangential(after.xi, nc, ta);
    double c[3];
    fr::cross(tb, ta, c);
    EXPECT_LT(norm(c), 1e-12 * norm(tb) * norm(ta)) << "rolling event turned xi_t";
    EXPECT_EQ(r.dissipated[fr::SLIDE], 0.0);
    EXPECT_TRUE(close_rel("rolling event energy", 0.5 * p.kr *
                          (fr::dot(before.xi, before.xi) - p.xi_crit * p.xi_crit),
                          r.dissipated[fr::ROLL], 1e-9));
  }
  // sliding event: zeta = 2.5 zeta_c, xi = 0.8 xi_c
  {
    double rec[NREC] = {};
    for (int k = 0; k < 3; ++k) {
      z[k] = 2.5 * p.zeta_crit * gz[k];
      x[k] = 0.8 * p.xi_crit * gx[k];
    }
    make_record(nc, s.ri, s.rj, z, x, 0.0, rec);
    const fr::Displacements before = fr::pair_displacements(rec, nc, s.ri, s.rj, p.R);
    fr::Result r;
    EXPECT_EQ(fr::evaluate_pair(p, rec, nc, d, s.ri, s.rj, s.scales().a0, r), fr::EVENT_SLIDE);
    const fr::Displacements after = fr::pair_displacements(rec, nc, s.ri, s.rj, p.R);
    double tb[3], ta[3];
    tangential(before.xi, nc, tb);
    tangential(after.xi, nc, ta);
    for (int k = 0; k < 3; ++k)
      EXPECT_TRUE(close("tangential xi component " + std::to_string(k) + " across sliding",
                        tb[k], ta[k], 1e-10 * p.xi_crit));
    // the normal part of xi is second order: |xi| changes by less than 1e-6 of itself
    EXPECT_TRUE(close_rel("|xi| across a sliding event", norm(before.xi), norm(after.xi), 1e-6));
    EXPECT_TRUE(close_rel("|zeta| after sliding event", p.zeta_crit, norm(after.zeta), 1e-12));
    double c[3];
    fr::cross(before.zeta, after.zeta, c);
    EXPECT_LT(norm(c), 1e-10 * norm(before.zeta) * norm(after.zeta)) << "sliding turned zeta";
  }
}

// ---- symmetry and conservation ----------------------------------------------------------------

TEST(FrictionSymmetry, SwappingIAndJMirrorsForcesAndTorques)
{
  Silica s;
  const fr::Params p = s.params();
  std::mt19937 gen(11);
  for (double frac : {0.5, 1.5}) { // elastic, and with all three events
    for (int trial = 0; trial < 5; ++trial) {
      PairState st = random_state(s, p, gen, frac);
      double a[NREC] = {}, b[NREC] = {}, nb[3];
      for (int k = 0; k < 7; ++k) a[k] = st.rec[k];
      for (int k = 0; k < 3; ++k) {
        b[fr::NI + k] = st.rec[fr::NJ + k]; // swap, never negate
        b[fr::NJ + k] = st.rec[fr::NI + k];
        nb[k] = -st.nc[k];
      }
      b[fr::PHI] = st.rec[fr::PHI];
      fr::Result ra, rb;
      const double a0 = s.scales().a0;
      const int ea = fr::evaluate_pair(p, a, st.nc, st.d, s.ri, s.rj, a0, ra);
      const int eb = fr::evaluate_pair(p, b, nb, st.d, s.rj, s.ri, a0, rb);
      const std::string tag = " (|disp| = " + std::to_string(frac) + " crit)";
      EXPECT_EQ(ea, eb) << "events differ when seen from j" << tag;
      const double fs = norm(ra.f) + p.ks * p.zeta_crit, ts = norm(ra.ti) + norm(ra.tj);
      for (int k = 0; k < 3; ++k) {
        EXPECT_TRUE(close("force on j = -force on i, comp " + std::to_string(k) + tag, -ra.f[k],
                          rb.f[k], 1e-12 * fs));
        EXPECT_TRUE(close("torque on i seen from j, comp " + std::to_string(k) + tag, ra.ti[k],
                          rb.tj[k], 1e-12 * ts));
        EXPECT_TRUE(close("torque on j seen from j, comp " + std::to_string(k) + tag, ra.tj[k],
                          rb.ti[k], 1e-12 * ts));
        EXPECT_TRUE(close("updated n_i = swapped n_j, comp " + std::to_string(k) + tag,
                          a[fr::NI + k], b[fr::NJ + k], 1e-14));
        EXPECT_TRUE(close("updated n_j = swapped n_i, comp " + std::to_string(k) + tag,
                          a[fr::NJ + k], b[fr::NI + k], 1e-14));
      }
      EXPECT_TRUE(close("phi seen from j" + tag, a[fr::PHI], b[fr::PHI], 0.0));
      for (int c = 0; c < 3; ++c) {
        EXPECT_TRUE(close_rel("elastic energy channel " + std::to_string(c) + tag, ra.u[c],
                              rb.u[c], 1e-12));
        EXPECT_TRUE(close("dissipated channel " + std::to_string(c) + tag, ra.dissipated[c],
                          rb.dissipated[c], 1e-10 * (total(ra.dissipated) + 1e-300)));
      }
    }
  }
}

TEST(FrictionSymmetry, MomentumAndAngularMomentumBalance)
{
  Silica s;
  const fr::Params p = s.params();
  std::mt19937 gen(5);
  for (double frac : {0.7, 2.0}) {
    for (int trial = 0; trial < 10; ++trial) {
      PairState st = random_state(s, p, gen, frac);
      fr::Result r;
      fr::evaluate_pair(p, st.rec, st.nc, st.d, s.ri, s.rj, s.scales().a0, r);
      // forces: i gets f, j gets -f by construction; total torque about the origin and
      // about an arbitrary point q must vanish: (x_i - q) x f + (x_j - q) x (-f) + M_i + M_j
      const double q[3] = {3e-6, -1e-6, 2e-6};
      for (const double *o : {static_cast<const double *>(nullptr), q}) {
        double ai[3], aj[3], ci[3], cj[3], L[3];
        for (int k = 0; k < 3; ++k) {
          ai[k] = st.xi[k] - (o ? o[k] : 0.0);
          aj[k] = st.xj[k] - (o ? o[k] : 0.0);
        }
        fr::cross(ai, r.f, ci);
        fr::cross(aj, r.f, cj);
        const double scale = (norm(ai) + norm(aj)) * norm(r.f) + norm(r.ti) + norm(r.tj);
        for (int k = 0; k < 3; ++k) {
          L[k] = ci[k] - cj[k] + r.ti[k] + r.tj[k];
          EXPECT_TRUE(close(std::string("total torque component ") + std::to_string(k) +
                                (o ? " about q" : " about the origin"),
                            0.0, L[k], 1e-12 * scale));
        }
      }
    }
  }
}

// ---- wall ----------------------------------------------------------------------------------

namespace {

struct WallSetup {
  Silica s;
  fr::Params p;
  double nw[3] = {0, 0, 1};
  explicit WallSetup(const fr::Options &o)
      : p(fr::make_params(s.mm, jkr::scales(s.mm.jkr, s.ri), o))
  {
  }
  double a0() const { return jkr::scales(s.mm.jkr, s.ri).a0; }
  double energy(const double *x, const double *rec) const
  {
    double r[NREC] = {};
    for (int k = 0; k < 7; ++k) r[k] = rec[k];
    fr::Result res;
    EXPECT_EQ(fr::evaluate_wall(p, r, x, nw, s.ri, a0(), res), 0);
    return total(res.u);
  }
};

} // namespace

TEST(FrictionWall, ElasticForceAndTorqueAreMinusGradient)
{
  WallSetup w(Silica().options());
  const double ri = w.s.ri;
  double x[3] = {1e-6, -2e-6, ri - 1e-9}, rec[NREC] = {};
  fr::init_wall(rec, x, w.nw, ri);
  // tilt the pointer (rolling and twisting), then place the grain so that zeta is
  // (0.4, -0.3, 0) zeta_crit: an elastic state with all three displacements
  const double tilt[3] = {0.5 * w.p.xi_crit / ri, 0.3 * w.p.xi_crit / ri, 0.4 * w.p.phi_crit};
  fr::rotate_wall(w.p, rec, w.nw, tilt, 1.0);
  const fr::Displacements s0 = fr::wall_displacements(rec, x, w.nw, ri);
  x[0] += 0.4 * w.p.zeta_crit - s0.zeta[0];
  x[1] += -0.3 * w.p.zeta_crit - s0.zeta[1];
  fr::Result res;
  double rc[NREC] = {};
  for (int k = 0; k < 7; ++k) rc[k] = rec[k];
  EXPECT_EQ(fr::evaluate_wall(w.p, rc, x, w.nw, ri, w.a0(), res), 0);
  const double h = 1e-12, eps = 1e-5;
  const double fscale = w.p.ks * w.p.zeta_crit;
  const double tscale = ri * fscale + w.p.kr * ri * w.p.xi_crit + w.p.kt * w.p.phi_crit;
  for (int k = 0; k < 3; ++k) {
    double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
    xp[k] += h;
    xm[k] -= h;
    const double fnum = -(w.energy(xp, rec) - w.energy(xm, rec)) / (2.0 * h);
    EXPECT_TRUE(close("wall: force, -dU/dx component " + std::to_string(k), fnum, res.f[k],
                      1e-6 * fscale));
    double up[NREC] = {}, um[NREC] = {}, om[3] = {0, 0, 0};
    for (int m = 0; m < 7; ++m) up[m] = um[m] = rec[m];
    om[k] = eps;
    fr::rotate_wall(w.p, up, w.nw, om, 1.0);
    om[k] = -eps;
    fr::rotate_wall(w.p, um, w.nw, om, 1.0);
    const double tnum = -(w.energy(x, up) - w.energy(x, um)) / (2.0 * eps);
    EXPECT_TRUE(close("wall: torque, -dU/d(angle) about axis " + std::to_string(k), tnum,
                      res.ti[k], 1e-6 * tscale));
  }
}

TEST(FrictionWall, SlidingAlongAMovingWallPlateausAndDissipates)
{
  WallSetup w(Silica().options());
  const double ri = w.s.ri;
  // wall moving at constant velocity vw; the grain is dragged at vg: in the wall's frame the
  // grain centre moves at vg - vw. The anchor is a point of the wall's frame.
  const double vw[3] = {3.0, -1.0, 0.0}, vg[3] = {3.0 + 1e-3, -1.0, 0.0};
  double xlab[3] = {0, 0, ri - 1e-9}, xwall[3] = {5e-6, 0, 0}, x[3], rec[NREC] = {};
  for (int k = 0; k < 3; ++k) x[k] = xlab[k] - xwall[k];
  fr::init_wall(rec, x, w.nw, ri);
  const double dist = 20.0 * w.p.zeta_crit;
  const int n = 4000;
  const double dt = dist / 1e-3 / n;
  double diss = 0.0;
  fr::Result r;
  int ev = 0;
  for (int i = 0; i < n; ++i) {
    axpy(xlab, dt, vg);
    axpy(xwall, dt, vw);
    for (int k = 0; k < 3; ++k) x[k] = xlab[k] - xwall[k];
    ev |= fr::evaluate_wall(w.p, rec, x, w.nw, ri, w.a0(), r);
    diss += r.dissipated[fr::SLIDE];
  }
  EXPECT_EQ(ev, fr::EVENT_SLIDE) << "sliding on a wall: only sliding events expected";
  const fr::Displacements sd = fr::wall_displacements(rec, x, w.nw, ri);
  EXPECT_TRUE(close_rel("wall: |zeta| after the update", w.p.zeta_crit, norm(sd.zeta), 1e-12));
  EXPECT_TRUE(close_rel("wall: sliding plateau force [N]", w.p.ks * w.p.zeta_crit, norm(r.f),
                        1e-12));
  EXPECT_TRUE(close("wall: plateau force along -x", -w.p.ks * w.p.zeta_crit, r.f[0],
                    1e-6 * w.p.ks * w.p.zeta_crit));
  EXPECT_TRUE(close_rel("wall: sliding dissipation [J]",
                        w.p.ks * w.p.zeta_crit * (dist - w.p.zeta_crit), diss, 0.02));
}

TEST(FrictionWall, RollingWithoutSlipKeepsZetaAndDissipates)
{
  WallSetup w(Silica().options());
  const double ri = w.s.ri;
  double x[3] = {0, 0, ri - 1e-9}, rec[NREC] = {};
  fr::init_wall(rec, x, w.nw, ri);
  // rolling without slip: v = -w x (r_i n_i) keeps the grain's contact point at rest on the
  // wall (v = r_i w x n_w to first order)
  const double dist = 30.0 * w.p.xi_crit;
  const int n = 6000;
  const double dt = 1.0, wy = dist / ri / n;
  const double om[3] = {0, wy, 0};
  double diss[3] = {0, 0, 0};
  fr::Result r;
  int ev = 0;
  for (int i = 0; i < n; ++i) {
    double v[3];
    fr::cross(rec + fr::NI, om, v);
    axpy(x, dt * ri, v);
    fr::rotate_wall(w.p, rec, w.nw, om, dt);
    ev |= fr::evaluate_wall(w.p, rec, x, w.nw, ri, w.a0(), r);
    for (int c = 0; c < 3; ++c) diss[c] += r.dissipated[c];
  }
  EXPECT_EQ(ev, fr::EVENT_ROLL) << "rolling on a wall: only rolling events expected";
  const fr::Displacements sd = fr::wall_displacements(rec, x, w.nw, ri);
  EXPECT_TRUE(close_rel("wall: |xi| after the update", w.p.xi_crit, norm(sd.xi), 1e-12));
  // the discrete no-slip prescription leaves an O(dt) residue of zeta
  const double z = norm(sd.zeta);
  EXPECT_LT(z, 1e-3 * w.p.zeta_crit) << "rolling without slip built up zeta";
  const double mr = w.p.kr * ri * w.p.xi_crit;
  EXPECT_TRUE(close("wall: rolling plateau torque [N m]", mr, norm(r.ti),
                    1e-4 * mr + ri * w.p.ks * z));
  EXPECT_TRUE(close_rel("wall: rolling dissipation [J]",
                        w.p.kr * w.p.xi_crit * (dist - w.p.xi_crit), diss[fr::ROLL], 0.02));
  EXPECT_EQ(diss[fr::SLIDE], 0.0);
}

TEST(FrictionWall, TwistingLimitBothSigns)
{
  WallSetup w(Silica().options());
  const double ri = w.s.ri;
  double x[3] = {0, 0, ri}, rec[NREC] = {};
  for (double sign : {1.0, -1.0}) {
    fr::init_wall(rec, x, w.nw, ri);
    const double om[3] = {0, 0, sign * 3.0 * w.p.phi_crit};
    fr::rotate_wall(w.p, rec, w.nw, om, 1.0);
    fr::Result r;
    EXPECT_EQ(fr::evaluate_wall(w.p, rec, x, w.nw, ri, w.a0(), r), fr::EVENT_TWIST);
    EXPECT_TRUE(close("wall: phi after the limit", sign * w.p.phi_crit, rec[fr::PHI], 0.0));
    EXPECT_TRUE(close_rel("wall: twisting torque", -sign * w.p.kt * w.p.phi_crit, r.ti[2],
                          1e-14));
    // from rest (u_prev = 0) to 3 phi_c in one step: torque 0 -> k_t phi_c, work
    // 3/2 k_t phi_c^2, stored 1/2: loss k_t phi_c^2 (event_loss; the drop would be 4)
    EXPECT_TRUE(close_rel("wall: twisting event energy", w.p.kt * w.p.phi_crit *
                          w.p.phi_crit, r.dissipated[fr::TWIST], 1e-12));
  }
}

// ---- time step ------------------------------------------------------------------------------

TEST(FrictionTimestep, RecommendedDtResolvesTheFastestMode)
{
  Silica s;
  const fr::Options o = s.options();
  const double r = 0.6e-6;
  const double m = s.mass(r), I = s.inertia(r);
  const double dt = fr::recommended_dt(s.mm, o, r, s.rho);
  // pair of like grains (R = r/2) and grain on a wall (R = r), every mode
  const jkr::Scales sp = jkr::scales(s.mm.jkr, 0.5 * r), sw = jkr::scales(s.mm.jkr, r);
  const fr::Params pp = fr::make_params(s.mm, sp, o), pw = fr::make_params(s.mm, sw, o);
  const double w2[] = {
      7.0 * pp.ks / m,                                // pair sliding
      pw.ks * (1.0 / m + r * r / I),                  // wall sliding
      2.0 * pp.kr * pp.R * pp.R / I, pw.kr * r * r / I, // rolling
      2.0 * pp.kt / I, pw.kt / I,                     // twisting
      2.0 * sp.kn / m, sw.kn / m};                    // normal
  double fastest = 0.0;
  for (double v : w2) fastest = std::max(fastest, v);
  EXPECT_TRUE(close_rel("recommended dt [s]", fr::DT_FRACTION * 2.0 * PI / std::sqrt(fastest), dt,
                        1e-12));
  EXPECT_TRUE(close_rel("fastest mode is pair sliding for silica", 7.0 * pp.ks / m, fastest, 0.0));
  // doc 4's T_s = 2 pi sqrt(m/k_s) is longer than the true sliding period by sqrt(7)
  EXPECT_TRUE(close_rel("T_s", 2.0 * PI * std::sqrt(m / pp.ks), fr::sliding_period(m, pp.ks),
                        1e-15));
  EXPECT_LT(dt, fr::sliding_period(m, pp.ks) / std::sqrt(7.0) / 10.0);
}
