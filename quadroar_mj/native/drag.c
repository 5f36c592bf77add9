/* Free-space disk drag as a native mjcb_passive callback (the fast explicit path of quadroar_mj).

   For every registered model and each of its disk sites: the site's twist in the site frame (axes
   i1, i2, i3 of the disk, i3 the normal) from mj_objectVelocity, the wrench -c_k * velocity_k along
   those axes (c = the fluid's principal resistances, Happel & Brenner 5-4.29, computed in Python by
   quadroar_mj.resistance), rotated to world components and applied at the disk centre. Models that
   are not registered are handed to the callback that was installed before, if it was a native one.
   Registration happens from Python under a lock; stepping only reads the registry, so rollout
   threads may call this concurrently. */

#include <string.h>
#include <mujoco/mujoco.h>

#define QM_MAX_MODELS 256
#define QM_MAX_DISKS 64

typedef struct {
  const mjModel* model;
  int ndisk;
  int site[QM_MAX_DISKS];
  double coef[QM_MAX_DISKS][6];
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
  e->ndisk = n;
  for (int k = 0; k < n; k++) {
    e->site[k] = sites[k];
    memcpy(e->coef[k], coefs + 6 * k, 6 * sizeof(double));
  }
  e->model = m;
  if (slot == qm_count) qm_count++;
  return 0;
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

void qm_passive(const mjModel* m, mjData* d) {
  const qm_entry* e = NULL;
  for (int i = 0; i < qm_count; i++) {
    if (qm_registry[i].model == m) {
      e = &qm_registry[i];
      break;
    }
  }
  if (!e) {
    if (qm_previous) qm_previous(m, d);
    return;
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
}
