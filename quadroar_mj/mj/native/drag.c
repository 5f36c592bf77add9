/* Disk drag, native (the fast explicit path of quadroar_mj): the registry of models that quadroar_mj
   configured from Python, stepped by an mjcb_passive callback (qm_passive) or by the engine plugin of
   plugin.c, which is compiled into the same library.

   Two kinds of registered model:
   - diagonal (free space): for each disk site, its twist in the site frame (axes i1, i2, i3 of the
     disk, i3 the normal) from mj_objectVelocity, the wrench -c_k * velocity_k along those axes (c = the
     fluid's principal resistances, computed in Python by quadroar_mj.resistance), rotated to world
     components and applied at the disk centre;
   - general (pose dependent, e.g. walls): a resistance function (a numba cfunc compiled from the same
     kernel the Python fluid model uses) gives each disk's 6x6 world resistance R; the wrench is
     -R (v, w). With rematch set, a second function gives the disk body's matched mass and inertia for
     that R, written into the model for the next step, so that the explicit step stays stable as R
     grows (mj/regime.py, "matched" inertia).
   - coupled (interacting disks, e.g. the Stokes model): one function, given all the disks' poses and
     twists, gives R times the twists, R the full (6n, 6n) world resistance, and R's diagonal 6x6
     blocks (for the matched inertia), without R itself where the model can (quadroar_mj.resistance:
     interacting_wrench); the wrenches are minus the products.
   Any registered model may also carry rods (qm_register_rods: the Quadroar's I-frame, mj/frame.py):
   straight slender cylinders at sites, each moving rigidly with its site's body, their principal
   resistances (along, across, turn, spin) from a function of the rod's length (a numba cfunc compiled
   from quadroar_mj.resistance.rod_coefficients), the length a base plus up to two joints' positions (the
   body link stretches with the slides). They are added to the disks' drag on every path.
   Models that are not registered are handed to the callback that was installed before, if it was a
   native one. Registration happens from Python under a lock; stepping reads the registry only (and a
   rematching model writes its own bodies' inertia), so rollout threads may step different models. */

#include <string.h>
#include <mujoco/mujoco.h>

#include "qm.h"

#define QM_MAX_MODELS 256
#define QM_MAX_DISKS 64
#define QM_MAX_RODS 8

typedef void (*qm_resistance_fn)(double a, double mu, const double* xmat, const double* xpos,
                                 const double* params, int nparams, double* out);
typedef void (*qm_rod_fn)(double mu, double radius, double length, double* out);

typedef struct {
  const mjModel* model;
  int ndisk;
  int site[QM_MAX_DISKS];
  double coef[QM_MAX_DISKS][6];
  /* general path */
  qm_resistance_fn resistance;
  qm_matched_fn matched;
  /* coupled path */
  qm_coupled_fn coupled;
  double radius[QM_MAX_DISKS];
  double mu, dt;
  const double* params; /* owned by the registering Python object, alive while registered */
  int nparams;
  int plugin; /* stepped by the engine plugin (plugin.c), not by the callback */
  /* rods: site, axis (0, 1, 2 of the site frame), base length, up to two qpos addresses (-1: none) */
  int nrod;
  int rod_site[QM_MAX_RODS], rod_axis[QM_MAX_RODS], rod_qpos[QM_MAX_RODS][2];
  double rod_base[QM_MAX_RODS], rod_radius, rod_mu;
  qm_rod_fn rod;
} qm_entry;

static qm_entry qm_registry[QM_MAX_MODELS];
static int qm_count = 0;
static mjfGeneric qm_previous = NULL;

int qm_max_disks(void) { return QM_MAX_DISKS; }

/* Register (or replace) the disks of model m: sites (n,), coefs (n, 6). Returns 0, or -1 when full. */
int qm_register(const mjModel* m, int n, const int* sites, const double* coefs) {
  int slot = -1;
  if (n < 0 || n > QM_MAX_DISKS) return -1;
  for (int i = 0; i < qm_count; i++) {
    if (qm_registry[i].model == m) slot = i;
  }
  if (slot < 0) {
    if (qm_count == QM_MAX_MODELS) return -1;
    slot = qm_count;
  }
  qm_entry* e = &qm_registry[slot];
  e->resistance = NULL;
  e->matched = NULL;
  e->coupled = NULL;
  e->plugin = 0;
  e->nrod = 0;
  e->rod = NULL;
  e->ndisk = n;
  for (int k = 0; k < n; k++) {
    e->site[k] = sites[k];
    memcpy(e->coef[k], coefs + 6 * k, 6 * sizeof(double));
  }
  e->model = m;
  if (slot == qm_count) qm_count++;
  return 0;
}

/* The registered entry of m (qm_register made it) with the settings of the general and coupled paths. */
static qm_entry* qm_set_common(const mjModel* m, int n, const double* radii, double mu, const double* params,
                               int nparams, qm_matched_fn matched, double dt) {
  qm_entry* e = NULL;
  for (int i = 0; i < qm_count; i++)
    if (qm_registry[i].model == m) e = &qm_registry[i];
  for (int k = 0; k < n; k++) e->radius[k] = radii[k];
  e->mu = mu;
  e->dt = dt;
  e->params = params;
  e->nparams = nparams;
  e->matched = matched;
  return e;
}

/* Register model m on the general path: sites (n,), radii (n,), viscosity, the resistance function and
   its params (not copied: the caller keeps them alive until it unregisters m; the wall model's table is
   tens of thousands of numbers); matched (may be NULL) re-matches the disk inertia every step for the
   step dt. */
int qm_register_general(const mjModel* m, int n, const int* sites, const double* radii, double mu,
                        qm_resistance_fn resistance, const double* params, int nparams,
                        qm_matched_fn matched, double dt) {
  double zeros[6 * QM_MAX_DISKS] = {0};
  if (nparams < 0 || !resistance) return -1;
  if (qm_register(m, n, sites, zeros) != 0) return -1;
  qm_entry* e = qm_set_common(m, n, radii, mu, params, nparams, matched, dt);
  e->resistance = resistance;
  return 0;
}

int qm_max_coupled(void) { return QM_MAX_COUPLED; }

/* A resistance entry point at `count` configurations of n disks each (xmat count x n x 9, xpos count x n x
   3), into Rs (count x 6n x 6n): the analytic solver's batch of a swimmer's shapes (fluids.base.
   NativeResistance.shapes). Returns 0, or the first failing configuration's status. */
int qm_resistances(qm_resistance_entry fn, int count, int n, const double* radii, double mu, const double* xmat,
                   const double* xpos, const double* params, int nparams, double* Rs) {
  for (int k = 0; k < count; k++) {
    int status = fn(n, radii, mu, xmat + 9 * (size_t)n * k, xpos + 3 * (size_t)n * k, params, nparams,
                    Rs + 36 * (size_t)n * n * k);
    if (status != 0) return status;
  }
  return 0;
}

/* Register model m on the coupled path: sites (n,), radii (n,), viscosity, the function giving the
   resistance and its params (not copied, as for the general path); matched (may be NULL) re-matches each
   disk's inertia to its diagonal block every step for the step dt. Returns 0, or -1. */
int qm_register_coupled(const mjModel* m, int n, const int* sites, const double* radii, double mu,
                        qm_coupled_fn coupled, const double* params, int nparams, qm_matched_fn matched,
                        double dt) {
  double zeros[6 * QM_MAX_DISKS] = {0};
  if (n < 1 || n > QM_MAX_COUPLED || nparams < 0 || !coupled) return -1;
  if (qm_register(m, n, sites, zeros) != 0) return -1;
  qm_entry* e = qm_set_common(m, n, radii, mu, params, nparams, matched, dt);
  e->coupled = coupled;
  return 0;
}

/* One step of the coupled path for n disk sites (at most QM_MAX_COUPLED) of radii (n): their poses and
   world twists gathered, fn's wrenches applied with the minus sign at the sites, and with matched (may
   be NULL) each disk's inertia re-matched to its diagonal block for the step dt. The registry's coupled
   models and the plugin's own disk_walls (plugin.c) step through it. loads (may be NULL; nloads numbers,
   6n + 1 or more used): the fluid's wrenches on the disks (6n: force, torque, world components, about
   each centre) and the power they dissipate, the step's own, which the engine plugin keeps as its state
   (a run's energetics then need no evaluation of their own: mj.stepper). */
void qm_coupled_step(const mjModel* m, mjData* d, int n, const int* sites, const double* radii, double mu,
                     qm_coupled_fn fn, const double* params, int nparams, qm_matched_fn matched, double dt,
                     double* loads, int nloads) {
  double xmat[9 * QM_MAX_COUPLED], xpos[3 * QM_MAX_COUPLED], twist[6 * QM_MAX_COUPLED];
  double wrench[6 * QM_MAX_COUPLED], diag[36 * QM_MAX_COUPLED];
  for (int k = 0; k < n; k++) {
    int id = sites[k];
    mjtNum vel[6];
    memcpy(xmat + 9 * k, d->site_xmat + 9 * id, 9 * sizeof(double));
    memcpy(xpos + 3 * k, d->site_xpos + 3 * id, 3 * sizeof(double));
    mj_objectVelocity(m, d, mjOBJ_SITE, id, vel, 0); /* world: (angular, linear) */
    for (int j = 0; j < 3; j++) {
      twist[6 * k + j] = vel[3 + j];
      twist[6 * k + 3 + j] = vel[j];
    }
  }
  fn(n, radii, mu, xmat, xpos, twist, params, nparams, wrench, diag);
  if (loads && nloads >= 6 * n + 1) {
    double power = 0.0;
    for (int i = 0; i < 6 * n; i++) {
      loads[i] = -wrench[i];
      power += wrench[i] * twist[i];
    }
    loads[6 * n] = power;
  }
  for (int k = 0; k < n; k++) {
    int id = sites[k];
    double f[6];
    for (int i = 0; i < 6; i++) f[i] = -wrench[6 * k + i];
    int body = m->site_bodyid[id];
    mj_applyFT(m, d, f, f + 3, d->site_xpos + 3 * id, body, d->qfrc_passive);
    if (matched) {
      double mi[2];
      matched(diag + 36 * k, dt, mi);
      mjModel* mm = (mjModel*)m; /* the model's own disk bodies, for the next step */
      mm->body_mass[body] = mi[0];
      mm->body_inertia[3 * body] = mm->body_inertia[3 * body + 1] = mm->body_inertia[3 * body + 2] = mi[1];
    }
  }
}

static void qm_coupled_apply(const qm_entry* e, const mjModel* m, mjData* d, double* loads, int nloads) {
  qm_coupled_step(m, d, e->ndisk, e->site, e->radius, e->mu, e->coupled, e->params, e->nparams, e->matched, e->dt,
                  loads, nloads);
}

static void qm_general(const qm_entry* e, const mjModel* m, mjData* d) {
  for (int k = 0; k < e->ndisk; k++) {
    int id = e->site[k];
    mjtNum vel[6], twist[6], R[36], wrench[6];
    mj_objectVelocity(m, d, mjOBJ_SITE, id, vel, 0); /* world: (angular, linear) */
    for (int j = 0; j < 3; j++) {
      twist[j] = vel[3 + j];
      twist[3 + j] = vel[j];
    }
    e->resistance(e->radius[k], e->mu, d->site_xmat + 9 * id, d->site_xpos + 3 * id, e->params, e->nparams, R);
    for (int i = 0; i < 6; i++) {
      double acc = 0;
      for (int j = 0; j < 6; j++) acc += R[6 * i + j] * twist[j];
      wrench[i] = -acc;
    }
    int body = m->site_bodyid[id];
    mj_applyFT(m, d, wrench, wrench + 3, d->site_xpos + 3 * id, body, d->qfrc_passive);
    if (e->matched) {
      double mi[2];
      e->matched(R, e->dt, mi);
      mjModel* mm = (mjModel*)m; /* the registered model's own disk bodies, for the next step */
      mm->body_mass[body] = mi[0];
      mm->body_inertia[3 * body] = mm->body_inertia[3 * body + 1] = mm->body_inertia[3 * body + 2] = mi[1];
    }
  }
}

int qm_max_rods(void) { return QM_MAX_RODS; }

/* Give registered model m rods (n,): sites, axes (the rod's axis in its site frame), base lengths, qpos
   (2 n addresses, -1 for none; the length is the base plus those positions), the rods' radius, the
   viscosity and the function giving (along, across, turn, spin) for a length. Returns 0, or -1 when m is
   not registered or the rods do not fit. */
int qm_register_rods(const mjModel* m, int n, const int* sites, const int* axes, const double* base,
                     const int* qpos, double radius, double mu, qm_rod_fn fn) {
  qm_entry* e = NULL;
  for (int i = 0; i < qm_count; i++)
    if (qm_registry[i].model == m) e = &qm_registry[i];
  if (!e || n < 0 || n > QM_MAX_RODS || !fn) return -1;
  for (int k = 0; k < n; k++) {
    if (axes[k] < 0 || axes[k] > 2) return -1;
    e->rod_site[k] = sites[k];
    e->rod_axis[k] = axes[k];
    e->rod_base[k] = base[k];
    e->rod_qpos[k][0] = qpos[2 * k];
    e->rod_qpos[k][1] = qpos[2 * k + 1];
  }
  e->rod_radius = radius;
  e->rod_mu = mu;
  e->rod = fn;
  e->nrod = n;
  return 0;
}

/* The rods' drag: in each rod's site frame, minus its principal resistances times the site's twist. */
static void qm_rods_apply(const qm_entry* e, const mjModel* m, mjData* d) {
  for (int k = 0; k < e->nrod; k++) {
    int id = e->rod_site[k], axis = e->rod_axis[k];
    double length = e->rod_base[k], c[4];
    for (int j = 0; j < 2; j++)
      if (e->rod_qpos[k][j] >= 0) length += d->qpos[e->rod_qpos[k][j]];
    e->rod(e->rod_mu, e->rod_radius, length, c);
    mjtNum vel[6], local[6], force[3], torque[3];
    mj_objectVelocity(m, d, mjOBJ_SITE, id, vel, 1); /* local: (angular, linear) in the site frame */
    for (int j = 0; j < 3; j++) {
      local[j] = -(j == axis ? c[0] : c[1]) * vel[3 + j];
      local[3 + j] = -(j == axis ? c[3] : c[2]) * vel[j];
    }
    const mjtNum* R = d->site_xmat + 9 * id;
    mju_mulMatVec3(force, R, local);
    mju_mulMatVec3(torque, R, local + 3);
    mj_applyFT(m, d, force, torque, d->site_xpos + 3 * id, m->site_bodyid[id], d->qfrc_passive);
  }
}

/* Remove model m; returns how many models stay registered. */
int qm_unregister(const mjModel* m) {
  for (int i = 0; i < qm_count; i++) {
    if (qm_registry[i].model == m) {
      qm_registry[i] = qm_registry[qm_count - 1];
      qm_count--;
      break;
    }
  }
  return qm_count;
}

void qm_set_previous(mjfGeneric f) { qm_previous = f; }

/* Mark registered model m as stepped by the engine plugin (flag 1) or by the callback (0); -1 if m is
   not registered. */
int qm_mark_plugin(const mjModel* m, int flag) {
  for (int i = 0; i < qm_count; i++) {
    if (qm_registry[i].model == m) {
      qm_registry[i].plugin = flag;
      return 0;
    }
  }
  return -1;
}

/* Apply the drag registered for m (all three kinds) if m is marked for this path (plugin 1: the engine
   plugin, 0: the callback); returns 0 when it is not. The callback (qm_passive) and the engine plugin
   (plugin.c) step registered models through it, each only its own: a model is never dragged twice.
   loads, nloads: where the coupled path writes the step's loads (qm_coupled_step), or NULL. */
int qm_apply_registered(const mjModel* m, mjData* d, int plugin, double* loads, int nloads) {
  const qm_entry* e = NULL;
  for (int i = 0; i < qm_count; i++) {
    if (qm_registry[i].model == m) {
      e = &qm_registry[i];
      break;
    }
  }
  if (!e || e->plugin != plugin) return 0;
  if (e->nrod) qm_rods_apply(e, m, d);
  if (e->coupled) {
    qm_coupled_apply(e, m, d, loads, nloads);
    return 1;
  }
  if (e->resistance) {
    qm_general(e, m, d);
    return 1;
  }
  for (int k = 0; k < e->ndisk; k++) {
    int id = e->site[k];
    mjtNum vel[6], local[6], force[3], torque[3];
    /* local: (angular, linear) in the site frame, at the site */
    mj_objectVelocity(m, d, mjOBJ_SITE, id, vel, 1);
    for (int j = 0; j < 3; j++) {
      local[j] = -e->coef[k][j] * vel[3 + j];      /* force along i_j */
      local[3 + j] = -e->coef[k][3 + j] * vel[j];  /* torque about i_j */
    }
    const mjtNum* R = d->site_xmat + 9 * id;      /* world = R local, row major */
    mju_mulMatVec3(force, R, local);
    mju_mulMatVec3(torque, R, local + 3);
    mj_applyFT(m, d, force, torque, d->site_xpos + 3 * id, m->site_bodyid[id], d->qfrc_passive);
  }
  return 1;
}

/* The mjcb_passive callback: registered models, else the callback installed before (if native). */
void qm_passive(const mjModel* m, mjData* d) {
  if (!qm_apply_registered(m, d, 0, NULL, 0) && qm_previous) qm_previous(m, d);
}
