/* fix damping/cundall: local non-viscous damping (Cundall 1987) for LIGGGHTS 3.8.

   F_d,k = -gamma |F_k| sign(v_k) on every translational DOF (gamma_l) and every
   rotational DOF (gamma_a: torque against angular velocity).  The force it damps
   is the total force present when this fix's post_force() runs, so it must come
   after every fix that adds force; init() warns about any that does not.  */

#include "fix_damping_cundall.h"

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "atom.h"
#include "comm.h"
#include "cundall_damping.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "restart_check.h"
#include "restart_record.h"
#include "style_args.h"
#include "update.h"
#include "variable.h"

using namespace LAMMPS_NS;
using namespace FixConst;
using soilbag::core::cundall_alpha_valid;
using soilbag::core::cundall_damp_dof;

namespace {

constexpr int kRecordVersion = 1;  // restart record: dissipated energy (translation, rotation), tracked flag

// Post-force fixes that do not add force, so they may come after this fix.
bool adds_no_force(const char *style) {
  static const char *const passive[] = {"enforce2d", "store/force", "stress/region"};
  for (const char *p : passive)
    if (!std::strcmp(style, p)) return true;
  return false;
}

#if defined(__SSE2__)
// The 2D sweep (the decks' case) with the two translational DOFs of an atom in
// one SSE2 register: half the instructions of the scalar loop.  Every
// operation is the scalar one's, in the same order per DOF (the force
// (-gamma |F|) sign0(v) added to F; the energy sums fv -= fd v, fk -= (fd h) F'
// booked x then y, atom after atom), so forces and sums are the same to the
// last bit.  kAll: the group is all (no mask test); kUniform: one scale for
// every type; kEnergy: book the energy terms.
struct Sweep2D {
  double *f, *torque;
  const double *v, *omega, *rmass, *radius, *scale;
  const int *mask, *type;
  int groupbit, nlocal;
  double gamma_lin, gamma_ang, dtf;
};

template <bool kAll, bool kUniform, bool kEnergy>
void sweep_2d(const Sweep2D &a, soilbag::core::DampingSums &trans, soilbag::core::DampingSums &rot) {
  const __m128d absmask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
  const __m128d one = _mm_set1_pd(1.0), zero = _mm_setzero_pd();
  double fvt = trans.fv, fkt = trans.fk, fvr = rot.fv, fkr = rot.fk;
  // locals: the stores into f and torque cannot alias them
  double *__restrict const f = a.f, *__restrict const torque = a.torque;
  const double *__restrict const v = a.v, *__restrict const omega = a.omega, *__restrict const rmass = a.rmass,
                               *__restrict const radius = a.radius, *__restrict const scale = a.scale;
  const int *__restrict const mask = a.mask, *__restrict const type = a.type;
  const int groupbit = a.groupbit, nlocal = a.nlocal;
  const double gamma_lin = a.gamma_lin, gamma_ang = a.gamma_ang, dtf = a.dtf;
  const double gl0 = gamma_lin * scale[1], ga0 = gamma_ang * scale[1];
  const double inv_inertia = 2.0;  // 1/0.5: disk
  for (int i = 0; i < nlocal; ++i) {
    if (!kAll && !(mask[i] & groupbit)) continue;
    double gl = gl0, ga = ga0;
    if (!kUniform) {
      const double sc = scale[type[i]];
      gl = gamma_lin * sc;
      ga = gamma_ang * sc;
    }
    double *fi = f + 3 * i, *ti = torque + 3 * i;
    const __m128d F = _mm_loadu_pd(fi), V = _mm_loadu_pd(v + 3 * i);
    const __m128d s0 = _mm_sub_pd(_mm_and_pd(_mm_cmpgt_pd(V, zero), one), _mm_and_pd(_mm_cmplt_pd(V, zero), one));
    const __m128d fd = _mm_mul_pd(_mm_mul_pd(_mm_set1_pd(-gl), _mm_and_pd(F, absmask)), s0);
    const __m128d Fn = _mm_add_pd(F, fd);
    _mm_storeu_pd(fi, Fn);
    const double w = omega[3 * i + 2];
    if (!kEnergy) {
      soilbag::core::cundall_damp_dof(ti[2], w, ga);
      continue;
    }
    const double r2 = radius[i] * radius[i];
    const double q = dtf / (rmass[i] * r2);
    const double hm = q * r2, hi = q * inv_inertia;
    const __m128d pv = _mm_mul_pd(fd, V);
    const __m128d pk = _mm_mul_pd(_mm_mul_pd(fd, _mm_set1_pd(hm)), Fn);
    fvt = (fvt - _mm_cvtsd_f64(pv)) - _mm_cvtsd_f64(_mm_unpackhi_pd(pv, pv));
    fkt = (fkt - _mm_cvtsd_f64(pk)) - _mm_cvtsd_f64(_mm_unpackhi_pd(pk, pk));
    const double fdr = soilbag::core::cundall_damping_force(ti[2], w, ga);
    ti[2] += fdr;
    fvr -= fdr * w;
    fkr -= fdr * hi * ti[2];
  }
  trans.fv = fvt;
  trans.fk = fkt;
  rot.fv = fvr;
  rot.fk = fkr;
}
#endif

}  // namespace

/* ---------------------------------------------------------------------- */

FixDampingCundall::FixDampingCundall(LAMMPS *lmp, int narg, char **arg)
    : soilbag::StyleFix(lmp, narg, arg), gamma_lin_(0.0), gamma_ang_(0.0), scale_var_index_(-1), nmax_(0),
      atom_scale_(nullptr), track_energy_(true), order_warned_(false) {
  dissipated_[0] = dissipated_[1] = pending_[0] = pending_[1] = 0.0;

  if (narg < 5)
    fail("expected 'fix ID group damping/cundall gamma_l gamma_a [scale type ratio | scale v_name] [energy yes|no]', got " +
         std::to_string(narg - 3) + " argument(s) after the style name");

  const char *names[2] = {"gamma_l", "gamma_a"};
  double *targets[2] = {&gamma_lin_, &gamma_ang_};
  const soilbag::StyleArgs args(lmp, "Fix", "damping/cundall", id);
  for (int k = 0; k < 2; ++k) {
    *targets[k] = args.number(arg[3 + k], names[k]);
    if (!cundall_alpha_valid(*targets[k]))
      fail(std::string(names[k]) + " must be in [0,1), got " + arg[3 + k]);
  }

  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    fail("needs per-atom radius, mass, omega and torque (atom_style granular or sphere)");

  type_scale_.assign(atom->ntypes + 1, 1.0);
  bool by_type = false;
  int iarg = 5;
  while (iarg < narg) {
    if (!std::strcmp(arg[iarg], "scale")) {
      if (iarg + 1 >= narg) fail("keyword 'scale' needs 'type ratio' or 'v_name'");
      if (!std::strncmp(arg[iarg + 1], "v_", 2)) {
        if (by_type) fail("keyword 'scale' cannot mix 'type ratio' and 'v_name'");
        if (!scale_var_.empty()) fail("keyword 'scale' with a variable may appear only once");
        scale_var_ = arg[iarg + 1] + 2;
        if (scale_var_.empty()) fail("keyword 'scale' got an empty variable name 'v_'");
        iarg += 2;
        continue;
      }
      if (!scale_var_.empty()) fail("keyword 'scale' cannot mix 'type ratio' and 'v_name'");
      if (iarg + 2 >= narg) fail("keyword 'scale' needs 'type ratio' or 'v_name'");
      long type = 0;
      double ratio = 0.0;
      if (!soilbag::parse_long(arg[iarg + 1], type) || type < 1 || type > atom->ntypes)
        fail("keyword 'scale': atom type must be an integer in 1.." + std::to_string(atom->ntypes) +
             ", got '" + arg[iarg + 1] + "'");
      if (!soilbag::parse_double(arg[iarg + 2], ratio) || ratio < 0.0)
        fail("keyword 'scale': ratio for type " + std::to_string(type) +
             " must be a finite number >= 0, got '" + arg[iarg + 2] + "'");
      if (!cundall_alpha_valid(gamma_lin_ * ratio) || !cundall_alpha_valid(gamma_ang_ * ratio))
        fail("keyword 'scale': ratio " + std::string(arg[iarg + 2]) + " for type " + std::to_string(type) +
             " makes a damping coefficient gamma*ratio >= 1");
      type_scale_[type] = ratio;
      by_type = true;
      iarg += 3;
    } else if (!std::strcmp(arg[iarg], "energy")) {
      if (iarg + 1 >= narg) fail("keyword 'energy' needs 'yes' or 'no'");
      if (!std::strcmp(arg[iarg + 1], "yes")) track_energy_ = true;
      else if (!std::strcmp(arg[iarg + 1], "no")) track_energy_ = false;
      else fail(std::string("keyword 'energy' needs 'yes' or 'no', got '") + arg[iarg + 1] + "'");
      iarg += 2;
    } else {
      fail(std::string("unknown keyword '") + arg[iarg] + "'");
    }
  }

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = 3;
  global_freq = 1;
  extscalar = 1;
  extvector = 1;
  restart_global = 1;
  dynamic_group_allow = 1;
}

FixDampingCundall::~FixDampingCundall() { memory->destroy(atom_scale_); }

int FixDampingCundall::setmask() { return POST_FORCE; }

void FixDampingCundall::fail(const std::string &msg) {
  soilbag::StyleArgs(lmp, "Fix", "damping/cundall", id).fail(msg);
}

/* ---------------------------------------------------------------------- */

void FixDampingCundall::init() {
  if (std::strncmp(update->integrate_style, "respa", 5) == 0)
    fail("run_style respa is not supported");
  if (!scale_var_.empty()) {
    scale_var_index_ = input->variable->find(const_cast<char *>(scale_var_.c_str()));
    if (scale_var_index_ < 0)
      fail("variable '" + scale_var_ + "' for keyword 'scale' does not exist");
    if (!input->variable->atomstyle(scale_var_index_))
      fail("variable '" + scale_var_ + "' for keyword 'scale' is not an atom-style variable");
  }
  check_fix_order();
  // the damping loop divides by m r^2: point particles have no rotational inertia
  int bad = 0;
  for (int i = 0; i < atom->nlocal; ++i)
    if ((atom->mask[i] & groupbit) && !(atom->radius[i] > 0.0 && atom->rmass[i] > 0.0 &&
                                        std::isfinite(atom->radius[i]) && std::isfinite(atom->rmass[i])))
      bad = 1;
  int any = 0;
  MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, world);
  if (any) fail("every particle of the group needs radius > 0 and mass > 0");
  check_overlap();
}

// Two damping fixes on one particle damp it twice (the second damps what the
// first left): an error, naming the first such particle and the other fix.
void FixDampingCundall::check_overlap() {
  const int me_index = modify->find_fix(id);
  for (int k = 0; k < me_index; ++k) {
    const Fix *other = modify->fix[k];
    if (std::strcmp(other->style, "damping/cundall") != 0) continue;
    int first = INT_MAX, first_all = INT_MAX;
    for (int i = 0; i < atom->nlocal; ++i)
      if ((atom->mask[i] & groupbit) && (atom->mask[i] & other->groupbit))
        first = std::min(first, static_cast<int>(atom->tag[i]));
    MPI_Allreduce(&first, &first_all, 1, MPI_INT, MPI_MIN, world);
    if (first_all != INT_MAX)
      fail(std::string("atom ID ") + std::to_string(first_all) + " is also damped by fix damping/cundall " +
           other->id + ": a particle may be damped by one fix damping/cundall only (give them disjoint groups)");
  }
}

// The damping force is a fraction of the force present when post_force() runs:
// a force added by a later fix is not damped, and the energy bookkeeping misses
// it.  Warn (on rank 0, at the first run that has one) naming every later fix
// that may add force.
void FixDampingCundall::check_fix_order() {
  const int me_index = modify->find_fix(id);
  std::string later;
  for (int j = me_index + 1; j < modify->nfix; ++j) {
    if (!(modify->fmask[j] & POST_FORCE)) continue;
    if (adds_no_force(modify->fix[j]->style)) continue;
    later += std::string(later.empty() ? "" : ", ") + modify->fix[j]->id + " (" + modify->fix[j]->style + ")";
  }
  if (!later.empty() && comm->me == 0 && !order_warned_) {
    order_warned_ = true;
    const std::string text = std::string("Fix damping/cundall ") + id + ": fix(es) " + later +
                             " come after it and may add force that is not damped; define fix "
                             "damping/cundall after all force-producing fixes";
    soilbag::warning(lmp, FLERR, text);
  }
}

// setup() damps the forces the first half kick of a run will use; its
// velocities are synchronous, so no half kick ends here.  What the previous
// run's last step expected for that half kick is replaced by this estimate.
void FixDampingCundall::setup(int) { damp(true); }

void FixDampingCundall::post_force(int) { damp(false); }

// Damps every DOF of the group.  Books the energy removed in the half kick that
// ends this step, plus what the previous step's force removed in the half kick
// that started it, so f_ID at the end of a step covers exactly [0, t_n].
void FixDampingCundall::damp(bool in_setup) {
  const int nlocal = atom->nlocal;
  if (nlocal == 0) {
    if (!in_setup) {
      dissipated_[0] += pending_[0];
      dissipated_[1] += pending_[1];
    }
    pending_[0] = pending_[1] = 0.0;
    return;
  }
  // The engine allocates per-atom 2D arrays as one contiguous block (Memory::create
  // and grow); flat indexing lets the loop run without a pointer load per row.
  double *f = atom->f[0], *torque = atom->torque[0];
  const double *v = atom->v[0], *omega = atom->omega[0];
  if (atom->f[nlocal - 1] != f + 3 * (nlocal - 1) || atom->torque[nlocal - 1] != torque + 3 * (nlocal - 1) ||
      atom->v[nlocal - 1] != v + 3 * (nlocal - 1) || atom->omega[nlocal - 1] != omega + 3 * (nlocal - 1))
    soilbag::error_one(lmp, FLERR, "Fix damping/cundall: per-atom arrays are not contiguous (engine layout changed)");
  const double *rmass = atom->rmass, *radius = atom->radius;
  const int *mask = atom->mask, *type = atom->type;
  const double dt = update->dt;
  const double dtf = 0.5 * dt * force->ftm2v;
  // Moment of inertia prefactor as in LIGGGHTS' fix nve/sphere: disk in 2D, sphere in 3D.
  const bool two_d = domain->dimension == 2;

  const double *scale = type_scale_.data();
  bool per_atom = false;
  if (scale_var_index_ >= 0) {
    if (atom->nmax > nmax_) {
      nmax_ = atom->nmax;
      memory->destroy(atom_scale_);
      memory->create(atom_scale_, nmax_, "damping/cundall:scale");
    }
    input->variable->compute_atom(scale_var_index_, igroup, atom_scale_, 1, 0);
    for (int i = 0; i < nlocal; ++i)
      if ((mask[i] & groupbit) &&
          (!cundall_alpha_valid(gamma_lin_ * atom_scale_[i]) || !cundall_alpha_valid(gamma_ang_ * atom_scale_[i]) ||
           !std::isfinite(atom_scale_[i]))) {
        const soilbag::StyleArgs args(lmp, "Fix", "damping/cundall", id);
        if (!std::isfinite(atom_scale_[i]))
          args.fail_one("variable '" + scale_var_ + "' for keyword 'scale' gives " +
                        soilbag::number_text(atom_scale_[i]) + " for atom ID " + std::to_string(atom->tag[i]) +
                        " at step " + args.step_text() + " (must be a finite number)");
        args.fail_one("scale variable '" + scale_var_ + "' gives " + std::to_string(atom_scale_[i]) +
                      " for atom ID " + std::to_string(atom->tag[i]) +
                      ", so a damping coefficient gamma*scale leaves [0,1)");
      }
    scale = atom_scale_;
    per_atom = true;
  }

  soilbag::core::DampingSums trans, rot;
  bool swept = false;
#if defined(__SSE2__)
  if (two_d && !per_atom) {
    const Sweep2D a{f, torque, v, omega, rmass, radius, scale, mask, type, groupbit, nlocal,
                    gamma_lin_, gamma_ang_, dtf};
    bool uniform = true;
    for (int t = 2; t <= atom->ntypes; ++t) uniform = uniform && scale[t] == scale[1];
    const bool all = igroup == 0;  // group all: every atom
    using Fn = void (*)(const Sweep2D &, soilbag::core::DampingSums &, soilbag::core::DampingSums &);
    static const Fn kernels[8] = {sweep_2d<false, false, false>, sweep_2d<false, false, true>,
                                  sweep_2d<false, true, false>,  sweep_2d<false, true, true>,
                                  sweep_2d<true, false, false>,  sweep_2d<true, false, true>,
                                  sweep_2d<true, true, false>,   sweep_2d<true, true, true>};
    kernels[4 * all + 2 * uniform + track_energy_](a, trans, rot);
    swept = true;
  }
#endif
  // One loop body, instantiated per dimension and per kind of scale factor so
  // the hot loop carries no invariant branches.
  auto sweep = [&](auto dim_tag, auto per_atom_tag, auto energy_tag) {
    constexpr bool kTwoD = decltype(dim_tag)::value;
    constexpr bool kPerAtom = decltype(per_atom_tag)::value;
    constexpr bool kEnergy = decltype(energy_tag)::value;
    const double inv_inertia = kTwoD ? 2.0 : 2.5;  // 1/0.5 (disk), 1/0.4 (sphere)
    for (int i = 0; i < nlocal; ++i) {
      if (!(mask[i] & groupbit)) continue;
      const double sc = scale[kPerAtom ? i : type[i]];
      const double gl = gamma_lin_ * sc, ga = gamma_ang_ * sc;
      double *fi = f + 3 * i, *ti = torque + 3 * i;
      const double *vi = v + 3 * i, *wi = omega + 3 * i;
      if (!kEnergy) {
        for (int k = 0; k < (kTwoD ? 2 : 3); ++k) cundall_damp_dof(fi[k], vi[k], gl);
        for (int k = kTwoD ? 2 : 0; k < 3; ++k) cundall_damp_dof(ti[k], wi[k], ga);
        continue;
      }
      // one division: dt/(2m) and dt/(2I) with I = inertia m r^2 (radius > 0: init())
      const double r2 = radius[i] * radius[i];
      const double q = dtf / (rmass[i] * r2);
      const double hm = q * r2, hi = q * inv_inertia;
      if (kTwoD) {
        cundall_damp_dof(fi[0], vi[0], gl, hm, trans);
        cundall_damp_dof(fi[1], vi[1], gl, hm, trans);
        cundall_damp_dof(ti[2], wi[2], ga, hi, rot);
      } else {
        for (int k = 0; k < 3; ++k) {
          cundall_damp_dof(fi[k], vi[k], gl, hm, trans);
          cundall_damp_dof(ti[k], wi[k], ga, hi, rot);
        }
      }
    }
  };
  using Yes = std::true_type;
  using No = std::false_type;
  if (!track_energy_) {
    if (swept) return;
    if (two_d) per_atom ? sweep(Yes{}, Yes{}, No{}) : sweep(Yes{}, No{}, No{});
    else per_atom ? sweep(No{}, Yes{}, No{}) : sweep(No{}, No{}, No{});
    return;
  }
  if (swept) {
  } else if (two_d) {
    per_atom ? sweep(Yes{}, Yes{}, Yes{}) : sweep(Yes{}, No{}, Yes{});
  } else {
    per_atom ? sweep(No{}, Yes{}, Yes{}) : sweep(No{}, No{}, Yes{});
  }

  const soilbag::core::DampedWork wt = soilbag::core::damped_work(trans, dt, in_setup);
  const soilbag::core::DampedWork wr = soilbag::core::damped_work(rot, dt, in_setup);
  if (!in_setup) {
    dissipated_[0] += pending_[0] + wt.now;
    dissipated_[1] += pending_[1] + wr.now;
  }
  pending_[0] = wt.next;
  pending_[1] = wr.next;
}

/* ---------------------------------------------------------------------- */

double FixDampingCundall::compute_scalar() {
  if (!track_energy_) fail("the dissipated energy is not tracked ('energy no'); remove 'energy no' to read f_" + std::string(id));
  double local = dissipated_[0] + dissipated_[1], total = 0.0;
  MPI_Allreduce(&local, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  return total;
}

double FixDampingCundall::compute_vector(int n) {
  if (!track_energy_) fail("the dissipated energy is not tracked ('energy no'); remove 'energy no' to read f_" + std::string(id));
  double total[2] = {0.0, 0.0};
  MPI_Allreduce(dissipated_, total, 2, MPI_DOUBLE, MPI_SUM, world);
  if (n == 0) return total[0] + total[1];
  return total[n - 1];
}

// Restart: the dissipated energy so far, so an energy balance continues across
// a restart.  Rank 0 carries the restored total; the others restart from zero.
// The pending half kick is not stored: the next run's setup recomputes it.
// The record carries the package's header (core/restart_record.h).
void FixDampingCundall::write_restart(FILE *fp) {
  double total[2] = {0.0, 0.0};  // translation, rotation
  MPI_Allreduce(dissipated_, total, 2, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me == 0) {
    const std::vector<double> list = soilbag::core::pack_record(
        soilbag::core::RecordStyle::kDampingCundall, kRecordVersion, {total[0], total[1], track_energy_ ? 1.0 : 0.0});
    const int size = static_cast<int>(list.size() * sizeof(double));
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list.data(), sizeof(double), list.size(), fp);
  }
}

void FixDampingCundall::restart(char *buf) {
  std::vector<double> v;
  const std::string problem = soilbag::core::unpack_record(buf, soilbag::restart_bytes(buf),
                                                           soilbag::core::RecordStyle::kDampingCundall, kRecordVersion, v);
  if (!problem.empty()) fail("the restart file's record of this fix " + problem);
  if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]))
    fail("the restart file's record of this fix holds " + std::to_string(v.size()) +
         " values or a non-finite energy; expected the dissipated energy of translation and rotation (damaged)");
  dissipated_[0] = comm->me == 0 ? v[0] : 0.0;
  dissipated_[1] = comm->me == 0 ? v[1] : 0.0;
}

// The restart file held dissipated energy of this style under other IDs only:
// say that this fix counts from zero and that state is not continued.
void FixDampingCundall::post_create() {
  if (recent_restart) return;
  const std::string other = soilbag::restart_style_under_id(lmp, this);
  const std::vector<std::string> ids = soilbag::restart_ids_of_style(lmp, style);
  if (comm->me != 0 || (ids.empty() && other.empty())) return;
  std::string text = std::string("Fix damping/cundall ") + id + ": ";
  if (!other.empty())
    text += "the restart file holds the state of a fix " + other + " with this ID, not of a fix damping/cundall; ";
  if (!ids.empty())
    text += "the restart file holds the dissipated energy of fix damping/cundall " + soilbag::quoted_list(ids) +
            ", none for '" + id + "'; ";
  text += "f_" + std::string(id) + " counts the dissipated energy from zero (use the same fix ID to continue it)";
  soilbag::warning(lmp, FLERR, text);
}

double FixDampingCundall::memory_usage() { return static_cast<double>(nmax_) * sizeof(double); }
