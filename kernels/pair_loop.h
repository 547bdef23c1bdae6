// One step of the grain-grain contacts on one rank: the body of pair jkr/dt's neighbor loop.
//
// Host-independent (no LAMMPS/LIGGGHTS types, only the C++ standard library). The host pair
// style loops over its newton-off half list and calls PairLoop::pair() for every (i, j); this
// does the rest: canonical orientation (a = lower atom ID), normal and friction evaluation
// (kernels/contact.h), record lookup, creation and mirroring on both atoms (ContactStore),
// the asperity velocity kicks (queued, resolved in end()), forces and torques, the energy
// tallies with this rank's share w of the pair, and at the end the sweep of unseen records.
//
// Host hooks (template parameter Host, called only on the rare paths):
//   const friction::Params *friction(int itype, int jtype, const jkr::Scales &s)
//                       the friction parameters of the type pair, or nullptr (no fix rolling/dt)
//   void start_overlap_error(int64_t tag_i, int64_t tag_j, double delta, double delta0,
//                            double rsum)   a new contact too deep at the start of a run
//   void capacity_error(int atom)           ContactStore::add() found the atom full
//   void one_sided_error(int64_t tag_i, int64_t tag_j)   a local pair stored on one atom only
//                       (found at the end of the step, ContactStore::sweep_unseen())
// Each may throw or abort (error->one); if it returns, the pair is skipped.
#pragma once

#include "contact.h"
#include "contact_store.h"
#include "material.h"

#include <cstdint>
#include <algorithm>
#include <atomic>
#include <cstring>
#include <vector>

namespace dustagg {

// The host's per-atom arrays (row pointers, as LAMMPS and LIGGGHTS keep them).
template <class Tag> struct Atoms {
  double **x, **v, **f, **omega, **torque;
  const double *radius, *rmass;
  const int *type;
  const Tag *tag;
  int nlocal;
};

// What the host needs of one evaluated pair for its virial/energy tally (ev_tally_xyz).
struct PairTally {
  double fx, fy, fz;       // force on i
  double delx, dely, delz; // x_i - x_j
  double eel;              // elastic energy of the contact
};

// The impulses of the contacts created and broken in one step, resolved one after another in
// the order the events happened.
//
// Each creation changes the normal relative motion of its two grains by the impulse of
// creation_impulse (kernels/contact.h): the asperity loss E_asp(E_imp) at touching, the
// work of the contact force over the overlap the step skipped, and the host's coming half
// kick of the new force (dt/2), so that the books close at the step. Each break found in the
// loop gets the impulse of break_impulse: the work of the contact until -deltac instead of
// the half kick of its last force, the break channel getting U(-deltac). When a grain gains
// or loses several contacts within one step, the continuous dynamics has the events one after
// the other and each sees the velocities the earlier ones left; so do we: the events are
// ordered by their estimated time inside the step (minus the time since the event: delta/v_n
// for a creation, (delta + deltac)/v_n for a break; ties by the atom IDs), and each is
// evaluated with the velocities after all earlier events of its grains. The outcome is then
// the one of events a step apart, up to the O(dt) motion between them.
//
// Across ranks (and periodic images) the order is settled in rounds: in each round every atom
// names its earliest unresolved event (the partner's ID, sent to the ghosts together with the
// velocities by the host's forward communication); an event whose two atoms name each other is
// resolved. Events resolved in one round share no atom, so their order does not matter; each
// rank kicks only its own atoms and books its share w of the loss. Should two ranks disagree on
// the order at round-off level (no progress in a round), the IDs alone decide the rest; should
// even that not progress (a contact seen by one rank only), the rest is resolved as it stands.
//
// Host hooks (template parameter Host):
//   void sum_over_ranks(double *x, int n)     in-place sum over all ranks (collective)
//   void forward(double **v, double *name)    ghosts get their owners' v (3) and name (1)
class ContactKicks {
 public:
  struct Event {
    int a, b;        // host indices in canonical orientation (a: lower ID); b may be a ghost
    int64_t ta, tb;  // their atom IDs
    double when;     // delta / v_n (< 0): minus the time since the surfaces touched
    double nc[3];    // unit normal (x_a - x_b)/d at detection
    double w;        // this rank's share of the pair (1, or 1/2 with a ghost)
    bool breaking;   // a break (else a creation)
    double u;        // creation: U(delta) of the new contact (zero at touching); break: U at
                     // the contact's last evaluation
    double fn;       // creation: its normal force now; break: at its last evaluation (> 0
                     // repulsive)
    const jkr::Material *mat;
    jkr::Scales s;
    bool done;
  };

  void begin(int nmax)
  {
    if ((int) earliest.size() < nmax) {
      earliest.resize(nmax);
      name.resize(nmax);
    }
    events.clear();
  }
  void add(const Event &e) { events.push_back(e); }
  size_t pending() const { return events.size(); }
  const Event &queued(size_t k) const { return events[k]; } // k-th in the order of add()

  // Resolves this step's events (collective: every rank calls it). Kicks v of local atoms,
  // adds this rank's shares of the asperity losses and creation heat to `dissipated`
  // (Energy channels).
  template <class Host>
  void resolve(Host &host, double **v, const double *rmass, int nlocal,
               const NormalOptions &opt, double half_dt, double *dissipated)
  {
    double count[2] = {(double) events.size(), 0.0};
    host.sum_over_ranks(count, 1);
    if (count[0] == 0.0) return;
    bool by_time = true;
    size_t left = events.size();
    for (;;) {
      for (const Event &e : events) {
        if (e.a < nlocal) earliest[e.a] = -1;
        if (e.b < nlocal) earliest[e.b] = -1;
      }
      for (int k = 0, n = (int) events.size(); k < n; ++k) {
        const Event &e = events[k];
        if (e.done) continue;
        for (const int p : {e.a, e.b})
          if (p < nlocal && (earliest[p] < 0 || before(e, events[earliest[p]], by_time)))
            earliest[p] = k;
      }
      for (const Event &e : events)
        for (const int p : {e.a, e.b})
          if (p < nlocal) {
            const int k = earliest[p];
            name[p] = k < 0 ? -1.0 : (double) (events[k].a == p ? events[k].tb : events[k].ta);
          }
      host.forward(v, name.data());
      size_t resolved = 0;
      for (Event &e : events)
        if (!e.done && name[e.a] == (double) e.tb && name[e.b] == (double) e.ta) {
          kick(e, v, rmass, nlocal, opt, half_dt, dissipated);
          ++resolved;
        }
      left -= resolved;
      double c[2] = {(double) left, (double) resolved};
      host.sum_over_ranks(c, 2);
      if (c[0] == 0.0) return;
      if (c[1] == 0.0) {
        if (!by_time) { // no order both ranks agree on: resolve the rest as it stands
          for (Event &e : events)
            if (!e.done) kick(e, v, rmass, nlocal, opt, half_dt, dissipated);
          return;
        }
        by_time = false;
      }
    }
  }
  // The host's forward-communication buffer of the state sent to ghosts: v (3) and the
  // name (1) of each listed atom. pack returns the number of values written.
  static constexpr int COMM_SIZE = 4;
  static int pack(int n, const int *list, double *const *v, const double *name, double *buf)
  {
    int m = 0;
    for (int k = 0; k < n; ++k) {
      const int j = list[k];
      buf[m++] = v[j][0];
      buf[m++] = v[j][1];
      buf[m++] = v[j][2];
      buf[m++] = name[j];
    }
    return m;
  }
  static void unpack(int n, int first, const double *buf, double **v, double *name)
  {
    int m = 0;
    for (int i = first; i < first + n; ++i) {
      v[i][0] = buf[m++];
      v[i][1] = buf[m++];
      v[i][2] = buf[m++];
      name[i] = buf[m++];
    }
  }

  double memory_usage() const
  {
    return (double) earliest.size() * (sizeof(int) + sizeof(double)) +
           (double) events.capacity() * sizeof(Event);
  }

 private:
  std::vector<Event> events;
  std::vector<int> earliest; // per local atom: its earliest unresolved event (index), -1 none
  std::vector<double> name;  // per atom: the partner ID in that event (ghosts: the owner's)

  static bool before(const Event &x, const Event &y, bool by_time)
  {
    if (by_time && x.when != y.when) return x.when < y.when;
    if (x.ta != y.ta) return x.ta < y.ta;
    return x.tb < y.tb;
  }
  static void kick(Event &e, double **v, const double *rmass, int nlocal,
                   const NormalOptions &opt, double half_dt, double *dissipated)
  {
    e.done = true;
    const double *va = v[e.a], *vb = v[e.b];
    const double vn = (va[0] - vb[0]) * e.nc[0] + (va[1] - vb[1]) * e.nc[1] +
                      (va[2] - vb[2]) * e.nc[2];
    const double ma = rmass[e.a], mb = rmass[e.b], mu = ma * mb / (ma + mb);
    double dvn, heat;
    if (e.breaking) {
      heat = break_impulse(mu, vn, e.u, e.fn, jkr::energy_at_break(e.s), half_dt, dvn);
    } else {
      const double eloss =
          creation_impulse(*e.mat, e.s, asperity_yh(opt, e.s), mu, vn, e.u, e.fn, half_dt,
                           0.0, dvn, heat);
      dissipated[Energy::D_ASPERITY] += e.w * eloss;
    }
    dissipated[Energy::D_BREAK] += e.w * heat;
    // momentum-conserving split: dv_a = (mu/m_a) dvn n_c, dv_b = -(mu/m_b) dvn n_c
    if (e.a < nlocal)
      for (int k = 0; k < 3; ++k) v[e.a][k] += mu / ma * dvn * e.nc[k];
    if (e.b < nlocal)
      for (int k = 0; k < 3; ++k) v[e.b][k] -= mu / mb * dvn * e.nc[k];
  }
};

// What one pair of the half list did (PairLoop::evaluate), for PairLoop::commit to apply to
// the contact store, the forces and torques, the books and the kicks. evaluate() changes only
// what belongs to this one contact: its record on i (in place), its mirror on j and the seen
// marks of those two slots; every change of the store's layout (a new or a removed slot), every
// sum over pairs (forces, torques, energies, the kick list) and every error waits for commit().
// So evaluate() may run on several threads at once, and commit() in the serial order of the
// pairs gives the serial loop's results bit for bit (PairLoop::run; the threads' block sums
// take a continuing contact's force, torques and energies instead: to round-off).
//
// evaluate()'s outcome as it lies on the caller's stack: the force on i and x_i - x_j by value,
// the torques, energies and a new record by pointer into the caller's Result and record
// scratch. The serial loop commits it at once (nothing copied: the compiler keeps it in
// registers, as the loop before the split did); the threaded loop stores it as a PairOutcome.
//
// PairHead: the pair and its kind, which a PairView and the threads' stored PairOutcome share.
struct PairHead {
  int i, j;
  unsigned char kind; // PairOutcome::Kind
  bool jlocal;
  bool kick;         // ev holds a creation or break impulse for the kick list
  unsigned char fric; // FRICTION: friction evaluated (torques, springs' energies e[ROLL..TWIST]);
                      // EVENTS: friction events this step (e[D_ROLL..D_TWIST] to book)
  enum : unsigned char { FRICTION = 1, EVENTS = 2 };
};

struct PairView : PairHead {
  int64_t tagi, tagj;
  double w;              // this rank's share of the pair
  double f[3];           // force on i (j gets -f)
  const double *ti, *tj; // torques on i and j
  double del[3];         // x_i - x_j
  const double *e;       // Energy::COUNT channels
  double *rec; // CREATED: the new record; START_OVERLAP: delta, delta0, r_i + r_j
  // (kick: the impulse is in the caller's Event, apart: the view's address never escapes)
};

// A PairView stored by the threaded loop, in two parts: what every outcome needs, in a
// compact struct (200 bytes: a continuing contact, nearly every outcome, writes and reads back
// only this), and what only the rare kinds need (partner IDs, a new record, a kick event) in
// a PairOutcomeCold that `cold` indexes in the thread's second list. view() gives the
// PairView that commit() takes, as in the serial loop.
struct PairOutcomeCold {
  int64_t tagi, tagj;
  double rec[Record::SIZE];
  ContactKicks::Event ev;
};

struct PairOutcome : PairHead {
  enum Kind : unsigned char { CONTACT, CREATED, BROKEN, START_OVERLAP };
  int cold; // index of this outcome's PairOutcomeCold, or -1 (a continuing contact)
  double w;
  double f[3];
  double ti[3], tj[3];
  double del[3];
  double e[Energy::COUNT];

  // from evaluate()'s view; the cold part (when the kind needs one) appended to `colds`
  template <class ColdList> void store(const PairView &v, const ContactKicks::Event &event,
                                       ColdList &colds, size_t &ncold)
  {
    static_cast<PairHead &>(*this) = v;
    cold = -1;
    if (kind != CONTACT || kick) {
      if (ncold == colds.size()) colds.resize(colds.empty() ? 64 : 2 * colds.size());
      PairOutcomeCold &c = colds[ncold];
      cold = (int) ncold++;
      c.tagi = v.tagi;
      c.tagj = v.tagj;
      if (kind == START_OVERLAP) {
        for (int k = 0; k < 3; ++k) c.rec[k] = v.rec[k];
        return;
      }
      if (kick) c.ev = event;
      if (kind == CREATED) std::memcpy(c.rec, v.rec, Record::SIZE * sizeof(double));
    }
    if (kind == START_OVERLAP) return;
    w = v.w;
    for (int k = 0; k < Energy::COUNT; ++k) e[k] = v.e[k];
    if (kind == BROKEN) return; // no force, torques or record
    for (int k = 0; k < 3; ++k) {
      f[k] = v.f[k];
      ti[k] = v.ti[k];
      tj[k] = v.tj[k];
      del[k] = v.del[k];
    }
  }

  // the view commit() takes (pointers into this outcome and its cold part `c`, or null)
  PairView view(const PairOutcomeCold *c) const
  {
    PairView v;
    static_cast<PairHead &>(v) = *this;
    v.tagi = c ? c->tagi : 0;
    v.tagj = c ? c->tagj : 0;
    v.w = w;
    for (int k = 0; k < 3; ++k) {
      v.f[k] = f[k];
      v.del[k] = del[k];
    }
    v.ti = ti;
    v.tj = tj;
    v.e = e;
    v.rec = c ? const_cast<double *>(c->rec) : nullptr;
    return v;
  }
};
static_assert(sizeof(PairOutcome) == 200, "PairOutcome: the compact layout the threads store");

class PairLoop {
 public:
  // tables of the host, per type (1..ntypes), set before begin()
  double **cutsq = nullptr;
  MixedMaterial **mix = nullptr;
  jkr::Scales **scale_max = nullptr; // scales of two grains of radius maxrad
  const double *maxrad = nullptr;    // largest radius of each type
  NormalOptions opt;
  // largest overlap (units of delta0) of a new contact at a run's start; < 0: any
  double start_overlap = 2.0;
  // the host tallies every interacting pair this step (virial or per-pair energy: LAMMPS'
  // evflag). Only the threaded loop reads it: with it the threads' outcomes are all committed
  // in the serial order of the pairs (the serial loop's results bit for bit); without it each
  // thread adds its continuing contacts' forces, torques and energies into its block's own
  // sums, reduced in block order after the loop (the serial loop's results to round-off,
  // the same for every run with the same thread count)
  bool tally_pairs = true;
  // this rank's largest a/R and creation overlap/deltac (validity warnings)
  double max_a_over_R = 0.0, max_create_over_deltac = 0.0;
  ContactKicks kicks;

  // A thread's caches (one per thread; what they hold is a function of the inputs alone, every
  // copy the same): this step's rotation matrix of each grain's contact pointers
  // (friction::rotation_matrix), built when a grain's first contact needs it (stamp[i] == step
  // marks it current), and the last pair's damping coefficient
  class RotCache {
   public:
    void size(int nmax)
    {
      if ((int) stamp.size() < nmax) {
        rot.resize(9 * (size_t) nmax);
        stamp.resize(nmax, 0u);
      }
    }
    int allocated() const { return (int) stamp.size(); }
    void reset() { std::fill(stamp.begin(), stamp.end(), 0u); }
    DampingMemo damping; // the thread's last damping coefficient (kernels/contact.h)
    template <class Tag>
    DUSTAGG_ALWAYS_INLINE const double *get(const Atoms<Tag> &at, int i, double dt, unsigned step)
    {
      double *m = &rot[9 * (size_t) i];
      if (stamp[i] != step) {
        friction::rotation_matrix(at.omega[i], dt, m);
        stamp[i] = step;
      }
      return m;
    }
   private:
    UninitVector<double> rot;    // read only where stamp says current
    std::vector<unsigned> stamp;
  };

  // The newton-off half list of the host (LAMMPS' NeighList: ilist, numneigh, firstneigh,
  // with `mask` the bits to strip from a neighbour index).
  struct HalfList {
    int inum;
    const int *ilist, *numneigh;
    int *const *firstneigh;
    int mask;
  };

  // before the loop: `stepping` false in a host's setup (no time passes); `rebuilt`: the
  // neighbour list is new (LAMMPS' neighbor->ago == 0). A rebuilt list may see a contact
  // another way (its partner now a ghost image, or again local): which copy is the authority
  // changes, so the mirrors are brought up to date first (with the local indices of the last
  // step, which only change through the store's copy() and pack(), which sync themselves).
  void begin(ContactStore &st, int nlocal, int nmax, bool stepping_, double dt_,
             bool rebuilt_ = true)
  {
    if (rebuilt_) st.sync_mirrors();
    rebuilt = rebuilt_;
    stepping = stepping_;
    dt = dt_;
    for (int k = 0; k < Energy::COUNT; ++k) st.elastic[k] = 0.0;
    st.begin_step(nlocal);
    marks = 0;
    kicks.begin(nmax);
    own.size(nmax);
    for (Worker &w : workers) w.rot.size(nmax);
    if (stepping && ++step == 0u) { // wrapped: no stamp may look current
      own.reset();
      for (Worker &w : workers) w.rot.reset();
      step = 1u;
    }
  }

  // after the loop: records not met (beyond the interaction range r_i + r_j + 2 deltac,
  // skipped before any lookup: broken by a jump of more than deltac in one step; partners
  // deleted) are booked as broken, without an impulse; the impulses of this step's new and
  // broken contacts are resolved (collective: every rank calls it, see ContactKicks)
  template <class Host, class Tag>
  void end(Host &host, const Atoms<Tag> &at, ContactStore &st)
  {
    st.add_marks(marks);
    marks = 0;
    int64_t one_sided[2];
    if (st.sweep_unseen(at.nlocal, at.tag, one_sided) > 0)
      host.one_sided_error(one_sided[0], one_sided[1]);
    st.mirrors_pending(at.nlocal, at.tag);
    kicks.resolve(host, at.v, at.rmass, at.nlocal, opt, 0.5 * dt, st.dissipated);
  }

  // One pair of the half list. Returns true when the pair interacted (out filled).
  template <class Host, class Tag>
  DUSTAGG_ALWAYS_INLINE bool pair(Host &host, const Atoms<Tag> &at, ContactStore &st, int i, int j, PairTally &out)
  {
    Result res(Result::ForPairLoop{});
    double scratch[Record::SIZE];
    PairView o;
    ContactKicks::Event ev;
    if (!evaluate(host, at, st, i, j, res, scratch, o, ev, own, max_a_over_R,
                  max_create_over_deltac, marks))
      return false;
    return commit(host, at, st, o, ev, out);
  }

  // The whole half list between begin() and end(): every pair through pair(), `tally(i, j,
  // PairTally)` called for each pair that interacted, in the list's order.
  //
  // With nthreads > 1 (OpenMP) the list's atoms i are cut into nthreads contiguous blocks of
  // about equal work (neighbours + 64 x stored contacts); each thread evaluates the pairs of
  // its block (evaluate(): no change of the store's layout, no shared sums) with its own
  // rotation-matrix cache, maxima and mark count, and calls only hosts[thread]'s friction()
  // hook. A continuing contact's force, torques and energies go into the block's own arrays
  // and sums (unless tally_pairs); every other outcome (new and broken contacts, kicks, errors;
  // every outcome with tally_pairs) into the block's list, committed after the loop in block
  // order, which is the serial order of the pairs: the store's layout and the order of the
  // kicks are the serial loop's whatever the thread count, and so, with tally_pairs, are every
  // sum and the tallies, bit for bit. The block sums are then added in block order (forces
  // and torques in parallel over the atoms): round-off apart from the serial loop, identical
  // from run to run at one thread count. hosts[0] gets the commits, errors and tallies; the
  // others (hosts[1..nthreads-1]) only friction().
  template <class Host, class Tag, class Tally>
  void run(Host *hosts, int nthreads, const Atoms<Tag> &at, ContactStore &st, const HalfList &list,
           Tally &&tally)
  {
    if (nthreads > list.inum) nthreads = list.inum;
    if (nthreads > 1)
      run_threads(hosts, nthreads, at, st, list, tally);
    else
      run_serial(hosts[0], at, st, list, tally);
  }

  // run() on one thread: pair() on each pair in the list's order. A host whose serial pair
  // matters should call this rather than run(): GCC inlines the kernels into a unit's one pair
  // evaluation as it did before the threaded loop existed, but with run_threads() beside it
  // in the same unit its inlining choices change (evaluate_normal() or friction::rotate_pair()
  // left out of line: +5-7 % instructions of the serial pair). So pair jkr/dt keeps the
  // threaded loop in another unit (pair_jkr_dt_omp.cpp).
  template <class Host, class Tag, class Tally>
  DUSTAGG_ALWAYS_INLINE void run_serial(Host &host, const Atoms<Tag> &at, ContactStore &st,
                                        const HalfList &list, Tally &&tally)
  {
    PairTally t;
    for (int ii = 0; ii < list.inum; ++ii) {
      const int i = list.ilist[ii];
      const int *jlist = list.firstneigh[i];
      for (int jj = 0, jnum = list.numneigh[i]; jj < jnum; ++jj) {
        const int j = jlist[jj] & list.mask;
        if (pair(host, at, st, i, j, t)) tally(i, j, t);
      }
    }
  }

  // run() on nthreads > 1 threads
  template <class Host, class Tag, class Tally>
  void run_threads(Host *hosts, int nthreads, const Atoms<Tag> &at,
                                    ContactStore &st, const HalfList &list, Tally &tally)
  {
    const int inum = list.inum;
    PairTally t;
    if ((int) workers.size() < nthreads) {
      const int nmax = own.allocated();
      workers.resize(nthreads);
      for (Worker &w : workers) w.rot.size(nmax); // new caches: stamps 0, never current
    }
    // blocks of about equal work: prefix sums of the per-atom cost, cut at k/nthreads of it
    work.resize(inum + 1);
    work[0] = 0.0;
    for (int ii = 0; ii < inum; ++ii) {
      const int i = list.ilist[ii];
      work[ii + 1] = work[ii] + list.numneigh[i] + 64.0 * st.count(i);
    }
    bounds.resize(nthreads + 1);
    bounds[0] = 0;
    bounds[nthreads] = inum;
    for (int b = 1; b < nthreads; ++b) // first ii whose prefix reaches b/nthreads of the total
      bounds[b] = (int) (std::lower_bound(work.begin() + 1, work.end(),
                                          work[inum] * b / nthreads) - work.begin());
    // the blocks are handed out by a counter, not by thread number: each is evaluated once
    // whatever team the OpenMP runtime forms (and whichever runtime: the host's may differ)
    const bool sums = !tally_pairs;
    const int nlocal = at.nlocal;
    std::atomic<int> next{0};
#if defined(_OPENMP)
#pragma omp parallel num_threads(nthreads)
#endif
    for (int w; (w = next.fetch_add(1)) < nthreads;) {
      Worker &wk = workers[w];
      // counters in locals: the workers sit side by side in memory (no false sharing)
      size_t n = 0, ncold = 0;
      double max_a = 0.0, max_c = 0.0;
      long nmarks = 0;
      BlockSums bs;
      if (sums) bs.begin(wk, nlocal);
      for (int ii = bounds[w]; ii < bounds[w + 1]; ++ii) {
        const int i = list.ilist[ii];
        const int *jlist = list.firstneigh[i];
        for (int jj = 0, jnum = list.numneigh[i]; jj < jnum; ++jj) {
          Result res(Result::ForPairLoop{});
          double scratch[Record::SIZE];
          PairView v{}; // (GCC 12 cannot see that store() reads only what evaluate() set)
          ContactKicks::Event ev;
          if (!evaluate(hosts[w], at, st, i, jlist[jj] & list.mask, res, scratch, v, ev,
                        wk.rot, max_a, max_c, nmarks))
            continue;
          if (sums && v.kind == PairOutcome::CONTACT) {
            bs.add(v, stepping, dt);
            continue;
          }
          if (n == wk.out.size()) wk.out.resize(wk.out.empty() ? 256 : 2 * wk.out.size());
          wk.out[n++].store(v, ev, wk.cold, ncold);
        }
      }
      if (sums) bs.end(wk);
      wk.n = n;
      wk.max_a = max_a;
      wk.max_c = max_c;
      wk.marks = nmarks;
    }
    for (int w = 0; w < nthreads; ++w) {
      Worker &wk = workers[w];
      marks += wk.marks;
      max_a_over_R = std::max(max_a_over_R, wk.max_a);
      max_create_over_deltac = std::max(max_create_over_deltac, wk.max_c);
      for (size_t k = 0; k < wk.n; ++k) {
        const PairOutcome &o = wk.out[k];
        const PairOutcomeCold *c = o.cold >= 0 ? &wk.cold[o.cold] : nullptr;
        if (commit(hosts[0], at, st, o.view(c), c ? c->ev : no_event, t)) tally(o.i, o.j, t);
      }
    }
    if (!sums) return;
    for (int w = 0; w < nthreads; ++w)
      for (int k = 0; k < Energy::COUNT; ++k) {
        if (k < Energy::FIRST_DISSIPATED) st.elastic[k] += workers[w].e[k];
        else st.dissipated[k] += workers[w].e[k];
      }
#if defined(_OPENMP)
#pragma omp parallel for num_threads(nthreads) schedule(static)
#endif
    for (int i = 0; i < nlocal; ++i)
      for (int w = 0; w < nthreads; ++w) {
        const double *fw = &workers[w].f[3 * (size_t) i], *tw = &workers[w].t[3 * (size_t) i];
        for (int k = 0; k < 3; ++k) {
          at.f[i][k] += fw[k];
          at.torque[i][k] += tw[k];
        }
      }
  }

 public:
  // The evaluation of one pair (i local, j local or ghost): false when nothing is to commit
  // (beyond reach, apart). Writes only this contact's record on i and its mirror on j (and
  // their seen marks, counted in `nmarks`), the maxima and the rotation cache `rc`; the rest
  // goes into `o` for commit(), which points into `res` and `scratch` (Record::SIZE: a new
  // contact's record), both the caller's.
  template <class Host, class Tag>
  DUSTAGG_ALWAYS_INLINE bool evaluate(Host &host, const Atoms<Tag> &at, ContactStore &st, int i,
                                      int j, Result &res, double *scratch, PairView &o,
                                      ContactKicks::Event &ev, RotCache &rc, double &max_a,
                                      double &max_c, long &nmarks);

  // Applies one outcome of evaluate() (a PairView, or its stored PairOutcome): the store's new
  // or removed slots, the kick list, the forces and torques, the energy books. Returns true
  // when the pair interacted (out filled).
  template <class Host, class Tag, class Outcome>
  DUSTAGG_ALWAYS_INLINE bool commit(Host &host, const Atoms<Tag> &at, ContactStore &st,
                                    const Outcome &o, const ContactKicks::Event &ev,
                                    PairTally &out);

 private:
  bool stepping = true;
  bool rebuilt = true; // begin()'s: the list is new this step
  double dt = 0.0;
  unsigned step = 0;
  long marks = 0; // seen marks set by evaluate() since begin(), for the store at end()
  RotCache own;   // the serial loop's (and run()'s when single-threaded)
  struct alignas(64) Worker { // one thread of run()
    RotCache rot;
    UninitVector<PairOutcome> out;     // n used
    UninitVector<PairOutcomeCold> cold; // the outcomes' cold parts
    size_t n = 0;
    double max_a = 0.0, max_c = 0.0;
    long marks = 0;
    // the block's sums of its continuing contacts (without tally_pairs): force and torque per
    // local atom (3 each), the energy channels (elastic, and this step's dissipation)
    UninitVector<double> f, t;
    double e[Energy::COUNT];
  };
  // a block's sums while its thread evaluates it (energies in registers, written at end())
  struct BlockSums {
    double *f = nullptr, *t = nullptr;
    double e[Energy::COUNT] = {0};
    void begin(Worker &wk, int nlocal)
    {
      const size_t m = 3 * (size_t) nlocal;
      if (wk.f.size() < m) {
        wk.f.resize(m);
        wk.t.resize(m);
      }
      f = wk.f.data();
      t = wk.t.data();
      std::memset(f, 0, m * sizeof(double));
      std::memset(t, 0, m * sizeof(double));
    }
    // what commit() does for a continuing contact (PairOutcome::CONTACT), into the block's sums
    // (kept beside commit()'s lines rather than shared with them: one helper for both, tried
    // 2026-12-17, left the results bit for bit but cost the serial pair 0.8-1.6 % more
    // instructions through GCC's register allocation of the inlined kernels)
    void add(const PairView &o, bool stepping, double dt)
    {
      double *fi = f + 3 * (size_t) o.i, *ti = t + 3 * (size_t) o.i;
      for (int k = 0; k < 3; ++k) fi[k] += o.f[k];
      if (o.fric)
        for (int k = 0; k < 3; ++k) ti[k] += o.ti[k];
      if (o.jlocal) {
        double *fj = f + 3 * (size_t) o.j, *tj = t + 3 * (size_t) o.j;
        for (int k = 0; k < 3; ++k) fj[k] -= o.f[k];
        if (o.fric)
          for (int k = 0; k < 3; ++k) tj[k] += o.tj[k];
      }
      for (int k = 0; k < Energy::FIRST_DISSIPATED; ++k) e[k] += o.w * o.e[k];
      if (stepping) e[Energy::D_DAMPING] += o.w * o.e[Energy::D_DAMPING] * dt;
      if (o.fric & PairHead::EVENTS)
        for (int k = Energy::D_ROLL; k <= Energy::D_TWIST; ++k) e[k] += o.w * o.e[k];
    }
    void end(Worker &wk) const { std::memcpy(wk.e, e, sizeof(e)); }
  };
  std::vector<Worker> workers;
  const ContactKicks::Event no_event{}; // commit()'s event of an outcome without a kick
  std::vector<double> work; // run_threads(): prefix sums of the per-atom cost
  std::vector<int> bounds;
};

template <class Host, class Tag>
DUSTAGG_ALWAYS_INLINE bool PairLoop::evaluate(Host &host, const Atoms<Tag> &at, ContactStore &st,
                                              int i, int j, Result &res, double *scratch,
                                              PairView &o, ContactKicks::Event &ev, RotCache &rc,
                                              double &max_a, double &max_c, long &nmarks)
{
  double **x = at.x;
  const int nlocal = at.nlocal;
  const int itype = at.type[i], jtype = at.type[j];
  const double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
  const double rsq = delx * delx + dely * dely + delz * delz;
  if (rsq >= cutsq[itype][jtype]) return false; // beyond any contact's reach: no lookup
  const Tag tagi = at.tag[i], tagj = at.tag[j];
  const bool jlocal = j < nlocal;
  // the copy of the record this step updates (ContactStore: the authority): on the lower-ID
  // atom when both are local, else on i (the other rank, or the image, updates its own)
  const bool on_j = jlocal && tagj < tagi;
  const int h = on_j ? j : i;
  const int si = st.find(h, on_j ? tagi : tagj);
  if (si < 0) { // cheap reject of grains that do not touch
    const double rs = at.radius[i] + at.radius[j];
    if (rsq > rs * rs) return false;
  }
  // canonical orientation: a = lower atom ID
  const bool iu = tagi < tagj;
  const int a = iu ? i : j, b = iu ? j : i;
  Grains g;
  const double sg = iu ? 1.0 : -1.0;
  g.dx[0] = sg * delx;
  g.dx[1] = sg * dely;
  g.dx[2] = sg * delz;
  g.vi = at.v[a];
  g.vj = at.v[b];
  g.wi = at.omega[a];
  g.wj = at.omega[b];
  g.ri = at.radius[a];
  g.rj = at.radius[b];
  g.mi = at.rmass[a];
  g.mj = at.rmass[b];

  // a new contact's record is built in the scratch and stored by commit()
  double *rec = si >= 0 ? st.record(h, si) : scratch;
  const MixedMaterial &mm = mix[itype][jtype];
  const bool mono = g.ri == maxrad[itype] && g.rj == maxrad[jtype];
  jkr::Scales own_s; // polydisperse: this pair's scales; like grains use the type pair's
  if (!mono) own_s = jkr::scales(mm.jkr, g.ri * g.rj / (g.ri + g.rj));
  const jkr::Scales &sc = mono ? scale_max[itype][jtype] : own_s;
  const Status status = evaluate_normal(mm.jkr, sc, opt, g, si >= 0, rec, res, !stepping,
                                        &rc.damping);
  if (status == Status::APART) return false;
  o.i = i;
  o.j = j;
  o.tagi = tagi;
  o.tagj = tagj;
  o.jlocal = jlocal;
  o.kick = false;
  o.fric = 0;
  if (status == Status::CREATED) {
    const double dcr = rec[Record::DELTA];
    if (!stepping && start_overlap > 0.0 && dcr > start_overlap * sc.delta0) {
      o.kind = PairOutcome::START_OVERLAP;
      o.rec = scratch; // the new record is not stored
      o.rec[0] = dcr;
      o.rec[1] = sc.delta0;
      o.rec[2] = g.ri + g.rj;
      return true;
    }
    if (stepping && dcr > max_c * sc.deltac) max_c = dcr / sc.deltac;
  }
  if (rec[Record::A] > max_a * sc.R) max_a = rec[Record::A] / sc.R;
  // tangential dofs on the same record (kernels/contact.h)
  int events = 0; // friction events: the only source of res.e[D_ROLL..D_TWIST]
  if (const friction::Params *fp = host.friction(itype, jtype, sc)) {
    o.fric = PairHead::FRICTION;
    for (int k = 0; k < 3; ++k) res.ti[k] = res.tj[k] = 0.0; // friction adds its torques
    // the grains' rotation matrices only where pointers rotate (rolling or sliding on)
    if (stepping && status == Status::IN_CONTACT && (fp->roll || fp->slide))
      events = evaluate_pair_friction(*fp, status, stepping, dt, g, rec, res,
                                      rc.get(at, a, dt, step), rc.get(at, b, dt, step));
    else
      events = evaluate_pair_friction(*fp, status, stepping, dt, g, rec, res);
  }
  if (events) o.fric |= PairHead::EVENTS;
  o.w = jlocal ? 1.0 : 0.5; // this rank's share of the pair
  o.e = res.e;

  // the fields a creation and a break impulse share (ContactKicks resolves them)
  auto kick_event = [&]() -> ContactKicks::Event & {
    ContactKicks::Event &e = ev;
    o.kick = true;
    e.a = a;
    e.b = b;
    e.ta = iu ? tagi : tagj;
    e.tb = iu ? tagj : tagi;
    for (int k = 0; k < 3; ++k) e.nc[k] = res.nc[k];
    e.w = o.w;
    e.mat = &mm.jkr;
    e.s = sc;
    e.done = false;
    return e;
  };
  if (status == Status::BROKEN) {
    o.kind = PairOutcome::BROKEN;
    if (stepping) { // the break impulse after the loop books the normal part
      ContactKicks::Event &e = kick_event();
      double vn = 0.0; // n_c and d as evaluate_normal() found them
      for (int k = 0; k < 3; ++k) vn += (g.vi[k] - g.vj[k]) * e.nc[k];
      // minus the time since the surfaces passed -deltac
      e.when = vn > 0.0 ? (g.ri + g.rj - res.d + sc.deltac) / vn : 0.0;
      e.breaking = true;
      e.u = rec[Record::U];
      e.fn = rec[Record::FN];
    }
    return true;
  }

  if (status == Status::CREATED) {
    o.kind = PairOutcome::CREATED;
    o.rec = scratch;
    if (res.approach < 0.0) { // approaching: the creation impulse after the loop
      ContactKicks::Event &e = kick_event();
      e.when = rec[Record::DELTA] / res.approach;
      e.u = res.e[Energy::NORMAL];
      e.fn = res.fn;
      e.breaking = false;
    }
  } else {
    o.kind = PairOutcome::CONTACT;
    // the authority stands for its mirror too (brought up to date when read: ContactStore)
    nmarks += st.mark_slot(h, si, jlocal ? 2 : 1);
    // the mirror's atom: it changes only with the list (local indices, ghost images), so it
    // is noted when the list is new (a new contact's at its creation, commit())
    if (rebuilt) st.set_peer(h, si, jlocal ? (on_j ? i : j) : -1);
  }

  // forces and torques (res.f acts on a, -res.f on b)
  const double fi = iu ? 1.0 : -1.0;
  o.f[0] = fi * res.f[0];
  o.f[1] = fi * res.f[1];
  o.f[2] = fi * res.f[2];
  o.ti = iu ? res.ti : res.tj;
  o.tj = iu ? res.tj : res.ti;
  o.del[0] = delx;
  o.del[1] = dely;
  o.del[2] = delz;
  return true;
}

template <class Host, class Tag, class Outcome>
DUSTAGG_ALWAYS_INLINE bool PairLoop::commit(Host &host, const Atoms<Tag> &at, ContactStore &st,
                                            const Outcome &o, const ContactKicks::Event &ev,
                                            PairTally &out)
{
  const int i = o.i, j = o.j;
  const double w = o.w;
  double *dis = st.dissipated;
  switch (o.kind) {
  case PairOutcome::START_OVERLAP:
    host.start_overlap_error(o.tagi, o.tagj, o.rec[0], o.rec[1], o.rec[2]);
    return false;
  case PairOutcome::BROKEN: {
    for (int k = Energy::D_ROLL; k <= Energy::D_TWIST; ++k) dis[k] += w * o.e[k];
    if (o.kick) kicks.add(ev);
    else dis[Energy::D_BREAK] += w * o.e[Energy::D_BREAK];
    st.remove(i, st.find(i, o.tagj));
    if (o.jlocal) {
      const int sj = st.find(j, o.tagi);
      if (sj >= 0) st.remove(j, sj);
    }
    return false;
  }
  case PairOutcome::CREATED: {
    const int si = st.add(i, o.tagj);
    if (si < 0) {
      host.capacity_error(i);
      return false;
    }
    std::memcpy(st.record(i, si), o.rec, Record::SIZE * sizeof(double));
    if (o.jlocal) {
      const int sj = st.add(j, o.tagi);
      if (sj < 0) {
        host.capacity_error(j);
        return false;
      }
      std::memcpy(st.record(j, sj), o.rec, Record::SIZE * sizeof(double));
      // the authority: the lower-ID atom's copy
      if (o.tagi < o.tagj) st.set_peer(i, si, j);
      else st.set_peer(j, sj, i);
    }
    if (o.kick) kicks.add(ev);
    break;
  }
  default: break;
  }

  // the terms that are 0 are skipped (adding 0 is exact): without friction the torques and
  // the springs' energies, in a continuing elastic contact the break and friction losses
  double **f = at.f;
  f[i][0] += o.f[0];
  f[i][1] += o.f[1];
  f[i][2] += o.f[2];
  if (o.jlocal) {
    f[j][0] -= o.f[0];
    f[j][1] -= o.f[1];
    f[j][2] -= o.f[2];
  }
  if (o.fric) {
    double **torque = at.torque;
    torque[i][0] += o.ti[0];
    torque[i][1] += o.ti[1];
    torque[i][2] += o.ti[2];
    if (o.jlocal) {
      torque[j][0] += o.tj[0];
      torque[j][1] += o.tj[1];
      torque[j][2] += o.tj[2];
    }
    for (int k = 0; k < Energy::FIRST_DISSIPATED; ++k) st.elastic[k] += w * o.e[k];
  } else {
    st.elastic[Energy::NORMAL] += w * o.e[Energy::NORMAL];
  }
  if (o.kind == PairOutcome::CREATED) dis[Energy::D_BREAK] += w * o.e[Energy::D_BREAK];
  if (stepping) dis[Energy::D_DAMPING] += w * o.e[Energy::D_DAMPING] * dt;
  if (o.fric & PairHead::EVENTS)
    for (int k = Energy::D_ROLL; k <= Energy::D_TWIST; ++k) dis[k] += w * o.e[k];

  out.fx = o.f[0];
  out.fy = o.f[1];
  out.fz = o.f[2];
  out.delx = o.del[0];
  out.dely = o.del[1];
  out.delz = o.del[2];
  double eel = 0.0;
  for (int k = 0; k < Energy::FIRST_DISSIPATED; ++k) eel += o.e[k];
  out.eel = eel;
  return true;
}

} // namespace dustagg
