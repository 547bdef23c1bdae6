// Kernel tests of the threaded pair loop (kernels/pair_loop.h PairLoop::run, the loop of pair
// jkr/dt/omp): on 2 and 4 threads, with the host tallying every pair (tally_pairs), it must give
// the serial loop's state bit for bit; without (the threads' block sums), the serial loop's
// state to round-off from the same start, and the same state bit for bit in every run.
//
// Scene: a few hundred silica grains on a jittered cubic lattice, some pressed into contact,
// with random velocities and spins (contacts form, break and slide, roll and twist with fix
// rolling/dt's friction), next to a layer of ghost grains (j >= nlocal: half shares, no forces
// or records on them); atom IDs a random permutation of the indices, the half list in a
// shuffled order and rebuilt every 10 steps. Velocity Verlet with rotation. Each step of the
// threaded run is compared with the serial run's: forces, torques, positions, velocities,
// spins, every stored contact (partner order and record bytes), the elastic energies and the
// dissipation channels, and the tallies (sum over the interacting pairs). With tally_pairs the
// comparison is exact: the threaded loop commits the pairs in the serial order
// (kernels/pair_loop.h), so a dropped or reordered reduction, a kick queued in another order or
// a store write lost to a race shows up as a difference, not as round-off within a tolerance.
// The block sums are checked step by step from the serial run's state (copied before each
// step, so that round-off cannot grow into a different trajectory): store, kicks and maxima
// exactly, forces, torques, velocities, spins and energies to round-off; and two runs of them
// against each other exactly (a race or an unordered reduction differs between runs).
#include "adapter.h"
#include "friction.h"
#include "pair_loop.h"
#include "test_host.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

using namespace dustagg;

namespace {

constexpr double R0 = 0.6e-6;
constexpr double RHO = 2650.0;
constexpr double YH = 0.3694;

// the serial test host with fix rolling/dt's friction (all three dofs)
struct FrictionHost : test::Host {
  const friction::Params *p = nullptr;
  const friction::Params *friction(int, int, const jkr::Scales &) { return p; }
};

struct Cluster {
  int n = 0, nlocal = 0;
  std::vector<double> xs, vs, fs, ws, ts, radius, rmass;
  std::vector<int> type;
  std::vector<int64_t> tag;
  std::vector<double *> x, v, f, omega, torque;
  ContactStore store{16, IdCodec::BITS};
  PairLoop loop;
  MixedMaterial mm = mix(test::SILICA, test::SILICA);
  test::TypeTables tables{mm, R0};
  friction::Params fp;
  std::vector<FrictionHost> hosts;
  // half list
  std::vector<int> ilist, numneigh, neigh;
  std::vector<int *> firstneigh;
  double skin = 0.2 * R0;
  double dt = 0.0;
  // sum of the tallies of the last compute (what the host's ev_tally would see)
  double tally[7];
  int tallied = 0;

  Cluster()
  {
    tables.attach(loop);
    const jkr::Scales s = tables.sctab[1][1];
    loop.opt.yh = YH;
    loop.opt.damping_scale = 1.0;
    friction::Options o;
    o.xi_crit = XI_CRIT_SI;
    fp = friction::make_params(mm, s, o);
    const double period = 2.0 * jkr::PI * std::sqrt(0.5 * RHO * 4.0 / 3.0 * jkr::PI * R0 * R0 * R0 / s.kn);
    dt = std::min(period / 50.0, friction::recommended_dt(mm, o, R0, RHO));

    // a 6 x 6 x 6 lattice of local grains, spacing 2 R0 - 0.3 delta0, jittered by up to
    // 0.3 delta0 in each coordinate (overlaps -0.3 .. 0.9 delta0), and a 6 x 6 layer
    // of ghosts below it (z < 0), at rest
    std::mt19937_64 rng(2024);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const int m = 6;
    std::vector<double> pos;
    for (int layer = 0; layer < 2; ++layer)
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b)
          for (int c = 0; c < (layer == 0 ? m : 1); ++c) {
            const double sp = 2.0 * R0 - 0.3 * s.delta0, jit = 0.3 * s.delta0;
            pos.push_back(a * sp + jit * u(rng));
            pos.push_back(b * sp + jit * u(rng));
            pos.push_back((layer == 0 ? (c + 1) * sp : 0.0) + jit * u(rng));
          }
    n = (int) pos.size() / 3;
    nlocal = m * m * m;
    xs = pos;
    vs.assign(3 * n, 0.0);
    fs.assign(3 * n, 0.0);
    ws.assign(3 * n, 0.0);
    ts.assign(3 * n, 0.0);
    radius.assign(n, R0);
    rmass.assign(n, RHO * 4.0 / 3.0 * jkr::PI * R0 * R0 * R0);
    type.assign(n, 1);
    for (int i = 0; i < nlocal; ++i)
      for (int k = 0; k < 3; ++k) {
        vs[3 * i + k] = 1.5 * u(rng); // m/s: above the sticking speed, so contacts break
        ws[3 * i + k] = 2e6 * u(rng); // rad/s: rolling and twisting
      }
    tag.resize(n);
    for (int i = 0; i < n; ++i) tag[i] = i + 1;
    std::shuffle(tag.begin(), tag.end(), rng); // both orientations of the pairs
    x.resize(n);
    v.resize(n);
    f.resize(n);
    omega.resize(n);
    torque.resize(n);
    for (int i = 0; i < n; ++i) {
      x[i] = &xs[3 * i];
      v[i] = &vs[3 * i];
      f[i] = &fs[3 * i];
      omega[i] = &ws[3 * i];
      torque[i] = &ts[3 * i];
    }
    store.grow(n);
  }
  Atoms<int64_t> atoms()
  {
    return {x.data(), v.data(), f.data(), omega.data(), torque.data(), radius.data(),
            rmass.data(), type.data(), tag.data(), nlocal};
  }
  // the half list: local i with local j > i and with every ghost, within cutoff + skin, in a
  // shuffled order (seeded by the rebuild count: both runs get the same order)
  void build_list(unsigned seed)
  {
    std::mt19937 rng(seed);
    ilist.resize(nlocal);
    for (int i = 0; i < nlocal; ++i) ilist[i] = i;
    std::shuffle(ilist.begin(), ilist.end(), rng);
    std::vector<std::vector<int>> nb(nlocal);
    const double c = std::sqrt(tables.cut[1][1]) + skin;
    for (int i = 0; i < nlocal; ++i)
      for (int j = i + 1; j < n; ++j) {
        double r2 = 0.0;
        for (int k = 0; k < 3; ++k) r2 += (x[i][k] - x[j][k]) * (x[i][k] - x[j][k]);
        if (r2 < c * c) nb[i].push_back(j);
      }
    neigh.clear();
    numneigh.assign(n, 0);
    std::vector<size_t> start(nlocal);
    for (int i = 0; i < nlocal; ++i) {
      std::shuffle(nb[i].begin(), nb[i].end(), rng);
      start[i] = neigh.size();
      numneigh[i] = (int) nb[i].size();
      neigh.insert(neigh.end(), nb[i].begin(), nb[i].end());
    }
    neigh.push_back(0);
    firstneigh.assign(n, nullptr);
    for (int i = 0; i < nlocal; ++i) firstneigh[i] = &neigh[start[i]];
  }
  // every state that a step reads (the other members are the run's fixed set-up)
  void copy_state_from(const Cluster &o)
  {
    xs = o.xs;
    vs = o.vs;
    fs = o.fs;
    ws = o.ws;
    ts = o.ts;
    store = o.store;
  }
  bool tallies = true; // the host tallies every pair (PairLoop::tally_pairs)
  void compute(int nthreads, bool stepping)
  {
    loop.tally_pairs = tallies;
    std::fill(fs.begin(), fs.end(), 0.0);
    std::fill(ts.begin(), ts.end(), 0.0);
    hosts.assign(std::max(1, nthreads), FrictionHost());
    for (FrictionHost &h : hosts) h.p = &fp;
    const Atoms<int64_t> at = atoms();
    loop.begin(store, nlocal, n, stepping, dt);
    const PairLoop::HalfList hl = {nlocal, ilist.data(), numneigh.data(), firstneigh.data(), ~0};
    std::fill(tally, tally + 7, 0.0);
    tallied = 0;
    loop.run(hosts.data(), nthreads, at, store, hl, [&](int, int, const PairTally &t) {
      const double q[7] = {t.fx, t.fy, t.fz, t.delx, t.dely, t.delz, t.eel};
      for (int k = 0; k < 7; ++k) tally[k] += q[k];
      ++tallied;
    });
    // the kicks as queued by the loop (before end() resolves them): a list of events
    // (atoms, kind, time) in the order of the pairs
    queued.clear();
    for (size_t k = 0; k < loop.kicks.pending(); ++k) {
      const ContactKicks::Event &e = loop.kicks.queued(k);
      queued.push_back({(double) e.ta, (double) e.tb, e.breaking ? 1.0 : 0.0, e.when, e.w});
    }
    loop.end(hosts[0], at, store);
  }
  std::vector<std::vector<double>> queued;
  // velocity Verlet with rotation (fix nve/sphere) of the local grains
  void half_kick()
  {
    for (int i = 0; i < nlocal; ++i) {
      const double inertia = 0.4 * rmass[i] * radius[i] * radius[i];
      for (int k = 0; k < 3; ++k) {
        v[i][k] += 0.5 * dt * f[i][k] / rmass[i];
        omega[i][k] += 0.5 * dt * torque[i][k] / inertia;
      }
    }
  }
  void step(int nthreads, long istep)
  {
    half_kick();
    for (int i = 0; i < nlocal; ++i)
      for (int k = 0; k < 3; ++k) x[i][k] += dt * v[i][k];
    if (istep % 10 == 0) build_list(1000u + (unsigned) istep);
    compute(nthreads, true);
    half_kick();
  }
  long contacts() const
  {
    long c = 0;
    for (int i = 0; i < nlocal; ++i) c += store.count(i);
    return c;
  }
};

// Two runs' states compared; the first difference is reported. tol < 0: exact (bit for bit,
// the tallies too); tol >= 0: forces, torques, positions, velocities, spins and energy channels
// within tol of each array's largest magnitude (round-off), the rest exact.
::testing::AssertionResult compare_state(const Cluster &a, const Cluster &b, double tol)
{
  auto eq = [tol](double p, double q, double scale) {
    return tol < 0.0 ? std::memcmp(&p, &q, sizeof(double)) == 0
                     : std::fabs(p - q) <= tol * scale;
  };
  auto vec = [&](const char *what, const std::vector<double> &p,
                 const std::vector<double> &q) -> ::testing::AssertionResult {
    double scale = 0.0;
    for (double x : p) scale = std::max(scale, std::fabs(x));
    for (size_t k = 0; k < p.size(); ++k)
      if (!eq(p[k], q[k], scale))
        return ::testing::AssertionFailure()
               << what << "[" << k / 3 << "][" << k % 3 << "]: " << p[k] << " vs " << q[k]
               << " (relative " << (p[k] - q[k]) / std::max(std::fabs(p[k]), 1e-300)
               << ", largest " << scale << ")";
    return ::testing::AssertionSuccess();
  };
  for (auto r : {vec("f", a.fs, b.fs), vec("torque", a.ts, b.ts), vec("x", a.xs, b.xs),
                 vec("v", a.vs, b.vs), vec("omega", a.ws, b.ws)})
    if (!r) return r;
  for (int i = 0; i < a.nlocal; ++i) {
    if (a.store.count(i) != b.store.count(i))
      return ::testing::AssertionFailure() << "atom " << i << ": " << a.store.count(i)
                                           << " vs " << b.store.count(i) << " contacts";
    for (int s = 0; s < a.store.count(i); ++s) {
      if (a.store.partner_of(i, s) != b.store.partner_of(i, s))
        return ::testing::AssertionFailure() << "atom " << i << " slot " << s << ": partner "
                                             << a.store.partner_of(i, s) << " vs "
                                             << b.store.partner_of(i, s);
      if (std::memcmp(a.store.record(i, s), b.store.record(i, s),
                      Record::SIZE * sizeof(double)) != 0)
        return ::testing::AssertionFailure() << "atom " << i << " slot " << s << ": record";
    }
  }
  double escale = 0.0;
  for (int k = 0; k < Energy::COUNT; ++k)
    escale = std::max({escale, std::fabs(a.store.elastic[k]), std::fabs(a.store.dissipated[k])});
  for (int k = 0; k < Energy::COUNT; ++k)
    if (!eq(a.store.elastic[k], b.store.elastic[k], escale) ||
        !eq(a.store.dissipated[k], b.store.dissipated[k], escale))
      return ::testing::AssertionFailure() << "energy channel " << k << ": elastic "
                                           << a.store.elastic[k] << " vs " << b.store.elastic[k]
                                           << ", dissipated " << a.store.dissipated[k] << " vs "
                                           << b.store.dissipated[k];
  if (tol < 0.0 &&
      (a.tallied != b.tallied || std::memcmp(a.tally, b.tally, sizeof(a.tally)) != 0))
    return ::testing::AssertionFailure() << "tallies: " << a.tallied << " vs " << b.tallied;
  if (a.queued != b.queued)
    return ::testing::AssertionFailure() << "kick lists: " << a.queued.size() << " vs "
                                         << b.queued.size() << " events, or another order";
  if (a.loop.max_a_over_R != b.loop.max_a_over_R ||
      a.loop.max_create_over_deltac != b.loop.max_create_over_deltac)
    return ::testing::AssertionFailure() << "validity maxima";
  return ::testing::AssertionSuccess();
}
::testing::AssertionResult same_state(const Cluster &a, const Cluster &b)
{
  return compare_state(a, b, -1.0);
}

void threaded_equals_serial(int nthreads)
{
  Cluster serial, threaded;
  serial.build_list(1u);
  threaded.build_list(1u);
  serial.compute(1, false); // setup: the pressed contacts are created, no time passes
  threaded.compute(nthreads, false);
  ASSERT_TRUE(same_state(serial, threaded)) << "setup";
  const long c0 = serial.contacts();
  long created = 0, broken = 0, multi_kick = 0;
  const int steps = 300;
  for (int s = 1; s <= steps; ++s) {
    const long before = serial.contacts();
    serial.step(1, s);
    threaded.step(nthreads, s);
    ASSERT_TRUE(same_state(serial, threaded)) << "step " << s << " on " << nthreads << " threads";
    if (serial.queued.size() >= 2) ++multi_kick;
    const long d = serial.contacts() - before;
    (d > 0 ? created : broken) += std::labs(d);
  }
  // the scene did what it is meant to exercise (net changes per step: lower bounds)
  EXPECT_GT(c0, 100) << "contacts at the start";
  EXPECT_GT(created, 10);
  EXPECT_GT(broken, 10);
  EXPECT_GT(multi_kick, 10) << "steps with several creation or break impulses";
  const double *dis = serial.store.dissipated;
  EXPECT_GT(dis[Energy::D_BREAK], 0.0);
  EXPECT_GT(dis[Energy::D_ASPERITY], 0.0);
  EXPECT_GT(dis[Energy::D_DAMPING], 0.0);
  EXPECT_GT(dis[Energy::D_ROLL], 0.0);
  EXPECT_GT(dis[Energy::D_SLIDE], 0.0);
  EXPECT_GT(dis[Energy::D_TWIST], 0.0);
}

// the block sums (no tallies): each step from the serial run's state, then compared
void block_sums_equal_serial(int nthreads)
{
  Cluster serial, threaded;
  threaded.tallies = false;
  serial.build_list(1u);
  threaded.build_list(1u);
  serial.compute(1, false);
  threaded.compute(nthreads, false);
  ASSERT_TRUE(compare_state(serial, threaded, 1e-13)) << "setup";
  long exact = 0, fewer_tallies = 0;
  for (int s = 1; s <= 300; ++s) {
    threaded.copy_state_from(serial);
    serial.step(1, s);
    threaded.step(nthreads, s);
    ASSERT_TRUE(compare_state(serial, threaded, 1e-13)) << "step " << s << " on " << nthreads
                                                       << " threads";
    exact += same_state(serial, threaded) ? 1 : 0;
    fewer_tallies += threaded.tallied < serial.tallied ? 1 : 0;
  }
  // the block sums were taken (their pairs are not tallied) and do reorder the sums
  EXPECT_EQ(fewer_tallies, 300);
  EXPECT_LT(exact, 300) << "no step differed from the serial loop by round-off";
}

} // namespace

TEST(PairThreads, BlockSumsEqualTheSerialLoopToRoundOffOnTwoThreads) { block_sums_equal_serial(2); }

TEST(PairThreads, BlockSumsEqualTheSerialLoopToRoundOffOnFourThreads)
{
  block_sums_equal_serial(4);
}

// the block sums give the same state bit for bit in every run (blocks handed out by a counter,
// summed in block order): two runs of 300 steps on 3 threads
TEST(PairThreads, BlockSumsAreTheSameInEveryRun)
{
  Cluster a, b;
  a.tallies = b.tallies = false;
  a.build_list(1u);
  b.build_list(1u);
  a.compute(3, false);
  b.compute(3, false);
  ASSERT_TRUE(same_state(a, b)) << "setup";
  for (int s = 1; s <= 300; ++s) {
    a.step(3, s);
    b.step(3, s);
    ASSERT_TRUE(same_state(a, b)) << "step " << s;
  }
}

TEST(PairThreads, TwoThreadsEqualTheSerialLoopBitForBit) { threaded_equals_serial(2); }

TEST(PairThreads, FourThreadsEqualTheSerialLoopBitForBit) { threaded_equals_serial(4); }

// One write per contact and step (kernels/contact_store.h: the authority on the lower-ID
// local atom). Over 200 steps of the scene (contacts forming, breaking and sliding, lists
// rebuilt every 10 steps), with the mirrors brought up to date before each step: the step
// leaves every continuing contact's mirror as it was while its authority changes, and after
// sync_mirrors() both copies of every contact of two local atoms are the same bytes. A run that
// never syncs follows the same trajectory bit for bit, and the same store once synced.
TEST(PairThreads, OneCopyOfEachContactWrittenPerStep)
{
  Cluster c, never;
  for (Cluster *k : {&c, &never}) {
    k->build_list(1u);
    k->compute(1, false);
  }
  std::vector<int> index(c.n + 1);
  for (int i = 0; i < c.n; ++i) index[c.tag[i]] = i;
  struct Copy {
    int i;
    int64_t partner;
    std::vector<double> bytes;
  };
  long kept = 0, changed = 0, pairs = 0;
  for (int s = 1; s <= 200; ++s) {
    EXPECT_EQ(c.store.sync_mirrors(), 0) << "step " << s;
    std::vector<Copy> mirrors, authorities;
    for (int i = 0; i < c.nlocal; ++i)
      for (int k = 0; k < c.store.count(i); ++k) {
        const int64_t p = c.store.partner_of(i, k);
        if (index[p] >= c.nlocal) continue; // a ghost partner: this atom's own copy
        const double *r = c.store.record(i, k);
        (p < c.tag[i] ? mirrors : authorities).push_back({i, p, {r, r + Record::SIZE}});
      }
    c.step(1, s);
    never.step(1, s);
    for (auto *v : {&c.fs, &c.xs, &c.vs, &c.ws, &c.ts}) {
      const auto &w = v == &c.fs ? never.fs : v == &c.xs ? never.xs : v == &c.vs ? never.vs
                      : v == &c.ws ? never.ws : never.ts;
      ASSERT_EQ(std::memcmp(v->data(), w.data(), v->size() * sizeof(double)), 0) << "step " << s;
    }
    for (const auto &m : mirrors) {
      const int k = c.store.find(m.i, m.partner);
      if (k < 0) continue; // broken this step
      ASSERT_EQ(std::memcmp(c.store.record(m.i, k), m.bytes.data(), sizeof(double) * Record::SIZE), 0)
          << "step " << s << ": a mirror was written";
      ++kept;
    }
    for (const auto &a : authorities) {
      const int k = c.store.find(a.i, a.partner);
      if (k >= 0 && std::memcmp(c.store.record(a.i, k), a.bytes.data(),
                                sizeof(double) * Record::SIZE) != 0)
        ++changed;
    }
    EXPECT_EQ(c.store.sync_mirrors(), 0);
    for (int i = 0; i < c.nlocal; ++i)
      for (int k = 0; k < c.store.count(i); ++k) {
        const int j = index[c.store.partner_of(i, k)];
        if (j >= c.nlocal) continue;
        const int kj = c.store.find(j, c.tag[i]);
        ASSERT_GE(kj, 0) << "step " << s << ": one-sided";
        ASSERT_EQ(std::memcmp(c.store.record(i, k), c.store.record(j, kj),
                              sizeof(double) * Record::SIZE), 0)
            << "step " << s << ": the two copies differ after sync_mirrors()";
        ++pairs;
      }
  }
  EXPECT_GT(kept, 10000) << "continuing contacts of two local atoms";
  EXPECT_GT(changed, kept / 2) << "authorities updated by their steps";
  EXPECT_GT(pairs, 2 * 10000);
  EXPECT_EQ(never.store.sync_mirrors(), 0);
  EXPECT_TRUE(same_state(c, never));
}

// A rebuilt list may see a contact another way: two local grains in contact (IDs 1, 2), then
// each seen through the other's ghost image (a periodic box: atoms 2 and 3 are images of 0 and
// 1, with their positions and velocities). While the pair is local only the lower-ID copy is
// updated; once the list pairs each grain with the other's image, both copies are evaluated as
// their own, so begin() with `rebuilt` must bring the mirror up to date first: the two copies
// are then the same bytes after every step (they see the same inputs). Without it the mirror's
// stale pointers would carry on.
TEST(PairThreads, ContactSeenThroughAnImageAfterARebuild)
{
  for (bool sync : {true, false}) {
    const MixedMaterial mm = mix(test::SILICA, test::SILICA);
    test::TypeTables tables(mm, R0);
    const jkr::Scales s = tables.sctab[1][1];
    PairLoop loop;
    tables.attach(loop);
    friction::Options fo;
    fo.xi_crit = XI_CRIT_SI;
    const friction::Params fp = friction::make_params(mm, s, fo);
    FrictionHost host;
    host.p = &fp;
    const double d0 = 2.0 * R0 - s.delta0;
    double xs[4][3] = {{0, 0, 0}, {d0, 0, 0}, {0, 0, 0}, {d0, 0, 0}};
    double vs[4][3] = {{0, 0.01, 0}, {0, -0.01, 0}, {}, {}};
    double ws[4][3] = {{0, 0, 3e5}, {0, 0, -1e5}, {}, {}};
    double fs[4][3] = {}, ts[4][3] = {};
    double *x[4], *v[4], *w[4], *f[4], *t[4];
    for (int k = 0; k < 4; ++k) {
      x[k] = xs[k];
      v[k] = vs[k];
      w[k] = ws[k];
      f[k] = fs[k];
      t[k] = ts[k];
    }
    const double radius[4] = {R0, R0, R0, R0}, m = RHO * 4.0 / 3.0 * jkr::PI * R0 * R0 * R0;
    const double rmass[4] = {m, m, m, m};
    const int type[4] = {1, 1, 1, 1};
    const int64_t tag[4] = {1, 2, 1, 2};
    const Atoms<int64_t> at = {x, v, f, w, t, radius, rmass, type, tag, 2};
    ContactStore st(4, IdCodec::BITS);
    st.grow(4);
    const double dt = 1e-10;
    PairTally tally;
    for (int step = 0; step <= 20; ++step) {
      for (int k = 0; k < 2; ++k) // the images follow their grains
        for (int c = 0; c < 3; ++c) {
          xs[k + 2][c] = xs[k][c];
          vs[k + 2][c] = vs[k][c];
          ws[k + 2][c] = ws[k][c];
        }
      const bool images = step > 10; // the list rebuilt at step 11: each grain with an image
      loop.begin(st, 2, 4, step > 0, dt, step == 0 || (step == 11 && sync));
      if (images) {
        loop.pair(host, at, st, 0, 3, tally);
        loop.pair(host, at, st, 1, 2, tally);
      } else {
        loop.pair(host, at, st, 1, 0, tally); // the higher ID first: the copy on 0 is updated
      }
      loop.end(host, at, st);
      ASSERT_EQ(st.count(0), 1);
      ASSERT_EQ(st.count(1), 1);
      const bool same = std::memcmp(st.record(0, 0), st.record(1, 0), sizeof(double) * Record::SIZE) == 0;
      if (images && sync) EXPECT_TRUE(same) << "step " << step;
      if (step == 20 && !sync) EXPECT_FALSE(same) << "the stale mirror went unnoticed";
      for (int k = 0; k < 2; ++k) // move the grains (no forces needed for the test)
        for (int c = 0; c < 3; ++c) xs[k][c] += dt * vs[k][c];
    }
  }
}

// More threads than atoms of the list, and one thread: run() falls back to what it can use.
TEST(PairThreads, MoreThreadsThanAtomsAndOneThread)
{
  Cluster serial, threaded, one;
  for (Cluster *c : {&serial, &threaded, &one}) {
    c->nlocal = 3; // three local grains, the rest ghosts
    c->build_list(5u);
  }
  serial.compute(1, false);
  threaded.compute(64, false);
  one.compute(0, false);
  EXPECT_TRUE(same_state(serial, threaded));
  EXPECT_TRUE(same_state(serial, one));
  for (int s = 1; s <= 20; ++s) {
    serial.step(1, s);
    threaded.step(64, s);
    ASSERT_TRUE(same_state(serial, threaded)) << "step " << s;
  }
}
