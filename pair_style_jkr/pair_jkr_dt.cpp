/* ----------------------------------------------------------------------
   dustagg: pair style jkr/dt (LAMMPS adapter). Physics: kernels/jkr.h, kernels/contact.h.
------------------------------------------------------------------------- */

#include "pair_jkr_dt.h"
#include "pair_jkr_dt_host.h"

#include "fix_jkr_dt_store.h"
#include "fix_rolling_dt.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include "adapter_mpi.h"
#include "timestep.h"

#include <cmath>
#include <cstring>
#include <vector>

using namespace LAMMPS_NS;
using dustagg::Energy;
using dustagg::Record;
using dustagg::Status;

static const char STORE_ID[] = "JKR_DT_STORE";

PairJKRDT::PairJKRDT(LAMMPS *lmp) :
    Pair(lmp), mix(nullptr), maxrad(nullptr), scale_max(nullptr), fix_store(nullptr),
    rolling(nullptr), minrad(nullptr), maxrho(nullptr), setup_checked(0), warned_valid(0),
    warned_create(0), fwd_name(nullptr)
{
  single_enable = 0;
  restartinfo = 1;
  no_virial_fdotr_compute = 1;
  finitecutflag = 1;
  beyond_contact = 1; // JKR: contacts persist at negative overlap, down to -deltac
  comm_forward = dustagg::ContactKicks::COMM_SIZE; // v and kick-order names (pair_loop.h)
}

PairJKRDT::~PairJKRDT()
{
  if (copymode) return;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    delete[] maxrad;
    delete[] minrad;
    delete[] maxrho;
    for (int i = 0; i <= atom->ntypes; ++i) {
      delete[] mix[i];
      delete[] scale_max[i];
    }
    delete[] mix;
    delete[] scale_max;
  }
  if (modify->get_fix_by_id(STORE_ID)) modify->delete_fix(STORE_ID);
}

// the per-type tables; the coefficients come from coeffs (kernels/adapter.h)
void PairJKRDT::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  maxrad = new double[n + 1];
  minrad = new double[n + 1];
  maxrho = new double[n + 1];
  mix = new dustagg::MixedMaterial *[n + 1];
  scale_max = new dustagg::jkr::Scales *[n + 1];
  for (int i = 0; i <= n; ++i) {
    mix[i] = new dustagg::MixedMaterial[n + 1];
    scale_max[i] = new dustagg::jkr::Scales[n + 1];
    maxrad[i] = minrad[i] = maxrho[i] = 0.0;
    for (int j = 0; j <= n; ++j) setflag[i][j] = 0;
  }
  if (coeffs.ntypes() != n) coeffs.allocate(n);
}

dustagg::adapter::HostUnits PairJKRDT::units() const
{
  return dustagg::adapter::HostUnits(update->unit_style);
}

/* ----------------------------------------------------------------------
   pair_style jkr/dt [asperity default|off|Yh] [asperity_size off|q a_ref]
                     [damping default|off|scale X] [maxcontacts N]
                     [dt_check error|warn] [start_overlap X|any]
   (parsed by kernels/adapter.h, the parser of every host)
------------------------------------------------------------------------- */

void PairJKRDT::settings(int narg, char **arg)
{
  const std::string why = dustagg::adapter::parse_pair_style(narg, arg, set);
  if (!why.empty()) error->all(FLERR, why);
  loop.opt.damping_scale = set.damping_scale;
  loop.opt.size_q = set.size_q;
  loop.opt.size_a_ref = set.size_a_ref;
  loop.start_overlap = set.start_overlap;
  // the deck states the options anew: a restart file's friction record no longer binds it
  restart_friction = dustagg::adapter::FrictionRecord();
}

/* ----------------------------------------------------------------------
   pair_coeff I J gamma E nu        material of types I (= J)
   pair_coeff I J silica|ice        preset material (units si, cgs, micro, nano)
   pair_coeff I J gamma_ij G        I != J: surface energy of the unlike interface
------------------------------------------------------------------------- */

void PairJKRDT::coeff(int narg, char **arg)
{
  if (narg < 3)
    error->all(FLERR, "pair_coeff jkr/dt: expected I J followed by gamma E nu, a preset "
                      "(silica, ice) or 'gamma_ij value'");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  const std::string why =
      coeffs.coeff(ilo, ihi, jlo, jhi, arg[0], arg[1], narg - 2, arg + 2, units());
  if (!why.empty()) error->all(FLERR, why);
  for (int i = 1; i <= atom->ntypes; ++i) setflag[i][i] = coeffs.is_set(i);
}

/* ---------------------------------------------------------------------- */

void PairJKRDT::init_style()
{
  thread_caches.clear();
  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "pair jkr/dt: needs per-atom radius and mass (atom_style sphere)");
  if (!atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "pair jkr/dt: needs per-atom omega and torque (atom_style sphere)");
  if (!atom->tag_enable) error->all(FLERR, "pair jkr/dt: needs atom IDs (atom_modify id yes)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "pair jkr/dt: needs ghost atoms with velocities: add `comm_modify vel yes`");
  std::string why = coeffs.check_complete();
  if (!why.empty()) error->all(FLERR, why);

  // every grain has a radius and a mass; IDs are unique (the store keeps partners by ID)
  const int nlocal = atom->nlocal;
  why = dustagg::adapter::check_grains(nlocal, atom->tag, atom->radius, atom->rmass);
  int bad = !why.empty(), anybad;
  MPI_Allreduce(&bad, &anybad, 1, MPI_INT, MPI_MAX, world);
  if (bad) error->one(FLERR, why);
  if (anybad) error->all(FLERR, "pair jkr/dt: a grain without radius or mass (see above)");
  std::vector<int64_t> tags(atom->tag, atom->tag + nlocal);
  if (const int64_t dup = dustagg::adapter::duplicate_id(world, tags))
    error->all(FLERR, dustagg::adapter::duplicate_id_message(dup));

  // fix rolling/dt, if defined (it is initialised after the pair and checks its options then)
  rolling = nullptr;
  for (auto *f : modify->get_fix_by_style("^rolling/dt")) rolling = dynamic_cast<FixRollingDT *>(f);
  if (set.yh_user >= 0.0) {
    loop.opt.yh = set.yh_user;
  } else {
    why = dustagg::adapter::from_si(units(), dustagg::YH_DEFAULT_SI, "energy/area",
                                    "pair_style jkr/dt asperity", loop.opt.yh);
    if (!why.empty()) error->all(FLERR, why);
  }
  loop.opt.damping_scale = set.damping_scale;
  loop.opt.size_q = set.size_q;
  loop.opt.size_a_ref = set.size_a_ref;
  loop.start_overlap = set.start_overlap;

  // a newton-off half list: pairs across ranks are evaluated on both (see the store's header)
  neighbor->add_request(this, NeighConst::REQ_NEWTON_OFF);

  // the contact store (created once, restored from a restart file if one was read)
  fix_store = dynamic_cast<FixJKRDTStore *>(modify->get_fix_by_id(STORE_ID));
  if (!fix_store) {
    fix_store = dynamic_cast<FixJKRDTStore *>(
        modify->add_fix(fmt::format("{} all JKR/DT/STORE {}", STORE_ID, set.maxcontacts)));
  } else if (fix_store->capacity() != set.maxcontacts) {
    error->all(FLERR, "pair_style jkr/dt: maxcontacts {} differs from the {} of the contacts "
                      "already stored (restart file or earlier pair_style)",
               set.maxcontacts, fix_store->capacity());
  }

  // largest radius per type, for the cutoffs
  const int nt1 = atom->ntypes + 1;
  std::vector<double> loc(nt1, 0.0);
  for (int i = 0; i < nlocal; ++i) loc[atom->type[i]] = MAX(loc[atom->type[i]], atom->radius[i]);
  MPI_Allreduce(loc.data(), maxrad, nt1, MPI_DOUBLE, MPI_MAX, world);
  // smallest radius and largest density per type: the shortest contact period (dt check)
  loc.assign(nt1, 1e300);
  for (int i = 0; i < nlocal; ++i) loc[atom->type[i]] = MIN(loc[atom->type[i]], atom->radius[i]);
  MPI_Allreduce(loc.data(), minrad, nt1, MPI_DOUBLE, MPI_MIN, world);
  loc.assign(nt1, 0.0);
  for (int i = 0; i < nlocal; ++i) {
    const double r = atom->radius[i];
    loc[atom->type[i]] =
        MAX(loc[atom->type[i]], atom->rmass[i] / (4.0 / 3.0 * dustagg::jkr::PI * r * r * r));
  }
  MPI_Allreduce(loc.data(), maxrho, nt1, MPI_DOUBLE, MPI_MAX, world);
  setup_checked = 0;
  warned_valid = warned_create = 0;
  loop.max_a_over_R = loop.max_create_over_deltac = 0.0;
}

/* ----------------------------------------------------------------------
   at the setup of every run, before any step: the timestep against the shortest contact
   period (kernels/adapter.h check_timestep) and, in the first run after read_restart, the
   friction the stored contacts were written with
------------------------------------------------------------------------- */

void PairJKRDT::check_setup()
{
  const std::string why = dustagg::adapter::check_friction_restart(
      restart_friction, rolling ? &rolling->options() : nullptr);
  restart_friction = dustagg::adapter::FrictionRecord();
  if (!why.empty()) error->all(FLERR, why);

  const dustagg::adapter::Verdict v = dustagg::adapter::check_timestep(
      atom->ntypes, minrad, maxrho, mix, rolling ? rolling->compute_scalar() : 0.0, update->dt,
      set.dt_check_error);
  if (v.level == dustagg::adapter::Verdict::ERROR) error->all(FLERR, v.message);
  if (v.level == dustagg::adapter::Verdict::WARN && comm->me == 0) error->warning(FLERR, v.message);
}

/* ----------------------------------------------------------------------
   validity of this run so far (collective): contacts beyond the small-strain limit, and
   contacts that formed more than deltac past touching within one step
------------------------------------------------------------------------- */

void PairJKRDT::check_validity()
{
  double loc[2] = {loop.max_a_over_R, loop.max_create_over_deltac}, all[2];
  MPI_Allreduce(loc, all, 2, MPI_DOUBLE, MPI_MAX, world);
  if (!warned_valid && all[0] > dustagg::timestep::A_OVER_R_VALID) {
    warned_valid = 1;
    if (comm->me == 0)
      error->warning(FLERR, dustagg::adapter::validity_message("pair jkr/dt", "reduced radius",
                                                               all[0], update->ntimestep));
  }
  if (!warned_create && all[1] > 1.0) {
    warned_create = 1;
    if (comm->me == 0)
      error->warning(FLERR, dustagg::adapter::creation_message(all[1], update->ntimestep));
  }
}

double PairJKRDT::init_one(int i, int j)
{
  mix[i][j] = mix[j][i] = coeffs.mixed(i, j);
  setflag[i][j] = setflag[j][i] = 1;
  const double ri = maxrad[i], rj = maxrad[j];
  if (ri <= 0.0 || rj <= 0.0) return 0.0; // no atoms of this type yet: no interaction range
  const dustagg::jkr::Scales s = dustagg::jkr::scales(mix[i][j].jkr, ri * rj / (ri + rj));
  const std::string why = dustagg::adapter::check_scales(s, i, j, mix[i][j]);
  if (!why.empty()) error->all(FLERR, why);
  scale_max[i][j] = scale_max[j][i] = s;
  return dustagg::adapter::interaction_range(ri, rj, s); // contact + break range
}

/* ---------------------------------------------------------------------- */

using LoopHost = PairJKRDTLoopHost;

void PairJKRDT::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  const bool stepping = !update->setupflag; // time passes only in a real step
  if (!stepping && !setup_checked) {
    check_setup();
    setup_checked = 1;
  }
  const dustagg::Atoms<tagint> at = {atom->x,      atom->v,      atom->f,    atom->omega,
                                     atom->torque, atom->radius, atom->rmass, atom->type,
                                     atom->tag,    atom->nlocal};
  const int nlocal = at.nlocal;
  dustagg::ContactStore &st = fix_store->contacts();
  // one host per thread (kernels/pair_loop.h PairLoop::run): the first gets the commits,
  // errors and kicks, the others only the friction parameters, each from its own cache
  const int nthreads = MAX(1, threads());
  const int ncache = rolling ? rolling->cache_size() : 0;
  LoopHost host = {this, world, rolling, error, at.tag, loop.start_overlap,
                   rolling ? rolling->own_cache() : nullptr, st.capacity()};
  loop.cutsq = cutsq;
  loop.mix = mix;
  loop.scale_max = scale_max;
  loop.maxrad = maxrad;
  loop.begin(st, nlocal, atom->nmax, stepping, update->dt, neighbor->ago == 0);

  const dustagg::PairLoop::HalfList hl = {list->inum, list->ilist, list->numneigh,
                                           list->firstneigh, NEIGHMASK};
  // the threaded loop lives in pair_jkr_dt_omp.cpp: a second instance of the pair evaluation
  // in this unit would change the compiler's inlining of the serial loop (+6 % instructions)
  if (nthreads > 1) {
    const size_t need = (size_t) (nthreads - 1) * ncache;
    if (thread_caches.size() != need) thread_caches.assign(need, FixRollingDT::ParamCache());
    std::vector<LoopHost> hosts(nthreads, host);
    for (int t = 1; t < nthreads && ncache; ++t)
      hosts[t].cache = &thread_caches[(size_t) (t - 1) * ncache];
    threaded_loop(hosts.data(), nthreads, at, st, hl);
  } else
    loop.run_serial(host, at, st, hl, [&](int i, int j, const dustagg::PairTally &t) {
      if (evflag)
        ev_tally_xyz(i, j, nlocal, 0, t.eel, 0.0, t.fx, t.fy, t.fz, t.delx, t.dely, t.delz);
    });

  // validity warnings: every 1000 steps and at the end of a run (collective)
  if (stepping && (update->ntimestep % 1000 == 0 || update->ntimestep == update->laststep) &&
      !(warned_valid && warned_create))
    check_validity();

  // contacts not met in the loop booked as broken; asperity kicks applied
  loop.end(host, at, st);
}

// pair jkr/dt runs on one thread (threads() == 1): never called (pair jkr/dt/omp's)
void PairJKRDT::threaded_loop(PairJKRDTLoopHost *, int, const dustagg::Atoms<tagint> &,
                              dustagg::ContactStore &, const dustagg::PairLoop::HalfList &)
{
  error->all(FLERR, "pair jkr/dt: no threaded loop");
}

/* ---------------------------------------------------------------------- */

// the pair's restart block: kernels/adapter.h (settings, friction record, materials)
void PairJKRDT::write_restart(FILE *fp)
{
  dustagg::adapter::FrictionRecord fr;
  fr.state = 0;
  for (auto *f : modify->get_fix_by_style("^rolling/dt"))
    if (auto *r = dynamic_cast<FixRollingDT *>(f)) {
      fr.state = 1;
      fr.opt = r->options();
    }
  const std::vector<double> v = dustagg::adapter::pack_pair_restart(set, fr, coeffs);
  fwrite(v.data(), sizeof(double), v.size(), fp);
}

void PairJKRDT::read_restart(FILE *fp)
{
  allocate();
  std::vector<double> v;
  std::string why;
  if (comm->me == 0)
    why = dustagg::adapter::read_pair_restart(
        [fp](void *dst, size_t n) { return fread(dst, 1, n, fp) == n; }, atom->ntypes, v);
  int n = why.empty() ? (int) v.size() : -1;
  MPI_Bcast(&n, 1, MPI_INT, 0, world);
  if (n < 0) error->one(FLERR, why);
  v.resize(n);
  MPI_Bcast(v.data(), n, MPI_DOUBLE, 0, world);
  why = dustagg::adapter::unpack_pair_restart(v, atom->ntypes, set, restart_friction, coeffs);
  if (!why.empty()) error->all(FLERR, why);
  loop.opt.damping_scale = set.damping_scale;
  loop.opt.size_q = set.size_q;
  loop.opt.size_a_ref = set.size_a_ref;
  loop.start_overlap = set.start_overlap;
  for (int i = 1; i <= atom->ntypes; ++i) setflag[i][i] = coeffs.is_set(i);
}

void *PairJKRDT::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "asperity_yh") == 0) return (void *) &loop.opt.yh;
  if (strcmp(str, "damping_scale") == 0) return (void *) &loop.opt.damping_scale;
  return nullptr;
}

void PairJKRDT::forward_kick_state(double *name)
{
  fwd_name = name;
  comm->forward_comm(this);
  fwd_name = nullptr;
}

int PairJKRDT::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  return dustagg::ContactKicks::pack(n, list, atom->v, fwd_name, buf);
}

void PairJKRDT::unpack_forward_comm(int n, int first, double *buf)
{
  dustagg::ContactKicks::unpack(n, first, buf, atom->v, fwd_name);
}

double PairJKRDT::memory_usage()
{
  return loop.kicks.memory_usage();
}
