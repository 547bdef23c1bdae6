// Kernel tests of the pair-loop step (kernels/pair_loop.h) and the wall step
// (kernels/wall_contacts.h) driven by a small serial test host: a handful of grains, every pair
// once (a newton-off half list of local atoms), velocity Verlet as LAMMPS integrates it.
//
// What they pin down: the impulses of contacts created (and broken) in the same step are
// resolved one after another in the order the events happened, the books close at a creation
// and a bounce closes its budget to second order, and the outcome is that of the contacts
// forming a step apart up to O(dt).
#include "adapter.h"
#include "pair_loop.h"
#include "wall_contacts.h"
#include "test_host.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <vector>

using namespace dustagg;
using test::Host;
using test::SILICA;

namespace {

constexpr double R0 = 0.6e-6;
constexpr double RHO = 2650.0;
constexpr double YH = 0.3694; // the calibrated default Y*h [J/m^2]


// N equal silica grains of radius R0 on the x axis, with the pair loop and its tables.
struct Scene {
  int n;
  std::vector<double> xs, vs, fs, ws, ts, radius, rmass;
  std::vector<int> type, mask;
  std::vector<int64_t> tag;
  std::vector<double *> x, v, f, omega, torque;
  ContactStore store{8, IdCodec::BITS};
  PairLoop loop;
  MixedMaterial mm = mix(SILICA, SILICA);
  test::TypeTables tables{mm, R0};
  Host host;

  explicit Scene(int n_) : n(n_), xs(3 * n_), vs(3 * n_), fs(3 * n_), ws(3 * n_), ts(3 * n_),
      radius(n_, R0), rmass(n_, RHO * 4.0 / 3.0 * M_PI * R0 * R0 * R0), type(n_, 1), mask(n_, 1),
      tag(n_), x(n_), v(n_), f(n_), omega(n_), torque(n_)
  {
    for (int i = 0; i < n; ++i) {
      tag[i] = i + 1;
      x[i] = &xs[3 * i];
      v[i] = &vs[3 * i];
      f[i] = &fs[3 * i];
      omega[i] = &ws[3 * i];
      torque[i] = &ts[3 * i];
    }
    tables.attach(loop);
    loop.opt.yh = YH;
    loop.opt.damping_scale = 0.0;
    store.grow(n);
  }
  Atoms<int64_t> atoms()
  {
    return {x.data(), v.data(), f.data(), omega.data(), torque.data(), radius.data(),
            rmass.data(), type.data(), tag.data(), n};
  }
  jkr::Scales scales() const { return tables.sctab[1][1]; }
  // one force evaluation over every pair, as the host's pair compute
  void compute(bool stepping, double dt)
  {
    for (double &z : fs) z = 0.0;
    const Atoms<int64_t> at = atoms();
    loop.begin(store, n, n, stepping, dt);
    PairTally t;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) loop.pair(host, at, store, i, j, t);
    loop.end(host, at, store);
  }
  // velocity Verlet (LAMMPS fix nve/sphere without rotation): half kick, drift, force, half kick
  void step(double dt)
  {
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        v[i][k] += 0.5 * dt * f[i][k] / rmass[i];
        x[i][k] += dt * v[i][k];
      }
    compute(true, dt);
    half_kick(dt);
  }
  // the second half kick of velocity Verlet: v at the step from the half-step v
  void half_kick(double dt)
  {
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) v[i][k] += 0.5 * dt * f[i][k] / rmass[i];
  }
  double kinetic() const
  {
    double e = 0.0;
    for (int i = 0; i < n; ++i)
      e += 0.5 * rmass[i] * (vs[3 * i] * vs[3 * i] + vs[3 * i + 1] * vs[3 * i + 1] +
                             vs[3 * i + 2] * vs[3 * i + 2]);
    return e;
  }
  // kinetic + elastic + every dissipation channel
  double budget() const
  {
    double e = kinetic();
    for (int k = 0; k < Energy::COUNT; ++k)
      e += k < Energy::FIRST_DISSIPATED ? store.elastic[k] : store.dissipated[k];
    return e;
  }
};

// The velocities after the creation impulse of one contact a-b (a left of b on x) found at
// overlap o (units of delta0) in a step of DT (the scenes' damping is off).
constexpr double DT = 1e-10;
void hand_kick(const jkr::Scales &s, double m, double o, double &va, double &vb)
{
  const double mu = 0.5 * m, vn = vb - va; // n_c = (x_b - x_a)/d is +x: v_n = (v_b - v_a)
  const double r = jkr::reduced_root(s, o * s.delta0);
  const double u = jkr::energy_s(s, r), fn = jkr::force_s(s, r);
  double dvn, heat;
  creation_impulse(mix(SILICA, SILICA).jkr, s, YH, mu, vn, u, fn, 0.5 * DT, 0.0, dvn, heat);
  vb += mu / m * dvn;
  va -= mu / m * dvn;
}

// Grains 1 and 3 moving at +-v0 onto grain 2 (at rest at the origin), overlapping it by
// o1, o3 (units of delta0) when the step is evaluated.
void three_in_line(Scene &g, double o1, double o3, double v0)
{
  const jkr::Scales s = g.scales();
  g.x[0][0] = -(2 * R0 - o1 * s.delta0);
  g.x[2][0] = 2 * R0 - o3 * s.delta0;
  g.v[0][0] = v0;
  g.v[2][0] = -v0;
}

} // namespace

TEST(PairLoop, SingleCreationKickMatchesTheContactFormula)
{
  Scene g(2);
  const jkr::Scales s = g.scales();
  g.x[1][0] = 2 * R0 - 0.01 * s.delta0;
  g.v[0][0] = 0.5;
  g.v[1][0] = -0.5;
  double va = 0.5, vb = -0.5;
  hand_kick(s, g.rmass[0], 0.01, va, vb);
  const double ke0 = g.kinetic();
  g.compute(true, DT);
  EXPECT_NEAR(g.v[0][0], va, 1e-12 * 0.5); // near the threshold: v is a small difference
  EXPECT_NEAR(g.v[1][0], vb, 1e-12 * 0.5);
  EXPECT_GT(g.store.dissipated[Energy::D_ASPERITY], 0.1 * ke0);
  EXPECT_EQ(g.store.dissipated[Energy::D_BREAK], 0.0);
  // after the host's half kick, what the kick changed is what the books hold: asperity loss
  // and the contact's energy (the budget closes at the creation step)
  g.half_kick(DT);
  EXPECT_NEAR(ke0, g.budget(), 1e-12 * ke0);
}

TEST(PairLoop, SimultaneousCreationsBookExactlyWhatTheKicksRemove)
{
  // grains 1 and 3 hit grain 2 (at rest) from both sides in the same step; 1-2 touched first
  // (deeper overlap at the same speed), so it is resolved first and 2-3 sees grain 2 moving
  Scene g(3);
  const jkr::Scales s = g.scales();
  const double v0 = 0.8;
  three_in_line(g, 0.02, 0.01, v0);
  const double ke0 = g.kinetic();
  g.compute(true, DT);
  double v[3] = {v0, 0.0, -v0};
  hand_kick(s, g.rmass[0], 0.02, v[0], v[1]); // 1-2 first
  hand_kick(s, g.rmass[0], 0.01, v[1], v[2]); // then 2-3 with grain 2's new velocity
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(g.v[i][0], v[i], 1e-12 * v0) << "grain " << i + 1;
  EXPECT_NE(v[1], 0.0); // the order matters: grain 2 is not left at rest
  const double booked = g.store.dissipated[Energy::D_ASPERITY];
  // each kick anticipates its own contact's half kick on its pair; grain 2 also gets the
  // other contact's half kick, which the first kick did not see: an error of first order in
  // dt, (F dt/2) v_n (measured 7.3e-4 KE0 at this dt, T/100; a single creation closes exactly)
  const double ke_half = g.kinetic();
  g.half_kick(DT);
  EXPECT_NEAR(ke0, g.budget(), 1.5e-3 * ke0)
      << "kinetic energy removed " << ke0 - g.kinetic() << " J, asperity booked " << booked
      << " J, contacts' energy " << g.store.elastic[Energy::NORMAL] << " J";
  // the summed kicks of the old scheme (both from the velocities before any kick) removed
  // 0.25 KE0 more than they booked at this energy: far outside the tolerance above
  double o1 = v0, o2a = 0.0, o2b = 0.0, o3 = -v0;
  hand_kick(s, g.rmass[0], 0.02, o1, o2a);
  hand_kick(s, g.rmass[0], 0.01, o2b, o3);
  const double m = g.rmass[0], o2 = o2a + o2b;
  const double ke_old = 0.5 * m * (o1 * o1 + o2 * o2 + o3 * o3);
  EXPECT_GT(std::fabs(ke_old - ke_half), 1e-3 * ke0);
}

TEST(PairLoop, SimultaneousCreationsFollowTheTouchingOrder)
{
  // the mirror image: 2-3 touched first, so it is resolved first
  Scene g(3);
  const jkr::Scales s = g.scales();
  const double v0 = 0.8;
  three_in_line(g, 0.01, 0.02, v0);
  g.compute(true, DT);
  double v[3] = {v0, 0.0, -v0};
  hand_kick(s, g.rmass[0], 0.02, v[1], v[2]); // 2-3 first
  hand_kick(s, g.rmass[0], 0.01, v[0], v[1]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(g.v[i][0], v[i], 1e-12 * v0) << "grain " << i + 1;
}

// Three grains in a line, the outer two approaching the middle one at v0; grain 3 starts
// `lag` steps of travel further out than grain 1. Returns the final velocities after `t_end`
// and the budget error relative to KE0.
struct LineOutcome {
  double v[3];
  double budget_error;
  int same_step; // 1 when both contacts were created in the same step
};
LineOutcome run_line(double dt, double lag_steps, double t_end)
{
  Scene g(3);
  const jkr::Scales s = g.scales();
  const double v0 = 0.8, gap = 0.3 * v0 * dt; // surfaces 0.3 steps of travel apart
  g.x[0][0] = -(2 * R0 + gap);
  g.x[2][0] = 2 * R0 + gap + lag_steps * v0 * dt;
  g.v[0][0] = v0;
  g.v[2][0] = -v0;
  g.compute(false, dt);
  const double e0 = g.budget(), ke0 = g.kinetic();
  const int nsteps = (int) std::lround(t_end / dt);
  int first[2] = {-1, -1};
  for (int n = 0; n < nsteps; ++n) {
    g.step(dt);
    for (int c = 0; c < 2; ++c)
      if (first[c] < 0 && g.store.find(c == 0 ? 0 : 2, 2) >= 0) first[c] = n;
  }
  LineOutcome o;
  for (int i = 0; i < 3; ++i) o.v[i] = g.v[i][0];
  o.budget_error = (g.budget() - e0) / ke0;
  o.same_step = first[0] == first[1];
  (void) s;
  return o;
}

TEST(PairLoop, SameStepCreationsMatchCreationsAStepApartToFirstOrder)
{
  // T of the pair, 1/50 and 1/100 of it; grain 3 lags 0.5 step (same step) or 1.5 steps
  // (one step apart) behind grain 1
  Scene probe(2);
  const jkr::Scales s = probe.scales();
  const double T = jkr::period(s, 0.5 * probe.rmass[0]);
  double diff[2];
  for (int k = 0; k < 2; ++k) {
    const double dt = T / (50.0 * (k + 1));
    const LineOutcome same = run_line(dt, 0.5, 3 * T);
    const LineOutcome apart = run_line(dt, 1.5, 3 * T);
    EXPECT_EQ(same.same_step, 1) << "dt = T/" << 50 * (k + 1);
    EXPECT_EQ(apart.same_step, 0) << "dt = T/" << 50 * (k + 1);
    // the budget closes whether the contacts form in one step or two (the integrator's own
    // error of an event inside a step is first order in dt and of the snap-in energy)
    EXPECT_LT(std::fabs(same.budget_error), 5e-3) << "dt = T/" << 50 * (k + 1);
    EXPECT_LT(std::fabs(apart.budget_error), 5e-3) << "dt = T/" << 50 * (k + 1);
    std::printf("dt = T/%d: budget error same step %.3g, a step apart %.3g (of KE0)\n",
                50 * (k + 1), same.budget_error, apart.budget_error);
    diff[k] = 0.0;
    for (int i = 0; i < 3; ++i) diff[k] = std::fmax(diff[k], std::fabs(same.v[i] - apart.v[i]));
    diff[k] /= 0.8;
  }
  // at least first order: halving dt at least halves the difference (within 30 %; measured:
  // 6.8e-3 of v0 at T/50, 1.7e-3 at T/100, i.e. second order here), and it is small
  EXPECT_LT(diff[0], 0.02);
  EXPECT_GT(diff[0] / diff[1], 1.4) << "diff T/50 " << diff[0] << ", T/100 " << diff[1];
}

// Two grains head-on at v (each at v/2), velocity Verlet at dt until they are apart again;
// the budget error relative to the impact energy.
double bounce_budget_error(double v, double dt)
{
  Scene g(2);
  const double gap = 0.37 * v * dt;
  g.x[1][0] = 2 * R0 + gap;
  g.v[0][0] = 0.5 * v;
  g.v[1][0] = -0.5 * v;
  g.compute(false, dt);
  const double e0 = g.budget(), ke0 = g.kinetic();
  bool touched = false;
  for (int n = 0; n < 2000000; ++n) {
    g.step(dt);
    const bool c = g.store.count(0) > 0;
    touched = touched || c;
    if (touched && !c) break;
  }
  EXPECT_TRUE(touched);
  EXPECT_EQ(g.store.count(0), 0) << "still in contact";
  EXPECT_GT(g.v[1][0] - g.v[0][0], 0.0) << "no bounce";
  // the loop found the break: the break channel holds U(-deltac) exactly
  EXPECT_NEAR(g.store.dissipated[Energy::D_BREAK], jkr::energy_at_break(g.scales()),
              1e-12 * ke0);
  return (g.budget() - e0) / ke0;
}

TEST(PairLoop, BounceBudgetClosesToSecondOrder)
{
  // creation and break impulses both anticipate velocity Verlet's half kicks: what is left of
  // the budget error of a whole bounce is the integrator's smooth error in the contact. dt at
  // the rule deltac/v (T/164 at 2 m/s) and below: the surfaces separate by at most deltac per
  // step, so the pair loop finds the break within its interaction range. Measured: 1.59e-4,
  // 8.6e-5, 2.4e-5, 6.6e-6 KE0 at dt, /2, /4, /8 (without the break impulse, the break booked
  // at the last evaluation's U: -1.63e-3, -6.8e-4: first order)
  Scene probe(2);
  const double dt = probe.scales().deltac / 2.0;
  const double e1 = bounce_budget_error(2.0, dt), e8 = bounce_budget_error(2.0, dt / 8);
  std::printf("bounce at 2 m/s: budget error %.3g (dt = deltac/v), %.3g (dt/8) of KE0\n", e1, e8);
  EXPECT_LT(std::fabs(e1), 4e-4);
  EXPECT_GT(std::fabs(e1 / e8), 12.0); // faster than first order (8)
}

TEST(WallContacts, CreationKickRemovesExactlyTheBookedLossAndRestartRowsRoundTrip)
{
  Scene g(1);
  WallContacts wc;
  wc.grow(1);
  const jkr::Scales sw = jkr::scales(g.host.wall_mix.jkr, R0);
  const WallContacts::Plane plane = {0, +1.0, 0.0, 0.0}; // wall at x = 0, grain above it
  g.x[0][0] = R0 - 0.01 * sw.delta0;
  g.v[0][0] = -1.0;
  const double ke0 = g.kinetic();
  NormalOptions opt;
  opt.yh = YH;
  opt.damping_scale = 0.0;
  for (double &z : g.fs) z = 0.0;
  wc.step(g.host, g.atoms(), g.mask.data(), 1, plane, opt, true, DT);
  ASSERT_TRUE(wc.has_contact(0));
  double dvn, heat;
  const double rr = jkr::reduced_root(sw, 0.01 * sw.delta0);
  const double u = jkr::energy_s(sw, rr);
  const double eloss = creation_impulse(g.host.wall_mix.jkr, sw, YH, g.rmass[0], -1.0, u,
                                        jkr::force_s(sw, rr), 0.5 * DT, 0.0, dvn, heat);
  EXPECT_NEAR(g.v[0][0], -1.0 + dvn, 1e-12); // near the threshold: a small difference
  EXPECT_NEAR(wc.dissipated[Energy::D_ASPERITY], eloss, 1e-15 * ke0);
  EXPECT_EQ(wc.dissipated[Energy::D_BREAK], 0.0);
  g.half_kick(DT); // the host's second half kick: the budget closes at the creation step
  EXPECT_NEAR(ke0 - g.kinetic(), eloss + wc.elastic[Energy::NORMAL], 1e-12 * ke0);
  // the restart row carries every record field
  std::vector<double> buf(WallContacts::size_restart());
  wc.pack_restart(0, buf.data());
  WallContacts back;
  back.grow(1);
  back.unpack_restart(0, buf.data(), 0);
  ASSERT_TRUE(back.has_contact(0));
  for (int k = 0; k < Record::SIZE; ++k)
    EXPECT_EQ(back.record(0)[k], wc.record(0)[k]) << "record field " << k;
}

TEST(PairLoop, PointerRotationMatrixEqualsRodriguesRotation)
{
  // the per-grain matrix the pair loop builds once per step rotates a pointer as rotate()
  // does (to round-off) and is orthonormal, for small angles (series) and large ones
  const double dirs[4][3] = {{1, 0, 0}, {0.3, -0.4, 0.866}, {-0.2, 0.9, 0.1}, {0, 0, 1}};
  for (double angle : {1e-9, 1e-5, 3e-3, 0.02, 0.5}) {
    for (const auto &d : dirs) {
      const double nd = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double w[3] = {angle * d[0] / nd, angle * d[1] / nd, angle * d[2] / nd}; // dt = 1
      double m[9];
      friction::rotation_matrix(w, 1.0, m);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          const double mm = m[3 * r] * m[3 * c] + m[3 * r + 1] * m[3 * c + 1] +
                            m[3 * r + 2] * m[3 * c + 2];
          EXPECT_NEAR(mm, r == c ? 1.0 : 0.0, 4e-16) << "R R^T at angle " << angle;
        }
      for (const auto &n0 : dirs) {
        const double inv = 1.0 / std::sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
        double a[3] = {n0[0] * inv, n0[1] * inv, n0[2] * inv}, b[3] = {a[0], a[1], a[2]};
        friction::rotate(a, w, 1.0);
        friction::rotate_by(b, m);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 4e-16) << "angle " << angle;
      }
    }
  }
}
