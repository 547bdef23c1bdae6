// The floor of the friction step: what the tangential dofs of one grain-grain contact cost per
// step when little but their arithmetic is left (issue 11: is "all dofs >= 3x pair_style
// granular" reachable with the contact-pointer model at all?).
//
// Built with the kernel tests (target friction_floor; its bit-for-bit self-check is the ctest
// FrictionFloor.VectorisedLoopsEqualTheKernels); run by benchmarks/bench_friction_floor.py,
// which sets the budget from LAMMPS runs of the same session. Prints nanoseconds per contact
// and step (all dofs on, elastic path, no events) of loops over N continuing contacts, in four
// layouts:
//
// (1) contiguous: every contact's inputs and outputs in arrays, warm in cache (nothing gathered)
//   product   the plugin's own kernels per contact (friction::rotate_pair with the grains'
//             rotation matrices, then friction::pair_step, as kernels/contact.h calls them)
//   soa       the same operations, in the same order, as one loop over arrays of contacts
//             (structure of arrays) that the compiler vectorises (`omp simd`): the portable
//             target (SSE2, 2 doubles per instruction)
//   soa-avx2  the same loop compiled for AVX2 (4 doubles), chosen at run time where the CPU
//             has it. No fused multiply-add (-ffp-contract=off, no FMA target): every variant
//             gives the product's results bit for bit, which is checked before timing.
// (2) store: as the pair loop meets the contacts: records in per-grain slots
//     (kernels/contact_store.h), rotation matrices and spins in per-grain arrays, each contact
//     naming its two grains; the forces and torques added to the grains in the contacts' order
//     (the loop's commit). The same three variants: the soa loops gather their inputs through
//     the contacts' indices and write their outputs to arrays, which a scalar commit then
//     writes back (its time alone is the row `commit`).
// (2b) store-spins: as (2), but each grain's matrix rebuilt per contact from its spin
//     (friction::rotation_matrix's Taylor branch: 6 values gathered instead of 24)
// (3) contact-order: the records in contact order (arrays: no gather, no write-back), only
//     the spins gathered, the matrices rebuilt per contact: the layout a vectorised pair loop
//     would keep between neighbour-list builds
//
// Layout (1) is a lower bound of any implementation of these equations; (2)-(3) add what a
// pair loop cannot avoid: fetching the grains' data and adding the torques back. None includes
// the normal contact, the lookups or the energy books.
//
//   friction_floor [N contacts = 4000] [steps = 2000] [trials = 7]
#include "friction.h"
#include "jkr.h"
#include "material.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

using namespace dustagg;

namespace {

// the contiguous layout's contacts, one array per component (soa); the contact-order layout
// keeps its records in the same arrays
struct Contacts {
  int n;
  std::vector<double> ncx, ncy, ncz, d, ri, rj;
  std::vector<double> mi[9], mj[9];  // the two grains' rotation matrices of the step
  std::vector<double> dwx, dwy, dwz; // w_i - w_j
  // record state: pointers and twist angle (updated every step), the springs' energies
  std::vector<double> nix, niy, niz, njx, njy, njz, phi, ur, us, ut;
  // outputs: force on i, torques on i and j
  std::vector<double> fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz;
};

void resize(Contacts &c, int n)
{
  c.n = n;
  for (auto *v : {&c.ncx, &c.ncy, &c.ncz, &c.d, &c.ri, &c.rj, &c.dwx, &c.dwy, &c.dwz, &c.nix,
                  &c.niy, &c.niz, &c.njx, &c.njy, &c.njz, &c.phi, &c.ur, &c.us, &c.ut, &c.fx,
                  &c.fy, &c.fz, &c.tix, &c.tiy, &c.tiz, &c.tjx, &c.tjy, &c.tjz})
    v->assign(n, 0.0);
  for (int k = 0; k < 9; ++k) c.mi[k].assign(n, 0.0), c.mj[k].assign(n, 0.0);
}

// one contact as the plugin's kernels take it: the record (friction.h offsets), the inputs and
// this step's outputs side by side
struct ProductContact {
  double rec[16];
  double nc[3], d, ri, rj, wi[3], wj[3];
  double mi[9], mj[9];
  double f[3], ti[3], tj[3], u[3], dis[3];
};

int product(const friction::Params &p, double dt, std::vector<ProductContact> &pc)
{
  int events = 0;
  for (ProductContact &k : pc) {
    for (int m = 0; m < 3; ++m) k.f[m] = k.ti[m] = k.tj[m] = 0.0; // this step's outputs
    friction::rotate_pair(p, k.rec, k.nc, k.wi, k.wj, dt, k.mi, k.mj);
    events |= friction::pair_step(p, k.rec, k.nc, k.d, k.ri, k.rj, 0.0, k.f, k.ti, k.tj, k.u,
                                  k.dis);
  }
  return events;
}

// The same step as the pair loop meets it: records in a store (kernels/contact_store.h's
// layout: `maxc` slots of Record::SIZE doubles per grain), each grain's rotation matrix and
// angular velocity in per-grain arrays, the forces and torques added to the grains in the
// order of the contacts (the loop's commit).
struct Scene {
  static constexpr int SIZE = 14, MAXC = 16;
  int ng = 0, n = 0;
  std::vector<double> rot, omega, store, force, torque;
  std::vector<int> a, b;
  std::vector<long> off;
  std::vector<double> ncx, ncy, ncz, d, ri, rj;
  std::vector<double> o[19]; // the soa loops' outputs (pointers, angle, energies, f, ti, tj)
  double energy = 0.0;
};

int product_scene(const friction::Params &p, double dt, Scene &sc)
{
  int events = 0;
  for (int q = 0; q < sc.n; ++q) {
    double *rec = sc.store.data() + sc.off[q];
    const int a = sc.a[q], b = sc.b[q];
    const double nc[3] = {sc.ncx[q], sc.ncy[q], sc.ncz[q]};
    friction::rotate_pair(p, rec, nc, &sc.omega[3 * a], &sc.omega[3 * b], dt, &sc.rot[9 * a],
                          &sc.rot[9 * b]);
    double f[3] = {0.0, 0.0, 0.0}, ti[3] = {0.0, 0.0, 0.0}, tj[3] = {0.0, 0.0, 0.0}, u[3],
           dis[3] = {0.0, 0.0, 0.0};
    events |= friction::pair_step(p, rec, nc, sc.d[q], sc.ri[q], sc.rj[q], 0.0, f, ti, tj, u,
                                  dis);
    for (int k = 0; k < 3; ++k) {
      sc.force[3 * a + k] += f[k];
      sc.force[3 * b + k] -= f[k];
      sc.torque[3 * a + k] += ti[k];
      sc.torque[3 * b + k] += tj[k];
    }
    sc.energy += u[0] + u[1] + u[2];
  }
  return events;
}

// ---- the vectorised loops: one core, four layouts ---------------------------------------
//
// Plain scalars only inside the loops (a local array there becomes per-lane memory and the
// loop runs at scalar speed or worse), inputs read by index (loads through pointers read
// from an array are not turned into gathers by GCC 12).

// the core's constants (friction::Params with every dof on and scale_with_a off)
#define CORE_CONSTANTS                                                                           \
  const double kr = p.kr, ks = p.ks, kt = p.kt, R = p.R, kR = kr * R;                            \
  const double zc2 = p.zeta_crit * p.zeta_crit * (1.0 + friction::TRIGGER_TOL);                 \
  const double xc2 = p.xi_crit * p.xi_crit * (1.0 + friction::TRIGGER_TOL);                     \
  const double pc = p.phi_crit * (1.0 + friction::TRIGGER_TOL), pc2 = pc * pc;                  \
  long over = 0;

// M0..M8: a grain's rotation matrix from its spin (w0, w1, w2), friction::rotation_matrix's
// Taylor branch operation for operation; a rotation beyond it (t^2 >= 1e-4) counts in `over`
#define ROT_FROM_SPIN(w0, w1, w2, M)                                                             \
  const double M##o0 = (w0) * dt, M##o1 = (w1) * dt, M##o2 = (w2) * dt;                          \
  const double M##t2 = M##o0 * M##o0 + M##o1 * M##o1 + M##o2 * M##o2;                            \
  over += (long) (M##t2 >= 1e-4);                                                                \
  const double M##s1 =                                                                           \
      1.0 + M##t2 * (-1.0 / 6.0 + M##t2 * (1.0 / 120.0 - M##t2 * (1.0 / 5040.0)));               \
  const double M##s2 =                                                                           \
      0.5 + M##t2 * (-1.0 / 24.0 + M##t2 * (1.0 / 720.0 - M##t2 * (1.0 / 40320.0)));             \
  const double M##d = 1.0 - M##s2 * M##t2;                                                       \
  const double M##0 = M##d + M##s2 * M##o0 * M##o0, M##1 = M##s2 * M##o0 * M##o1 - M##s1 * M##o2; \
  const double M##2 = M##s2 * M##o0 * M##o2 + M##s1 * M##o1;                                     \
  const double M##3 = M##s2 * M##o1 * M##o0 + M##s1 * M##o2, M##4 = M##d + M##s2 * M##o1 * M##o1; \
  const double M##5 = M##s2 * M##o1 * M##o2 - M##s1 * M##o0;                                     \
  const double M##6 = M##s2 * M##o2 * M##o0 - M##s1 * M##o1;                                     \
  const double M##7 = M##s2 * M##o2 * M##o1 + M##s1 * M##o0, M##8 = M##d + M##s2 * M##o2 * M##o2;

// friction::rotate_pair (matrices) and friction::pair_step's elastic path, operation for
// operation (friction.h). Needs x y z (n_i) and X Y Z (n_j) before the step, A0..A8 and
// B0..B8 (the grains' matrices), cx cy cz (n_c), ph0 (phi before the step), dwx dwy dwz
// (w_i - w_j), ri rj dq (d); defines the rotated Nix..Njz, ph, the energies Ur Us Ut, the force
// on i Fx Fy Fz and the torques Tix..Tiz, Tjx..Tjz of this step; counts limit crossings.
#define CORE                                                                                     \
  const double Nix = A0 * x + A1 * y + A2 * z, Niy = A3 * x + A4 * y + A5 * z;                   \
  const double Niz = A6 * x + A7 * y + A8 * z;                                                   \
  const double Njx = B0 * X + B1 * Y + B2 * Z, Njy = B3 * X + B4 * Y + B5 * Z;                   \
  const double Njz = B6 * X + B7 * Y + B8 * Z;                                                   \
  const double ph = ph0 + (dwx * cx + dwy * cy + dwz * cz) * dt;                                 \
  const double Dx = ri * Nix - rj * Njx, Dy = ri * Niy - rj * Njy, Dz = ri * Niz - rj * Njz;     \
  const double Dn = Dx * cx + Dy * cy + Dz * cz;                                                 \
  const double zx = Dx - Dn * cx, zy = Dy - Dn * cy, zz = Dz - Dn * cz;                          \
  const double xx = R * (Nix + Njx), xy = R * (Niy + Njy), xz = R * (Niz + Njz);                \
  const double xi2 = xx * xx + xy * xy + xz * xz, ze2 = zx * zx + zy * zy + zz * zz;             \
  over += (long) (ze2 > zc2) + (long) (xi2 > xc2) + (long) (ph * ph > pc2);                      \
  const double Ur = 0.5 * kr * xi2, Us = 0.5 * ks * ze2, Ut = 0.5 * kt * ph * ph;               \
  const double fs = ks * Dn / dq;                                                                \
  const double ksi = ri * ks, ksj = rj * ks;                                                     \
  const double Fx = fs * zx, Fy = fs * zy, Fz = fs * zz;                                         \
  const double qix = ksi * zx + kR * xx, qiy = ksi * zy + kR * xy, qiz = ksi * zz + kR * xz;     \
  const double qjx = ksj * zx - kR * xx, qjy = ksj * zy - kR * xy, qjz = ksj * zz - kR * xz;     \
  const double mt = kt * ph;                                                                     \
  const double Tix = -(Niy * qiz - Niz * qiy) - mt * cx, Tiy = -(Niz * qix - Nix * qiz) - mt * cy; \
  const double Tiz = -(Nix * qiy - Niy * qix) - mt * cz;                                         \
  const double Tjx = (Njy * qjz - Njz * qjy) + mt * cx, Tjy = (Njz * qjx - Njx * qjz) + mt * cy; \
  const double Tjz = (Njx * qjy - Njy * qjx) + mt * cz;

// the loop over contacts q, its body `BODY`; the function returns the limit crossings
#define SIMD_LOOP(BODY)                                                                          \
  _Pragma("omp simd reduction(+ : over)") for (int q = 0; q < n; ++q) { BODY }

// (1) contiguous: everything in the Contacts arrays, updated in place
#define CONTIGUOUS_BODY                                                                          \
  const double x = c.nix[q], y = c.niy[q], z = c.niz[q], X = c.njx[q], Y = c.njy[q],             \
               Z = c.njz[q];                                                                     \
  const double A0 = c.mi[0][q], A1 = c.mi[1][q], A2 = c.mi[2][q], A3 = c.mi[3][q],               \
               A4 = c.mi[4][q], A5 = c.mi[5][q], A6 = c.mi[6][q], A7 = c.mi[7][q],               \
               A8 = c.mi[8][q];                                                                  \
  const double B0 = c.mj[0][q], B1 = c.mj[1][q], B2 = c.mj[2][q], B3 = c.mj[3][q],               \
               B4 = c.mj[4][q], B5 = c.mj[5][q], B6 = c.mj[6][q], B7 = c.mj[7][q],               \
               B8 = c.mj[8][q];                                                                  \
  const double cx = c.ncx[q], cy = c.ncy[q], cz = c.ncz[q], ph0 = c.phi[q];                      \
  const double dwx = c.dwx[q], dwy = c.dwy[q], dwz = c.dwz[q];                                   \
  const double ri = c.ri[q], rj = c.rj[q], dq = c.d[q];                                          \
  CORE                                                                                           \
  c.nix[q] = Nix, c.niy[q] = Niy, c.niz[q] = Niz, c.njx[q] = Njx, c.njy[q] = Njy, c.njz[q] = Njz; \
  c.phi[q] = ph, c.ur[q] = Ur, c.us[q] = Us, c.ut[q] = Ut;                                       \
  c.fx[q] = Fx, c.fy[q] = Fy, c.fz[q] = Fz;                                                      \
  c.tix[q] = Tix, c.tiy[q] = Tiy, c.tiz[q] = Tiz, c.tjx[q] = Tjx, c.tjy[q] = Tjy, c.tjz[q] = Tjz;

// the scene's inputs: the contact's normal and radii, the grains' spins gathered
#define SCENE_INPUTS                                                                             \
  const long wa = 3L * sc.a[q], wb = 3L * sc.b[q];                                               \
  const double wa0 = om[wa], wa1 = om[wa + 1], wa2 = om[wa + 2];                                 \
  const double wb0 = om[wb], wb1 = om[wb + 1], wb2 = om[wb + 2];                                 \
  const double dwx = wa0 - wb0, dwy = wa1 - wb1, dwz = wa2 - wb2;                                \
  const double cx = sc.ncx[q], cy = sc.ncy[q], cz = sc.ncz[q];                                   \
  const double ri = sc.ri[q], rj = sc.rj[q], dq = sc.d[q];

// (2), (2b) store: the record gathered from its slot, the outputs to arrays (then committed)
#define STORE_RECORD                                                                             \
  const long r0 = sc.off[q];                                                                     \
  const double x = st[r0], y = st[r0 + 1], z = st[r0 + 2], X = st[r0 + 3], Y = st[r0 + 4],       \
               Z = st[r0 + 5], ph0 = st[r0 + 6];
#define MATRICES_GATHERED                                                                        \
  const long ma = 9L * sc.a[q], mb = 9L * sc.b[q];                                               \
  const double A0 = rot[ma], A1 = rot[ma + 1], A2 = rot[ma + 2], A3 = rot[ma + 3],               \
               A4 = rot[ma + 4], A5 = rot[ma + 5], A6 = rot[ma + 6], A7 = rot[ma + 7],           \
               A8 = rot[ma + 8];                                                                 \
  const double B0 = rot[mb], B1 = rot[mb + 1], B2 = rot[mb + 2], B3 = rot[mb + 3],               \
               B4 = rot[mb + 4], B5 = rot[mb + 5], B6 = rot[mb + 6], B7 = rot[mb + 7],           \
               B8 = rot[mb + 8];
#define MATRICES_FROM_SPINS                                                                      \
  ROT_FROM_SPIN(wa0, wa1, wa2, A)                                                                \
  ROT_FROM_SPIN(wb0, wb1, wb2, B)
#define SCENE_OUTPUTS                                                                            \
  o[10][q] = Fx, o[11][q] = Fy, o[12][q] = Fz, o[13][q] = Tix, o[14][q] = Tiy, o[15][q] = Tiz;   \
  o[16][q] = Tjx, o[17][q] = Tjy, o[18][q] = Tjz;
#define STORE_OUTPUTS                                                                            \
  o[0][q] = Nix, o[1][q] = Niy, o[2][q] = Niz, o[3][q] = Njx, o[4][q] = Njy, o[5][q] = Njz;      \
  o[6][q] = ph, o[7][q] = Ur, o[8][q] = Us, o[9][q] = Ut;                                        \
  SCENE_OUTPUTS
#define STORE_BODY SCENE_INPUTS STORE_RECORD MATRICES_GATHERED CORE STORE_OUTPUTS
#define STORE_SPIN_BODY SCENE_INPUTS STORE_RECORD MATRICES_FROM_SPINS CORE STORE_OUTPUTS

// (3) contact-order: the records in the Contacts arrays (in place), only the spins gathered
#define ORDERED_BODY                                                                             \
  SCENE_INPUTS                                                                                   \
  const double x = c.nix[q], y = c.niy[q], z = c.niz[q], X = c.njx[q], Y = c.njy[q],             \
               Z = c.njz[q], ph0 = c.phi[q];                                                     \
  MATRICES_FROM_SPINS                                                                            \
  CORE                                                                                           \
  c.nix[q] = Nix, c.niy[q] = Niy, c.niz[q] = Niz, c.njx[q] = Njx, c.njy[q] = Njy, c.njz[q] = Njz; \
  c.phi[q] = ph, c.ur[q] = Ur, c.us[q] = Us, c.ut[q] = Ut;                                       \
  SCENE_OUTPUTS

// the loop's commit, in the contacts' order: contact q's force and torques (the soa loops'
// outputs o[10..18]) added to its grains, its spring energies `u` summed
DUSTAGG_ALWAYS_INLINE void add_to_grains(Scene &sc, int q, double ur, double us, double ut)
{
  const int a = sc.a[q], b = sc.b[q];
  for (int k = 0; k < 3; ++k) {
    sc.force[3 * a + k] += sc.o[10 + k][q];
    sc.force[3 * b + k] -= sc.o[10 + k][q];
    sc.torque[3 * a + k] += sc.o[13 + k][q];
    sc.torque[3 * b + k] += sc.o[16 + k][q];
  }
  sc.energy += ur + us + ut;
}

// the store layout's: the records written back to their slots too
void scene_commit(Scene &sc)
{
  for (int q = 0; q < sc.n; ++q) {
    double *rec = sc.store.data() + sc.off[q];
    for (int k = 0; k < 7; ++k) rec[k] = sc.o[k][q];
    for (int k = 0; k < 3; ++k) rec[friction::UT + k] = sc.o[7 + k][q];
    add_to_grains(sc, q, sc.o[7][q], sc.o[8][q], sc.o[9][q]);
  }
}

// the contact-ordered layout's (its records are already in place)
void ordered_commit(Scene &sc, const Contacts &c)
{
  for (int q = 0; q < sc.n; ++q) add_to_grains(sc, q, c.ur[q], c.us[q], c.ut[q]);
}

// the loops' views of the arrays: restrict-qualified element accessors
struct ContactsView {
  double *__restrict nix, *__restrict niy, *__restrict niz, *__restrict njx, *__restrict njy,
      *__restrict njz, *__restrict phi, *__restrict ur, *__restrict us, *__restrict ut,
      *__restrict fx, *__restrict fy, *__restrict fz, *__restrict tix, *__restrict tiy,
      *__restrict tiz, *__restrict tjx, *__restrict tjy, *__restrict tjz;
  const double *__restrict ncx, *__restrict ncy, *__restrict ncz, *__restrict d, *__restrict ri,
      *__restrict rj, *__restrict dwx, *__restrict dwy, *__restrict dwz;
  const double *mi[9], *mj[9];
};

ContactsView view(Contacts &c)
{
  ContactsView v{c.nix.data(), c.niy.data(), c.niz.data(), c.njx.data(), c.njy.data(),
                 c.njz.data(), c.phi.data(), c.ur.data(),  c.us.data(),  c.ut.data(),
                 c.fx.data(),  c.fy.data(),  c.fz.data(),  c.tix.data(), c.tiy.data(),
                 c.tiz.data(), c.tjx.data(), c.tjy.data(), c.tjz.data(), c.ncx.data(),
                 c.ncy.data(), c.ncz.data(), c.d.data(),   c.ri.data(),  c.rj.data(),
                 c.dwx.data(), c.dwy.data(), c.dwz.data(), {},           {}};
  for (int k = 0; k < 9; ++k) v.mi[k] = c.mi[k].data(), v.mj[k] = c.mj[k].data();
  return v;
}

struct SceneView {
  const int *__restrict a, *__restrict b;
  const long *__restrict off;
  const double *__restrict ncx, *__restrict ncy, *__restrict ncz, *__restrict d, *__restrict ri,
      *__restrict rj;
};

SceneView view(const Scene &sc)
{
  return SceneView{sc.a.data(),   sc.b.data(), sc.off.data(), sc.ncx.data(), sc.ncy.data(),
                   sc.ncz.data(), sc.d.data(), sc.ri.data(),  sc.rj.data()};
}

// what every scene loop starts with: the constants, the scene's arrays, the outputs
#define SCENE_SETUP                                                                              \
  CORE_CONSTANTS                                                                                 \
  const SceneView sc = view(s);                                                                  \
  const double *__restrict om = s.omega.data();                                                  \
  double *__restrict o[19];                                                                      \
  for (int k = 0; k < 19; ++k) o[k] = s.o[k].data();                                             \
  const int n = s.n;

// each layout's loop, compiled for the portable target and (x86-64, GCC or Clang) for AVX2
#define LAYOUT_LOOPS(TARGET, SUFFIX)                                                             \
  TARGET int contiguous##SUFFIX(const friction::Params &p, double dt, Contacts &cc)               \
  {                                                                                              \
    CORE_CONSTANTS                                                                               \
    const ContactsView c = view(cc);                                                             \
    const int n = cc.n;                                                                          \
    SIMD_LOOP(CONTIGUOUS_BODY)                                                                   \
    return (int) over;                                                                           \
  }                                                                                              \
  TARGET int store##SUFFIX(const friction::Params &p, double dt, Scene &s)                       \
  {                                                                                              \
    SCENE_SETUP                                                                                  \
    const double *__restrict st = s.store.data(), *__restrict rot = s.rot.data();                \
    SIMD_LOOP(STORE_BODY)                                                                        \
    scene_commit(s);                                                                             \
    return (int) over;                                                                           \
  }                                                                                              \
  TARGET int store_spins##SUFFIX(const friction::Params &p, double dt, Scene &s)                 \
  {                                                                                              \
    SCENE_SETUP                                                                                  \
    const double *__restrict st = s.store.data();                                                \
    SIMD_LOOP(STORE_SPIN_BODY)                                                                   \
    scene_commit(s);                                                                             \
    return (int) over;                                                                           \
  }                                                                                              \
  TARGET int ordered##SUFFIX(const friction::Params &p, double dt, Scene &s, Contacts &cc)       \
  {                                                                                              \
    SCENE_SETUP                                                                                  \
    const ContactsView c = view(cc);                                                             \
    SIMD_LOOP(ORDERED_BODY)                                                                      \
    ordered_commit(s, cc);                                                                       \
    return (int) over;                                                                           \
  }

LAYOUT_LOOPS(, _portable)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define HAVE_AVX2_VARIANT 1
LAYOUT_LOOPS(__attribute__((target("avx2"))), _avx2)
#endif

double seconds_since(std::chrono::steady_clock::time_point t)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

} // namespace

int main(int argc, char **argv)
{
  const int n = argc > 1 ? std::atoi(argv[1]) : 4000;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 2000;
  const int trials = argc > 3 ? std::atoi(argv[3]) : 7;
  if (n < 1 || steps < 1 || trials < 1) {
    std::fprintf(stderr, "friction_floor: N, steps and trials must be >= 1 (got %d %d %d)\n", n,
                 steps, trials);
    return 2;
  }
  // silica, 0.6 um grains (the benchmark scene's), all dofs at doc 4 stiffness
  const GrainMaterial g{0.025, 5.4e10, 0.17};
  const MixedMaterial m = mix(g, g);
  const double r = 0.6e-6;
  const jkr::Scales s = jkr::scales(m.jkr, 0.5 * r);
  friction::Options o;
  o.xi_crit = XI_CRIT_SI;
  const friction::Params p = friction::make_params(m, s, o);
  const double dt = 9.02088e-11; // bench_friction.py's step

  // contacts at equilibrium distance with pointers displaced well inside their limits, grains
  // spinning at ~100 rad/s (their rotation over `steps` stays far from every limit)
  std::mt19937_64 rng(42);
  std::normal_distribution<double> gauss;
  auto unit = [&](double *u) {
    double l;
    do {
      for (int k = 0; k < 3; ++k) u[k] = gauss(rng);
      l = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    } while (l < 1e-3);
    for (int k = 0; k < 3; ++k) u[k] /= l;
  };
  Contacts c;
  resize(c, n);
  std::vector<ProductContact> pc(n);
  for (int q = 0; q < n; ++q) {
    ProductContact &k = pc[q];
    std::memset(&k, 0, sizeof(k));
    unit(k.nc);
    k.ri = k.rj = r;
    k.d = 2.0 * r - s.delta0;
    double e1[3], e2[3];
    unit(e1);
    unit(e2);
    friction::init_pair(k.rec, k.nc);
    for (int j = 0; j < 3; ++j) { // small tangential offsets, renormalised
      k.rec[friction::NI + j] += 0.2 * p.zeta_crit / r * e1[j];
      k.rec[friction::NJ + j] += 0.2 * p.zeta_crit / r * e2[j];
    }
    for (double *v : {k.rec + friction::NI, k.rec + friction::NJ}) {
      const double l = std::sqrt(friction::dot(v, v));
      for (int j = 0; j < 3; ++j) v[j] /= l;
    }
    k.rec[friction::PHI] = 0.1 * p.phi_crit;
    unit(k.wi);
    unit(k.wj);
    for (int j = 0; j < 3; ++j) {
      k.wi[j] *= 1e2 * (1.0 + 1e-3 * q / n);
      k.wj[j] *= 1e2;
    }
    friction::rotation_matrix(k.wi, dt, k.mi);
    friction::rotation_matrix(k.wj, dt, k.mj);
  }
  const std::vector<ProductContact> start = pc;

  // the store's layout: n contacts among n/2 grains, each contact's partner among the next 20
  // grains (a neighbour list's locality), records in the grains' slots
  Scene sc;
  sc.ng = std::max(2, n / 2);
  sc.n = n;
  sc.rot.assign(9 * (size_t) sc.ng, 0.0);
  sc.omega.assign(3 * (size_t) sc.ng, 0.0);
  sc.store.assign((size_t) sc.ng * Scene::MAXC * Scene::SIZE, 0.0);
  sc.force.assign(3 * (size_t) sc.ng, 0.0);
  sc.torque.assign(3 * (size_t) sc.ng, 0.0);
  std::vector<int> used(sc.ng, 0);
  for (int gr = 0; gr < sc.ng; ++gr) {
    unit(&sc.omega[3 * gr]);
    for (int k = 0; k < 3; ++k) sc.omega[3 * gr + k] *= 1e2;
    friction::rotation_matrix(&sc.omega[3 * gr], dt, &sc.rot[9 * gr]);
  }
  for (int q = 0; q < n; ++q) {
    const ProductContact &k = pc[q];
    const int a = q % sc.ng, b = (a + 1 + (int) (rng() % 20)) % sc.ng;
    sc.a.push_back(a);
    sc.b.push_back(b);
    const int slot = used[a]++ % Scene::MAXC;
    sc.off.push_back(((long) a * Scene::MAXC + slot) * Scene::SIZE);
    sc.ncx.push_back(k.nc[0]), sc.ncy.push_back(k.nc[1]), sc.ncz.push_back(k.nc[2]);
    sc.d.push_back(k.d), sc.ri.push_back(k.ri), sc.rj.push_back(k.rj);
    std::memcpy(&sc.store[sc.off[q]], k.rec, Scene::SIZE * sizeof(double));
  }
  for (auto &v : sc.o) v.assign(n, 0.0);
  const Scene scene0 = sc;
  // the contact-ordered layout's records: the scene's, in contact order
  Contacts oc;
  auto load_ordered = [&]() {
    resize(oc, n);
    for (int q = 0; q < n; ++q) {
      const double *rec = &scene0.store[scene0.off[q]];
      oc.nix[q] = rec[0], oc.niy[q] = rec[1], oc.niz[q] = rec[2];
      oc.njx[q] = rec[3], oc.njy[q] = rec[4], oc.njz[q] = rec[5], oc.phi[q] = rec[6];
    }
  };

  // references: the product's kernels over 20 steps, in each layout
  long over = 0;
  for (int t = 0; t < 20; ++t) over += product(p, dt, pc);
  Scene ref = scene0;
  for (int t = 0; t < 20; ++t) over += product_scene(p, dt, ref);
#ifdef HAVE_AVX2_VARIANT
  const bool avx2 = __builtin_cpu_supports("avx2");
#else
  const bool avx2 = false;
#endif
  auto differs = [](const char *what) {
    std::fprintf(stderr, "friction_floor: %s differs from the plugin's kernels\n", what);
    return false;
  };
  auto contiguous_same = [&](const char *what) {
    for (int q = 0; q < n; ++q) {
      const ProductContact &k = pc[q];
      const double x[] = {k.rec[0], k.rec[1], k.rec[2], k.rec[3], k.rec[4], k.rec[5],
                          k.rec[friction::PHI], k.u[0], k.u[1], k.u[2], k.f[0], k.f[1], k.f[2],
                          k.ti[0], k.ti[1], k.ti[2], k.tj[0], k.tj[1], k.tj[2]};
      const double y[] = {c.nix[q], c.niy[q], c.niz[q], c.njx[q], c.njy[q], c.njz[q], c.phi[q],
                          c.ur[q],  c.us[q],  c.ut[q],  c.fx[q],  c.fy[q],  c.fz[q], c.tix[q],
                          c.tiy[q], c.tiz[q], c.tjx[q], c.tjy[q], c.tjz[q]};
      for (int j = 0; j < 19; ++j)
        if (!(x[j] == y[j])) return differs(what);
    }
    return true;
  };
  auto scene_same = [&](const Scene &x, const char *what) {
    if (x.store != ref.store || x.force != ref.force || x.torque != ref.torque ||
        !(x.energy == ref.energy))
      return differs(what);
    return true;
  };
  auto ordered_same = [&](const Scene &x, const char *what) {
    for (int q = 0; q < n; ++q) {
      const double *rec = &ref.store[ref.off[q]];
      const double v[] = {oc.nix[q], oc.niy[q], oc.niz[q], oc.njx[q], oc.njy[q], oc.njz[q],
                          oc.phi[q], oc.ur[q],  oc.us[q],  oc.ut[q]};
      for (int k = 0; k < 10; ++k)
        if (!(v[k] == rec[k < 7 ? k : friction::UT + k - 7])) return differs(what);
    }
    if (x.force != ref.force || x.torque != ref.torque || !(x.energy == ref.energy))
      return differs(what);
    return true;
  };

  // a layout's loop: reset, 20 steps, compared with its reference
  using Step = std::function<int()>;
  auto load_contiguous = [&]() {
    for (int q = 0; q < n; ++q) {
      const ProductContact &k = start[q];
      c.ncx[q] = k.nc[0], c.ncy[q] = k.nc[1], c.ncz[q] = k.nc[2];
      c.d[q] = k.d, c.ri[q] = k.ri, c.rj[q] = k.rj;
      for (int j = 0; j < 9; ++j) c.mi[j][q] = k.mi[j], c.mj[j][q] = k.mj[j];
      c.dwx[q] = k.wi[0] - k.wj[0], c.dwy[q] = k.wi[1] - k.wj[1], c.dwz[q] = k.wi[2] - k.wj[2];
      c.nix[q] = k.rec[0], c.niy[q] = k.rec[1], c.niz[q] = k.rec[2];
      c.njx[q] = k.rec[3], c.njy[q] = k.rec[4], c.njz[q] = k.rec[5];
      c.phi[q] = k.rec[friction::PHI];
    }
  };
  struct Row {
    const char *layout, *name;
    std::function<void()> reset; // the layout's start state
    Step step;
    std::function<bool(const char *)> same; // nullptr: the reference itself
  };
  auto reset_contiguous = [&]() { pc = start, load_contiguous(); };
  auto reset_scene = [&]() { sc = scene0; };
  auto reset_ordered = [&]() { sc = scene0, load_ordered(); };
  std::vector<Row> rows = {
      {"contiguous", "product", reset_contiguous, [&] { return product(p, dt, pc); }, nullptr},
      {"contiguous", "soa", reset_contiguous, [&] { return contiguous_portable(p, dt, c); },
       contiguous_same},
      {"store", "product", reset_scene, [&] { return product_scene(p, dt, sc); }, nullptr},
      {"store", "soa", reset_scene, [&] { return store_portable(p, dt, sc); },
       [&](const char *w) { return scene_same(sc, w); }},
      {"store-spins", "soa", reset_scene, [&] { return store_spins_portable(p, dt, sc); },
       [&](const char *w) { return scene_same(sc, w); }},
      {"contact-order", "soa", reset_ordered, [&] { return ordered_portable(p, dt, sc, oc); },
       [&](const char *w) { return ordered_same(sc, w); }},
  };
#ifdef HAVE_AVX2_VARIANT
  if (avx2) {
    rows.insert(rows.begin() + 2, {"contiguous", "soa-avx2", reset_contiguous,
                                   [&] { return contiguous_avx2(p, dt, c); }, contiguous_same});
    rows.insert(rows.begin() + 5, {"store", "soa-avx2", reset_scene,
                                   [&] { return store_avx2(p, dt, sc); },
                                   [&](const char *w) { return scene_same(sc, w); }});
    rows.insert(rows.begin() + 7, {"store-spins", "soa-avx2", reset_scene,
                                   [&] { return store_spins_avx2(p, dt, sc); },
                                   [&](const char *w) { return scene_same(sc, w); }});
    rows.push_back({"contact-order", "soa-avx2", reset_ordered,
                    [&] { return ordered_avx2(p, dt, sc, oc); },
                    [&](const char *w) { return ordered_same(sc, w); }});
  }
#endif
  // the commits alone, timed as rows of their own
  rows.push_back({"store", "commit", reset_scene, [&] {
                    scene_commit(sc);
                    return 0;
                  }, nullptr});
  rows.push_back({"contact-order", "commit", reset_ordered, [&] {
                    ordered_commit(sc, oc);
                    return 0;
                  }, nullptr});
  const std::vector<std::string> order = {"contiguous", "store", "store-spins", "contact-order"};
  std::stable_sort(rows.begin(), rows.end(), [&](const Row &x, const Row &y) {
    return std::find(order.begin(), order.end(), x.layout) <
           std::find(order.begin(), order.end(), y.layout);
  });
  // each checked row against its layout's reference (the contiguous rows reuse pc: its
  // reference state is recomputed after each of them)
  bool ok = true;
  for (const Row &row : rows) {
    if (!row.same) continue;
    std::string what = std::string(row.name) + " (" + row.layout + ")";
    row.reset();
    for (int t = 0; t < 20; ++t) over += row.step();
    if (std::string(row.layout) == "contiguous") { // the product's state after 20 steps
      pc = start;
      for (int t = 0; t < 20; ++t) product(p, dt, pc);
    }
    ok = row.same(what.c_str()) && ok;
  }
  if (!ok) return 1;

  // timings: median over trials of `steps` steps of all n contacts
  std::printf("friction_floor: %d contacts, %d steps, median of %d trials, ns per contact-step "
              "(all dofs, elastic path)\n", n, steps, trials);
  const char *about[][2] = {
      {"contiguous", "every input and output in arrays by contact, nothing gathered"},
      {"store", "records in the grains' slots, the grains' matrices and spins gathered, outputs "
                "committed per contact"},
      {"store-spins", "as store, the matrices rebuilt per contact from the spins"},
      {"contact-order", "records in contact order, only the spins gathered, matrices rebuilt "
                        "per contact"}};
  std::string layout;
  for (const Row &row : rows) {
    if (layout != row.layout) {
      layout = row.layout;
      for (const auto &a : about)
        if (layout == a[0]) std::printf(" layout %s: %s\n", a[0], a[1]);
    }
    std::vector<double> t(trials);
    for (int k = 0; k < trials; ++k) {
      row.reset();
      const auto t0 = std::chrono::steady_clock::now();
      for (int st = 0; st < steps; ++st) over += row.step();
      t[k] = seconds_since(t0) / ((double) steps * n) * 1e9;
    }
    std::sort(t.begin(), t.end());
    std::printf("  %-9s %8.3f   (spread %.0f%%)%s\n", row.name, t[trials / 2],
                100 * (t.back() - t.front()) / t[trials / 2],
                std::string(row.name) != "commit" ? ""
                : layout == "store" ? " of the rows above: records written back, forces and "
                                      "torques added"
                                    : " of the rows above: forces and torques added");
  }
  std::printf("  checked: every soa loop%s equal to the plugin's kernels bit for bit over 20 "
              "steps; limit crossings %ld (0: the elastic path throughout)\n",
              avx2 ? " (portable and AVX2)" : " (portable; no AVX2 here)", over);
  return over == 0 ? 0 : 1;
}
