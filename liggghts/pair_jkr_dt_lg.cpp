/* ----------------------------------------------------------------------
   dustagg: pair style jkr/dt and its contact store in LIGGGHTS 3.8 (adapter).
   Physics: kernels/contact.h (evaluate_normal, evaluate_pair_friction, book_break).
   The loop is the one of pair_style_jkr/pair_jkr_dt.cpp in LIGGGHTS' API: a newton-off half
   list, a contact evaluated on each rank that owns one of its atoms, records kept on both
   atoms in the canonical orientation (lower ID first).
------------------------------------------------------------------------- */

#include "jkr_dt_liggghts.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "update.h"

#include "adapter_mpi.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

using namespace LAMMPS_NS;
using dustagg::Energy;
using dustagg::Record;
using dustagg::Status;

static const char STORE_ID[] = "JKR_DT_STORE";

void LAMMPS_NS::dustagg_fail(Error *error, const char *file, int line, const std::string &msg)
{
  error->all(file, line, msg.c_str());
}

std::vector<Fix *> LAMMPS_NS::dustagg_fixes_of_style(Modify *modify, const char *style)
{
  std::vector<Fix *> out;
  for (int i = 0; i < modify->nfix; ++i)
    if (strcmp(modify->fix[i]->style, style) == 0) out.push_back(modify->fix[i]);
  return out;
}

/* ======================================================================
   the contact store
   ====================================================================== */

FixJKRDTStoreLG::FixJKRDTStoreLG(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  if (narg != 4) error->all(FLERR, "fix JKR/DT/STORE: expected 1 argument (contacts per atom)");
  const int maxc = atoi(arg[3]);
  if (maxc < 1) error->all(FLERR, "fix JKR/DT/STORE: contacts per atom must be >= 1");
  cs = dustagg::ContactStore(maxc, dustagg::IdCodec::VALUE); // int tags, exact in a double
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;
  // LIGGGHTS 3.8 calls set_arrays() on every atom of a "just created" fix in the set-up of
  // its first run, after the forces: that would wipe the contacts the set-up just formed
  just_created = 0;
  grow_arrays(atom->nmax);
  atom->add_callback(0); // grow
  atom->add_callback(1); // restart
}

FixJKRDTStoreLG::~FixJKRDTStoreLG()
{
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
}

int FixJKRDTStoreLG::setmask() { return 0; }

void FixJKRDTStoreLG::grow_arrays(int n) { cs.grow(n); }
void FixJKRDTStoreLG::copy_arrays(int i, int j, int) { cs.copy(i, j); }
void FixJKRDTStoreLG::set_arrays(int i) { cs.set(i); }
int FixJKRDTStoreLG::pack_exchange(int i, double *buf) { return cs.pack(i, buf); }

int FixJKRDTStoreLG::unpack_exchange(int nlocal, double *buf)
{
  const int m = cs.unpack(nlocal, buf);
  if (m < 0)
    error->one(FLERR,
               dustagg::adapter::incoming_message(static_cast<int>(buf[0]), cs.capacity()).c_str());
  return m;
}

int FixJKRDTStoreLG::pack_restart(int i, double *buf) { return cs.pack_restart(i, buf); }

void FixJKRDTStoreLG::unpack_restart(int nlocal, int nth)
{
  double *extra = atom->extra[nlocal];
  unpack_exchange(nlocal, &extra[dustagg::ContactStore::restart_offset(extra, nth) + 1]);
}

int FixJKRDTStoreLG::size_restart(int i) { return 1 + cs.size_packed(i); }
int FixJKRDTStoreLG::maxsize_restart() { return 1 + cs.maxsize_packed(); }

// the cumulative energies (kernels/adapter.h)
void FixJKRDTStoreLG::write_restart(FILE *fp)
{
  double dis[NCH], buf[1 + NCH];
  for (int k = 0; k < NCH; ++k) dis[k] = total_dissipated(k);
  dustagg::adapter::pack_store_global(dis, NCH, buf);
  if (comm->me == 0) {
    int size = dustagg::adapter::store_global_size(NCH) * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(buf, sizeof(double), dustagg::adapter::store_global_size(NCH), fp);
  }
}

void FixJKRDTStoreLG::restart(char *buf)
{
  const std::string why = dustagg::adapter::unpack_store_global((const double *) buf, NCH,
                                                                comm->me == 0, cs.dissipated);
  if (!why.empty()) DUSTAGG_FAIL(why);
}

double FixJKRDTStoreLG::total_dissipated(int channel)
{
  double all;
  MPI_Allreduce(&cs.dissipated[channel], &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

double FixJKRDTStoreLG::total_elastic(int channel)
{
  double all;
  MPI_Allreduce(&cs.elastic[channel], &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

double FixJKRDTStoreLG::memory_usage() { return cs.memory_usage(); }

/* ======================================================================
   pair jkr/dt
   ====================================================================== */

PairJKRDTLG::PairJKRDTLG(LAMMPS *lmp) :
    Pair(lmp), mix(NULL), maxrad(NULL), scale_max(NULL), fix_store(NULL), rolling(NULL),
    minrad(NULL), maxrho(NULL), setup_checked(0), warned_valid(0), warned_create(0),
    fwd_name(NULL)
{
  single_enable = 0;
  restartinfo = 1;
  no_virial_fdotr_compute = 1;
  comm_forward = dustagg::ContactKicks::COMM_SIZE; // v and kick-order names (pair_loop.h)
}

PairJKRDTLG::~PairJKRDTLG()
{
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
  if (modify->find_fix(STORE_ID) >= 0) modify->delete_fix(STORE_ID);
}

// the per-type tables; the coefficients come from coeffs (kernels/adapter.h)
void PairJKRDTLG::allocate()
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

dustagg::adapter::HostUnits PairJKRDTLG::units() const
{
  return dustagg::adapter::HostUnits(update->unit_style);
}

/* pair_style jkr/dt [asperity default|off|Yh] [asperity_size off|q a_ref]
                     [damping default|off|scale X] [maxcontacts N]
                     [dt_check error|warn] [start_overlap X|any]   (kernels/adapter.h) */

void PairJKRDTLG::settings(int narg, char **arg)
{
  const std::string why = dustagg::adapter::parse_pair_style(narg, arg, set);
  if (!why.empty()) DUSTAGG_FAIL(why);
  loop.opt.damping_scale = set.damping_scale;
  loop.opt.size_q = set.size_q;
  loop.opt.size_a_ref = set.size_a_ref;
  loop.start_overlap = set.start_overlap;
  // the deck states the options anew: a restart file's friction record no longer binds it
  restart_friction = dustagg::adapter::FrictionRecord();
}

/* pair_coeff I J gamma E nu | silica|ice | gamma_ij G   (kernels/adapter.h PairCoeffs) */

void PairJKRDTLG::coeff(int narg, char **arg)
{
  if (narg < 3)
    DUSTAGG_FAIL("pair_coeff jkr/dt: expected I J followed by gamma E nu, a preset (silica, ice) "
                 "or 'gamma_ij value'");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  force->bounds(arg[0], atom->ntypes, ilo, ihi);
  force->bounds(arg[1], atom->ntypes, jlo, jhi);
  const std::string why =
      coeffs.coeff(ilo, ihi, jlo, jhi, arg[0], arg[1], narg - 2, arg + 2, units());
  if (!why.empty()) DUSTAGG_FAIL(why);
  for (int i = 1; i <= atom->ntypes; ++i) setflag[i][i] = coeffs.is_set(i);
}

// the contact store, created once (or restored from a restart file when a fix of this ID and
// style was stored there)
void PairJKRDTLG::ensure_store()
{
  const int ifix = modify->find_fix(STORE_ID);
  if (ifix < 0) {
    char n[16];
    snprintf(n, sizeof(n), "%d", set.maxcontacts);
    char *fixarg[4] = {(char *) STORE_ID, (char *) "all", (char *) "JKR/DT/STORE", n};
    modify->add_fix(4, fixarg);
    fix_store = dynamic_cast<FixJKRDTStoreLG *>(modify->fix[modify->find_fix(STORE_ID)]);
  } else {
    fix_store = dynamic_cast<FixJKRDTStoreLG *>(modify->fix[ifix]);
  }
  if (!fix_store) error->all(FLERR, "pair jkr/dt: internal: contact store has the wrong type");
}

void PairJKRDTLG::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "pair jkr/dt: needs per-atom radius and mass (atom_style sphere)");
  if (!atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "pair jkr/dt: needs per-atom omega and torque (atom_style sphere)");
  if (!atom->tag_enable) error->all(FLERR, "pair jkr/dt: needs atom IDs (atom_modify id yes)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "pair jkr/dt: needs ghost atoms with velocities: add `communicate single "
                      "vel yes`");
  std::string why = coeffs.check_complete();
  if (!why.empty()) DUSTAGG_FAIL(why);

  // every grain has a radius and a mass; IDs are unique (the store keeps partners by ID)
  const int nlocal = atom->nlocal;
  why = dustagg::adapter::check_grains(nlocal, atom->tag, atom->radius, atom->rmass);
  int bad = !why.empty(), anybad;
  MPI_Allreduce(&bad, &anybad, 1, MPI_INT, MPI_MAX, world);
  if (bad) error->one(FLERR, why.c_str());
  if (anybad) error->all(FLERR, "pair jkr/dt: a grain without radius or mass (see above)");
  std::vector<int64_t> tags(atom->tag, atom->tag + nlocal);
  if (const int64_t dup = dustagg::adapter::duplicate_id(world, tags))
    DUSTAGG_FAIL(dustagg::adapter::duplicate_id_message(dup));

  rolling = NULL; // fix rolling/dt sets itself in its init (after the pair's)
  std::vector<Fix *> fr = dustagg_fixes_of_style(modify, "rolling/dt");
  if (!fr.empty()) rolling = dynamic_cast<FixRollingDTLG *>(fr.back());
  if (set.yh_user >= 0.0) {
    loop.opt.yh = set.yh_user;
  } else {
    why = dustagg::adapter::from_si(units(), dustagg::YH_DEFAULT_SI, "energy/area",
                                    "pair_style jkr/dt asperity", loop.opt.yh);
    if (!why.empty()) DUSTAGG_FAIL(why);
  }
  loop.opt.damping_scale = set.damping_scale;
  loop.opt.size_q = set.size_q;
  loop.opt.size_a_ref = set.size_a_ref;
  loop.start_overlap = set.start_overlap;

  // a half list with newton off: pairs across ranks are evaluated on both
  const int irequest = neighbor->request(this);
  neighbor->requests[irequest]->half = 1;
  neighbor->requests[irequest]->newton = 2;

  ensure_store();
  if (fix_store->capacity() != set.maxcontacts)
    DUSTAGG_FAIL(dustagg::adapter::strf("pair_style jkr/dt: maxcontacts %d differs from the %d of "
                                        "the contacts already stored (restart file or earlier "
                                        "pair_style)", set.maxcontacts, fix_store->capacity()));

  const int nt1 = atom->ntypes + 1;
  std::vector<double> loc(nt1, 0.0);
  for (int i = 0; i < nlocal; ++i)
    if (atom->radius[i] > loc[atom->type[i]]) loc[atom->type[i]] = atom->radius[i];
  MPI_Allreduce(loc.data(), maxrad, nt1, MPI_DOUBLE, MPI_MAX, world);
  // smallest radius and largest density per type: the shortest contact period (dt check)
  loc.assign(nt1, 1e300);
  for (int i = 0; i < nlocal; ++i)
    if (atom->radius[i] < loc[atom->type[i]]) loc[atom->type[i]] = atom->radius[i];
  MPI_Allreduce(loc.data(), minrad, nt1, MPI_DOUBLE, MPI_MIN, world);
  loc.assign(nt1, 0.0);
  for (int i = 0; i < nlocal; ++i) {
    const double r = atom->radius[i];
    const double rho = atom->rmass[i] / (4.0 / 3.0 * dustagg::jkr::PI * r * r * r);
    if (rho > loc[atom->type[i]]) loc[atom->type[i]] = rho;
  }
  MPI_Allreduce(loc.data(), maxrho, nt1, MPI_DOUBLE, MPI_MAX, world);
  setup_checked = 0;
  warned_valid = warned_create = 0;
  loop.max_a_over_R = loop.max_create_over_deltac = 0.0;
}

/* at the set-up of every run: the timestep (kernels/adapter.h check_timestep) and, in the
   first run after read_restart, the friction the stored contacts were written with */

void PairJKRDTLG::check_setup()
{
  const std::string why = dustagg::adapter::check_friction_restart(
      restart_friction, rolling ? &rolling->options() : NULL);
  restart_friction = dustagg::adapter::FrictionRecord();
  if (!why.empty()) DUSTAGG_FAIL(why);

  const dustagg::adapter::Verdict v = dustagg::adapter::check_timestep(
      atom->ntypes, minrad, maxrho, mix, rolling ? rolling->compute_scalar() : 0.0, update->dt,
      set.dt_check_error);
  if (v.level == dustagg::adapter::Verdict::ERROR) DUSTAGG_FAIL(v.message);
  if (v.level == dustagg::adapter::Verdict::WARN && comm->me == 0)
    error->warning(FLERR, v.message.c_str());
}

/* validity of this run so far (collective): contacts beyond the small-strain limit, and
   contacts that formed more than deltac past touching within one step */

void PairJKRDTLG::check_validity()
{
  double loc[2] = {loop.max_a_over_R, loop.max_create_over_deltac}, all[2];
  MPI_Allreduce(loc, all, 2, MPI_DOUBLE, MPI_MAX, world);
  if (!warned_valid && all[0] > dustagg::timestep::A_OVER_R_VALID) {
    warned_valid = 1;
    if (comm->me == 0)
      error->warning(FLERR, dustagg::adapter::validity_message("pair jkr/dt", "reduced radius",
                                                               all[0], update->ntimestep)
                                .c_str());
  }
  if (!warned_create && all[1] > 1.0) {
    warned_create = 1;
    if (comm->me == 0)
      error->warning(FLERR,
                     dustagg::adapter::creation_message(all[1], update->ntimestep).c_str());
  }
}

double PairJKRDTLG::init_one(int i, int j)
{
  mix[i][j] = mix[j][i] = coeffs.mixed(i, j);
  setflag[i][j] = setflag[j][i] = 1;
  const double ri = maxrad[i], rj = maxrad[j];
  if (ri <= 0.0 || rj <= 0.0) return 0.0;
  const dustagg::jkr::Scales s = dustagg::jkr::scales(mix[i][j].jkr, ri * rj / (ri + rj));
  const std::string why = dustagg::adapter::check_scales(s, i, j, mix[i][j]);
  if (!why.empty()) DUSTAGG_FAIL(why);
  scale_max[i][j] = scale_max[j][i] = s;
  return dustagg::adapter::interaction_range(ri, rj, s); // contact + break range
}

namespace {
// the hooks of the pair loop (kernels/pair_loop.h): friction parameters and error messages
struct LoopHost {
  PairJKRDTLG *pair;
  MPI_Comm world;
  FixRollingDTLG *rolling;
  Error *error;
  const int *tag;
  double start_overlap;
  int capacity;
  const dustagg::friction::Params *friction(int itype, int jtype, const dustagg::jkr::Scales &s)
  {
    return rolling ? &rolling->pair_params(itype, jtype, s) : NULL;
  }
  // the messages are the kernel's (kernels/adapter.h), the same in every host
  void start_overlap_error(int64_t ti, int64_t tj, double dcr, double delta0, double rsum)
  {
    error->one(FLERR, dustagg::adapter::start_overlap_message(ti, tj, dcr, delta0, rsum,
                                                              start_overlap).c_str());
  }
  void capacity_error(int i)
  {
    error->one(FLERR, dustagg::adapter::capacity_message(tag[i], capacity).c_str());
  }
  void one_sided_error(int64_t ti, int64_t tj)
  {
    error->one(FLERR, dustagg::adapter::one_sided_message(ti, tj).c_str());
  }
  void sum_over_ranks(double *x, int n) { MPI_Allreduce(MPI_IN_PLACE, x, n, MPI_DOUBLE, MPI_SUM, world); }
  void forward(double **, double *name) { pair->forward_kick_state(name); }
};
} // namespace

void PairJKRDTLG::compute(int eflag, int vflag)
{
  if (eflag || vflag)
    ev_setup(eflag, vflag);
  else
    evflag = vflag_fdotr = 0;

  const bool stepping = !update->setupflag;
  if (!stepping && !setup_checked) {
    check_setup();
    setup_checked = 1;
  }
  const dustagg::Atoms<int> at = {atom->x,      atom->v,      atom->f,     atom->omega,
                                  atom->torque, atom->radius, atom->rmass, atom->type,
                                  atom->tag,    atom->nlocal};
  const int nlocal = at.nlocal;
  dustagg::ContactStore &st = fix_store->contacts();
  LoopHost host = {this, world, rolling, error, at.tag, loop.start_overlap, st.capacity()};
  loop.cutsq = cutsq;
  loop.mix = mix;
  loop.scale_max = scale_max;
  loop.maxrad = maxrad;
  loop.begin(st, nlocal, atom->nmax, stepping, update->dt, neighbor->ago == 0);

  const int inum = list->inum;
  int *ilist = list->ilist, *numneigh = list->numneigh, **firstneigh = list->firstneigh;
  dustagg::PairTally t;
  for (int ii = 0; ii < inum; ++ii) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    for (int jj = 0; jj < jnum; ++jj) {
      const int j = jlist[jj] & NEIGHMASK;
      if (loop.pair(host, at, st, i, j, t) && evflag)
        ev_tally_xyz(i, j, nlocal, 0, t.eel, 0.0, t.fx, t.fy, t.fz, t.delx, t.dely, t.delz);
    }
  }

  // validity warnings: every 1000 steps and at the end of a run (collective)
  if (stepping && (update->ntimestep % 1000 == 0 || update->ntimestep == update->laststep) &&
      !(warned_valid && warned_create))
    check_validity();

  // contacts not met in the loop booked as broken; asperity kicks applied
  loop.end(host, at, st);
}

// the pair's restart block: kernels/adapter.h (settings, friction record, materials)
void PairJKRDTLG::write_restart(FILE *fp)
{
  dustagg::adapter::FrictionRecord fr;
  fr.state = 0;
  std::vector<Fix *> fs = dustagg_fixes_of_style(modify, "rolling/dt");
  for (size_t k = 0; k < fs.size(); ++k)
    if (FixRollingDTLG *r = dynamic_cast<FixRollingDTLG *>(fs[k])) {
      fr.state = 1;
      fr.opt = r->options();
    }
  const std::vector<double> v = dustagg::adapter::pack_pair_restart(set, fr, coeffs);
  fwrite(v.data(), sizeof(double), v.size(), fp);
}

namespace {
struct FileReader {
  FILE *fp;
  bool operator()(void *dst, size_t n) const { return fread(dst, 1, n, fp) == n; }
};
} // namespace

void PairJKRDTLG::read_restart(FILE *fp, const int, const int)
{
  allocate();
  std::vector<double> v;
  std::string why;
  if (comm->me == 0) {
    FileReader rd = {fp};
    why = dustagg::adapter::read_pair_restart(rd, atom->ntypes, v);
  }
  int n = why.empty() ? (int) v.size() : -1;
  MPI_Bcast(&n, 1, MPI_INT, 0, world);
  if (n < 0) error->one(FLERR, why.c_str());
  v.resize(n);
  MPI_Bcast(v.data(), n, MPI_DOUBLE, 0, world);
  why = dustagg::adapter::unpack_pair_restart(v, atom->ntypes, set, restart_friction, coeffs);
  if (!why.empty()) DUSTAGG_FAIL(why);
  loop.opt.damping_scale = set.damping_scale;
  loop.opt.size_q = set.size_q;
  loop.opt.size_a_ref = set.size_a_ref;
  loop.start_overlap = set.start_overlap;
  for (int i = 1; i <= atom->ntypes; ++i) setflag[i][i] = coeffs.is_set(i);
}

void *PairJKRDTLG::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "asperity_yh") == 0) return (void *) &loop.opt.yh;
  if (strcmp(str, "damping_scale") == 0) return (void *) &loop.opt.damping_scale;
  return NULL;
}

void PairJKRDTLG::forward_kick_state(double *name)
{
  fwd_name = name;
  comm->forward_comm_pair(this);
  fwd_name = NULL;
}

// forward communication of v and the kick-order name (kernels/pair_loop.h ContactKicks)
int PairJKRDTLG::pack_comm(int n, int *list, double *buf, int, int *)
{
  dustagg::ContactKicks::pack(n, list, atom->v, fwd_name, buf);
  return dustagg::ContactKicks::COMM_SIZE; // LIGGGHTS (2013 LAMMPS API): values per atom
}

void PairJKRDTLG::unpack_comm(int n, int first, double *buf)
{
  dustagg::ContactKicks::unpack(n, first, buf, atom->v, fwd_name);
}
