/* quadroar.lowre: the low-Reynolds-number fluid as a MuJoCo engine plugin (mjPLUGIN_PASSIVE).

   Declared in an MJCF file, it gives the bodies it names the drag of an inertia-negligible (Stokes)
   fluid, every step, in any MuJoCo host that has loaded this library (mj_loadPluginLibrary; Python's
   `import mujoco` loads it through quadroar_mj's "mujoco.plugins" entry point):

     <extension>
       <plugin plugin="quadroar.lowre">
         <instance name="fluid">
           <config key="viscosity" value="1"/>
           <config key="disks" value="D1 D2 D3 D4"/>
         </instance>
       </plugin>
     </extension>

   Each body is a site: its frame gives the body's axes and its size the body's dimensions.
   - disks: a thin disk of radius size[0], normal along the site's z (Happel & Brenner 5-4.29: the
     paper's tensors, (32/3) mu a edgewise, 16 mu a broadside, (32/3) mu a^3 in rotation);
   - spheres: radius size[0] (6 pi mu a, 8 pi mu a^3);
   - ellipsoids: semi-axes size[0..2] along the site's x, y, z (Oberbeck; Kim & Karrila, ch. 3: the
     depolarisation integrals as Carlson's symmetric elliptic integrals R_F and R_D);
   - capsules: radius size[0] and cylinder half-length size[1] along the site's z, given the resistance of
     the prolate spheroid of the same length and radius (semi-axes r, r, size[1] + r), whose slender limit
     is slender-body theory's.
   With no list given, every site named D<digits> is a disk (the Quadroar's convention).

   Config keys: viscosity (required unless model is host); disks, spheres, ellipsoids, capsules (site
   names separated by spaces); interactions: none (default) or rpy, the spheres coupled by the
   Rotne-Prager-Yamakawa mobility, translations and rotations (unequal radii and overlapping
   translations: Zuk et al., J. Fluid Mech. 741, R5, 2014); inertia: model (default, the masses as written) or matched, each dragged body's mass and
   inertia set at data creation to the step times the mean of its extreme resistances (so that the
   explicit step is stable; quadroar_mj's "matched" inertia); model: free_space (default, the resistances
   above), disk_walls (the disks near the plane walls of the walls key, four numbers a wall, n1 n2 n3
   offset, the plane n.x = offset with the fluid on n.x > offset: quadroar_mj's disk_walls model, in C,
   disk_walls.c; with inertia matched the disks' inertia is re-matched every step), or host, for models
   whose fluid quadroar_mj configures from Python (every fluid model, through the registry of drag.c):
   with host, a model that is not registered gets no drag.

   The force is explicit (MuJoCo does not differentiate plugin forces): bodies need inertia matched to
   their drag, or steps much shorter than mass / resistance. */

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "qm.h"

enum { QM_DISK, QM_SPHERE, QM_ELLIPSOID, QM_CAPSULE, QM_NSHAPE };
static const char* const qm_shape_keys[QM_NSHAPE] = {"disks", "spheres", "ellipsoids", "capsules"};

static const char* const qm_attributes[] = {"viscosity", "disks", "spheres", "ellipsoids", "capsules",
                                            "interactions", "inertia", "model", "walls", "loads"};

typedef struct {
  int n;         /* dragged bodies (sites) */
  int* site;     /* (n) */
  int* shape;    /* (n) */
  double* coef;  /* (n, 6): translation along the site's x, y, z, then rotation about them */
  double mu;
  int host;      /* model="host" */
  int rpy;       /* interactions="rpy" */
  int nsphere;
  int* sphere;    /* (nsphere): indices into site */
  double* mob;    /* (3 nsphere)^2 scratch: the mobility, then its Cholesky factor */
  double* rhs;    /* (3 nsphere) scratch */
  int walls;      /* model="disk_walls": the disks near the walls of params */
  int matched;    /* inertia="matched" (with disk_walls: re-matched every step) */
  double* params; /* disk_walls' parameters: wall_table.parameters of the walls, the table compiled in */
  int nparams;
  double* radius; /* (n) disk_walls' disk radii: the sites' size[0] */
} qm_plugin;

/* ---- Carlson's symmetric elliptic integrals (B. C. Carlson, Numer. Algorithms 10, 1995), by the
   duplication theorem; the series is cut where its error is below 1e-16. ---- */

double qm_carlson_rf(double x, double y, double z) {
  for (;;) {
    double a = (x + y + z) / 3.0;
    double dx = 1.0 - x / a, dy = 1.0 - y / a, dz = 1.0 - z / a;
    if (fmax(fabs(dx), fmax(fabs(dy), fabs(dz))) < 1e-3) {
      double e2 = dx * dy - dz * dz, e3 = dx * dy * dz;
      return (1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0) / sqrt(a);
    }
    double sx = sqrt(x), sy = sqrt(y), sz = sqrt(z);
    double lam = sx * sy + sy * sz + sz * sx;
    x = 0.25 * (x + lam);
    y = 0.25 * (y + lam);
    z = 0.25 * (z + lam);
  }
}

double qm_carlson_rd(double x, double y, double z) {
  double sum = 0.0, fac = 1.0;
  for (;;) {
    double a = (x + y + 3.0 * z) / 5.0;
    double dx = 1.0 - x / a, dy = 1.0 - y / a, dz = 1.0 - z / a;
    if (fmax(fabs(dx), fmax(fabs(dy), fabs(dz))) < 1e-3) {
      /* Carlson 1995, eq. (2.29) with X + Y + 3 Z = 0 */
      double ea = dx * dy, eb = dz * dz;
      double e2 = ea - 6.0 * eb, e3 = (3.0 * ea - 8.0 * eb) * dz, e4 = 3.0 * (ea - eb) * eb, e5 = ea * eb * dz;
      double series = 1.0 - 3.0 * e2 / 14.0 + e3 / 6.0 + 9.0 * e2 * e2 / 88.0 - 3.0 * e4 / 22.0 -
                      9.0 * e2 * e3 / 52.0 + 3.0 * e5 / 26.0;
      return 3.0 * sum + fac * series / (a * sqrt(a));
    }
    double sx = sqrt(x), sy = sqrt(y), sz = sqrt(z);
    double lam = sx * sy + sy * sz + sz * sx;
    sum += fac / (sz * (z + lam));
    fac *= 0.25;
    x = 0.25 * (x + lam);
    y = 0.25 * (y + lam);
    z = 0.25 * (z + lam);
  }
}

/* The resistances of an ellipsoid with semi-axes s (3) in viscosity mu, along and about its own axes:
   out (6). Translation along i: 16 pi mu / (chi + s_i^2 alpha_i); rotation about i:
   (16 pi mu / 3) (s_j^2 + s_k^2) / (s_j^2 alpha_j + s_k^2 alpha_k), with chi = 2 R_F(s^2) and
   alpha_i = (2/3) R_D(s_j^2, s_k^2, s_i^2). At most one semi-axis may be zero (a disk). */
void qm_ellipsoid_resistance(const double* s, double mu, double* out) {
  double q[3] = {s[0] * s[0], s[1] * s[1], s[2] * s[2]}, alpha[3];
  double chi = 2.0 * qm_carlson_rf(q[0], q[1], q[2]);
  for (int i = 0; i < 3; i++) {
    int j = (i + 1) % 3, k = (i + 2) % 3;
    /* alpha_i s_i^2 -> 0 as s_i -> 0: R_D's third argument zero is its pole, and it is multiplied by 0 */
    alpha[i] = q[i] > 0 ? (2.0 / 3.0) * qm_carlson_rd(q[j], q[k], q[i]) : 0.0;
  }
  for (int i = 0; i < 3; i++) {
    int j = (i + 1) % 3, k = (i + 2) % 3;
    out[i] = 16.0 * mjPI * mu / (chi + q[i] * alpha[i]);
    out[3 + i] = (16.0 * mjPI * mu / 3.0) * (q[j] + q[k]) / (q[j] * alpha[j] + q[k] * alpha[k]);
  }
}

/* The principal resistances (6) of one body of the given shape, site size s, viscosity mu. */
static void qm_shape_resistance(int shape, const double* s, double mu, double* out) {
  double a = s[0];
  if (shape == QM_DISK) {
    out[0] = out[1] = (32.0 / 3.0) * mu * a;
    out[2] = 16.0 * mu * a;
    out[3] = out[4] = out[5] = (32.0 / 3.0) * mu * a * a * a;
  } else if (shape == QM_SPHERE) {
    out[0] = out[1] = out[2] = 6.0 * mjPI * mu * a;
    out[3] = out[4] = out[5] = 8.0 * mjPI * mu * a * a * a;
  } else if (shape == QM_ELLIPSOID) {
    qm_ellipsoid_resistance(s, mu, out);
  } else {
    double axes[3] = {a, a, s[1] + a};
    qm_ellipsoid_resistance(axes, mu, out);
  }
}

/* The RPY mobility block between spheres of radii ai, aj at separation d (3), times 6 pi mu: out (3, 3).
   Zuk et al. 2014: apart (r > ai + aj), overlapping, and one inside the other. */
static void qm_rpy_block(double ai, double aj, const double* d, double* out) {
  double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), iso, dyad;
  if (r > ai + aj) {
    double s = (ai * ai + aj * aj) / (r * r);
    iso = 0.75 / r * (1.0 + s / 3.0);
    dyad = 0.75 / r * (1.0 - s);
  } else if (r > fabs(ai - aj)) {
    double g = (ai - aj) * (ai - aj), c = 1.0 / (ai * aj * 32.0 * r * r * r);
    iso = c * (16.0 * r * r * r * (ai + aj) - (g + 3.0 * r * r) * (g + 3.0 * r * r));
    dyad = c * 3.0 * (g - r * r) * (g - r * r);
  } else {
    iso = 1.0 / fmax(ai, aj);
    dyad = 0.0;
  }
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) out[3 * p + q] = iso * (p == q) + (r > 0 ? dyad * d[p] * d[q] / (r * r) : 0.0);
}

/* The grand RPY mobility of the spheres (6 ns)^2 into M, row and column blocks (U, Omega) per sphere:
   translation-translation as qm_rpy_block; between spheres apart (r > ai + aj) also the rotlet and its
   transpose, u_i = (tau_j x r) / (8 pi mu r^3) and w_i = (F_j x r) / (8 pi mu r^3), and
   w_i = (3 rr - I) tau_j / (16 pi mu r^3), r = x_i - x_j; each sphere's own rotation 1 / (8 pi mu a^3).
   Overlapping spheres keep their translations coupled (Zuk et al.) and their rotations apart. */
static void qm_rpy_mobility(const qm_plugin* p, const mjModel* m, const mjData* d, double* M) {
  int ns = p->nsphere, dim = 6 * ns;
  double mu = p->mu, c = 1.0 / (8.0 * mjPI * mu);
  memset(M, 0, sizeof(double) * dim * dim);
  for (int i = 0; i < ns; i++) {
    int si = p->site[p->sphere[i]];
    double ai = m->site_size[3 * si];
    for (int j = 0; j < ns; j++) {
      int sj = p->site[p->sphere[j]];
      double aj = m->site_size[3 * sj], r[3], tt[9], rr[9] = {0}, tr[9] = {0};
      for (int k = 0; k < 3; k++) r[k] = d->site_xpos[3 * si + k] - d->site_xpos[3 * sj + k];
      if (i == j) {
        for (int k = 0; k < 9; k++) tt[k] = (k % 4 == 0) ? 1.0 / ai : 0.0;
        for (int k = 0; k < 9; k++) rr[k] = (k % 4 == 0) ? c / (ai * ai * ai) : 0.0;
      } else {
        qm_rpy_block(ai, aj, r, tt);
        double dist = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        if (dist > ai + aj) {
          double c3 = c / (dist * dist * dist);
          /* -[r]x c3: (tau x r) = -r x tau */
          tr[1] = c3 * r[2], tr[2] = -c3 * r[1], tr[3] = -c3 * r[2], tr[5] = c3 * r[0], tr[6] = c3 * r[1],
          tr[7] = -c3 * r[0];
          for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) rr[3 * a + b] = 0.5 * c3 * (3.0 * r[a] * r[b] / (dist * dist) - (a == b));
        }
      }
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
          M[(6 * i + a) * dim + 6 * j + b] = tt[3 * a + b] / (6.0 * mjPI * mu);
          M[(6 * i + a) * dim + 6 * j + 3 + b] = tr[3 * a + b];     /* u_i from tau_j */
          M[(6 * i + 3 + a) * dim + 6 * j + b] = tr[3 * a + b];     /* w_i from F_j: the same -[r]x c3 */
          M[(6 * i + 3 + a) * dim + 6 * j + 3 + b] = rr[3 * a + b];
        }
    }
  }
}

/* The spheres' forces and torques with RPY interactions: (F, tau) = -M^-1 (U, Omega), their world
   velocities and angular velocities. Returns 0, or -1 when the mobility is not positive definite. */
static int qm_rpy_apply(const qm_plugin* p, const mjModel* m, mjData* d) {
  int ns = p->nsphere, dim = 6 * ns;
  double* M = p->mob;
  qm_rpy_mobility(p, m, d, M);
  for (int i = 0; i < ns; i++) {
    double vel[6];
    mj_objectVelocity(m, d, mjOBJ_SITE, p->site[p->sphere[i]], vel, 0); /* world: (angular, linear) */
    for (int k = 0; k < 3; k++) {
      p->rhs[6 * i + k] = vel[3 + k];
      p->rhs[6 * i + 3 + k] = vel[k];
    }
  }
  if (mju_cholFactor(M, dim, 0.0) != dim) return -1;
  mju_cholSolve(p->rhs, M, p->rhs, dim);
  for (int i = 0; i < ns; i++) {
    int si = p->site[p->sphere[i]];
    double force[3], torque[3];
    for (int k = 0; k < 3; k++) {
      force[k] = -p->rhs[6 * i + k];
      torque[k] = -p->rhs[6 * i + 3 + k];
    }
    mj_applyFT(m, d, force, torque, d->site_xpos + 3 * si, m->site_bodyid[si], d->qfrc_passive);
  }
  return 0;
}

/* ---- configuration ---- */

static double qm_viscosity(const mjModel* m, int instance) {
  const char* text = mj_getPluginConfig(m, instance, "viscosity");
  char* end = NULL;
  double mu = (text && *text) ? strtod(text, &end) : NAN;
  if (!text || !*text || (end && *end && !isspace((unsigned char)*end)) || !(mu > 0) || !isfinite(mu)) return NAN;
  return mu;
}

static int qm_is_disk_name(const char* name) {
  if (!name || name[0] != 'D' || !name[1]) return 0;
  for (const char* c = name + 1; *c; c++)
    if (!isdigit((unsigned char)*c)) return 0;
  return 1;
}

/* The sites of one config list (names separated by white space) appended to p; -1 (and a warning naming
   the site) for an unknown name. */
static int qm_add_sites(qm_plugin* p, const mjModel* m, const char* list, int shape) {
  char name[256];
  const char* c = list;
  while (c && *c) {
    while (*c && isspace((unsigned char)*c)) c++;
    int len = 0;
    while (c[len] && !isspace((unsigned char)c[len])) len++;
    if (!len) break;
    if (len >= (int)sizeof(name)) len = sizeof(name) - 1;
    memcpy(name, c, len);
    name[len] = 0;
    c += len;
    int id = mj_name2id(m, mjOBJ_SITE, name);
    if (id < 0) {
      mju_warning("quadroar.lowre: no site named '%s' (config key %s)", name, qm_shape_keys[shape]);
      return -1;
    }
    for (int b = 0; b < p->n; b++) {
      if (p->site[b] == id) {
        mju_warning("quadroar.lowre: site '%s' is listed twice (config key %s)", name, qm_shape_keys[shape]);
        return -1;
      }
    }
    p->site[p->n] = id;
    p->shape[p->n] = shape;
    p->n++;
  }
  return 0;
}

static void qm_free(qm_plugin* p) {
  if (!p) return;
  free(p->site);
  free(p->shape);
  free(p->coef);
  free(p->sphere);
  free(p->mob);
  free(p->rhs);
  free(p->params);
  free(p->radius);
  free(p);
}

static int qm_config_is(const mjModel* m, int instance, const char* key, const char* value, const char* other) {
  const char* text = mj_getPluginConfig(m, instance, key);
  if (!text || !*text || !strcmp(text, other)) return 0;
  if (!strcmp(text, value)) return 1;
  mju_warning("quadroar.lowre: config key %s must be %s or %s, got '%s'", key, other, value, text);
  return -1;
}

/* The model key: 0 free_space (default), 1 host, 2 disk_walls; -1 (and a warning) for anything else. */
static int qm_model_kind(const mjModel* m, int instance) {
  const char* text = mj_getPluginConfig(m, instance, "model");
  if (!text || !*text || !strcmp(text, "free_space")) return 0;
  if (!strcmp(text, "host")) return 1;
  if (!strcmp(text, "disk_walls")) return 2;
  mju_warning("quadroar.lowre: config key model must be free_space, host or disk_walls, got '%s'", text);
  return -1;
}

/* disk_walls' parameters (wall_table.parameters) from the walls key: four numbers a wall, (n, offset),
   the plane n.x = offset with the fluid on n.x > offset; the normals made unit, each wall's frame
   (t1, t2, n as columns, stokes.images.wall_frames), then the compiled-in table. 0, or -1 (and a warning
   naming the key). */
static int qm_wall_params(qm_plugin* p, const mjModel* m, int instance) {
  const char* text = mj_getPluginConfig(m, instance, "walls");
  double walls[4 * QM_MAX_WALLS];
  int count = 0;
  const char* c = text;
  while (c && *c) {
    char* end = NULL;
    while (*c && isspace((unsigned char)*c)) c++;
    if (!*c) break;
    double v = strtod(c, &end);
    if (end == c || !isfinite(v) || count == 4 * QM_MAX_WALLS) {
      mju_warning("quadroar.lowre: config key walls must be 4 finite numbers a wall (n1 n2 n3 offset), "
                  "at most %d walls", QM_MAX_WALLS);
      return -1;
    }
    walls[count++] = v;
    c = end;
  }
  if (count == 0 || count % 4) {
    mju_warning("quadroar.lowre: config key walls must be 4 numbers a wall (n1 n2 n3 offset), got %d numbers", count);
    return -1;
  }
  int nw = count / 4;
  p->nparams = 5 + 13 * nw + qm_wall_table_size;
  p->params = calloc(p->nparams, sizeof(double));
  if (!p->params) return -1;
  double* q = p->params;
  q[0] = nw;
  for (int k = 0; k < 4; k++) q[1 + k] = qm_wall_table_head[k];
  for (int w = 0; w < nw; w++) {
    double* n = walls + 4 * w;
    double norm = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(norm > 0)) {
      mju_warning("quadroar.lowre: config key walls: wall %d has a zero normal", w + 1);
      return -1;
    }
    for (int k = 0; k < 4; k++) q[5 + 4 * w + k] = n[k] / norm;
    const double* u = q + 5 + 4 * w;
    double e[3] = {0.0, 0.0, 0.0}, t[3], b[3];
    e[fabs(u[0]) < 0.9 ? 0 : 1] = 1.0;
    t[0] = u[1] * e[2] - u[2] * e[1];
    t[1] = u[2] * e[0] - u[0] * e[2];
    t[2] = u[0] * e[1] - u[1] * e[0];
    double tn = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    for (int k = 0; k < 3; k++) t[k] /= tn;
    b[0] = u[1] * t[2] - u[2] * t[1];
    b[1] = u[2] * t[0] - u[0] * t[2];
    b[2] = u[0] * t[1] - u[1] * t[0];
    double* Q = q + 5 + 4 * nw + 9 * w; /* row major, columns (t, n x t, n) */
    for (int r = 0; r < 3; r++) {
      Q[3 * r] = t[r];
      Q[3 * r + 1] = b[r];
      Q[3 * r + 2] = u[r];
    }
  }
  memcpy(q + 5 + 13 * nw, qm_wall_table, qm_wall_table_size * sizeof(double));
  return 0;
}

/* model disk_walls: the disks' wrenches from disk_walls.c, their inertia re-matched every step (matched). */
static void qm_walls_apply(const qm_plugin* p, const mjModel* m, mjData* d) {
  qm_coupled_step(m, d, p->n, p->site, p->radius, p->mu, qm_disk_walls_coupled, p->params, p->nparams,
                  p->matched ? qm_matched_mass : NULL, m->opt.timestep, NULL, 0);
}

/* The configuration of one instance, or NULL (after a warning that says why). */
static qm_plugin* qm_configure(const mjModel* m, int instance) {
  qm_plugin* p = calloc(1, sizeof(qm_plugin));
  int any = 0;
  if (!p) return NULL;
  int kind = qm_model_kind(m, instance);
  p->host = kind == 1;
  p->walls = kind == 2;
  p->rpy = qm_config_is(m, instance, "interactions", "rpy", "none");
  int matched = qm_config_is(m, instance, "inertia", "matched", "model");
  p->matched = matched == 1;
  double mu = qm_viscosity(m, instance);
  if (kind < 0 || p->rpy < 0 || matched < 0) goto fail;
  if (p->host) return p; /* quadroar_mj's registry applies the fluid */
  const char* walls = mj_getPluginConfig(m, instance, "walls");
  if (!p->walls && walls && *walls) {
    mju_warning("quadroar.lowre: config key walls needs model disk_walls");
    goto fail;
  }
  if (p->walls && qm_wall_params(p, m, instance) != 0) goto fail;
  p->mu = mu;
  if (isnan(mu)) {
    mju_warning("quadroar.lowre: config key viscosity must be a positive number");
    goto fail;
  }
  p->site = calloc(m->nsite + 1, sizeof(int) * QM_NSHAPE);
  p->shape = calloc(m->nsite + 1, sizeof(int) * QM_NSHAPE);
  if (!p->site || !p->shape) goto fail;
  for (int s = 0; s < QM_NSHAPE; s++) {
    const char* list = mj_getPluginConfig(m, instance, qm_shape_keys[s]);
    if (list && *list) {
      any = 1;
      if (qm_add_sites(p, m, list, s) != 0) goto fail;
    }
  }
  if (!any) {
    for (int i = 0; i < m->nsite; i++) {
      if (qm_is_disk_name(mj_id2name(m, mjOBJ_SITE, i))) {
        p->site[p->n] = i;
        p->shape[p->n++] = QM_DISK;
      }
    }
  }
  if (p->walls) {
    if (p->n > QM_MAX_COUPLED) {
      mju_warning("quadroar.lowre: model disk_walls takes at most %d disks, got %d", QM_MAX_COUPLED, p->n);
      goto fail;
    }
    p->radius = calloc(p->n + 1, sizeof(double));
    if (!p->radius) goto fail;
    for (int b = 0; b < p->n; b++) {
      p->radius[b] = m->site_size[3 * p->site[b]];
      if (p->shape[b] != QM_DISK) {
        mju_warning("quadroar.lowre: model disk_walls drags disks only (site '%s', config key %s)",
                    mj_id2name(m, mjOBJ_SITE, p->site[b]), qm_shape_keys[p->shape[b]]);
        goto fail;
      }
    }
  }
  p->coef = calloc(6 * (p->n + 1), sizeof(double));
  p->sphere = calloc(p->n + 1, sizeof(int));
  if (!p->coef || !p->sphere) goto fail;
  for (int b = 0; b < p->n; b++) {
    const double* size = m->site_size + 3 * p->site[b];
    double smallest = fmin(size[0], fmin(size[1], size[2]));
    if (!(size[0] > 0) || (p->shape[b] == QM_ELLIPSOID && !(smallest >= 0)) ||
        (p->shape[b] == QM_CAPSULE && !(size[1] >= 0))) {
      mju_warning("quadroar.lowre: site '%s' has no usable size", mj_id2name(m, mjOBJ_SITE, p->site[b]));
      goto fail;
    }
    qm_shape_resistance(p->shape[b], size, mu, p->coef + 6 * b);
    if (p->rpy && p->shape[b] == QM_SPHERE) p->sphere[p->nsphere++] = b;
  }
  if (p->nsphere) {
    int dim = 6 * p->nsphere;
    p->mob = calloc((size_t)dim * dim, sizeof(double));
    p->rhs = calloc(dim, sizeof(double));
    if (!p->mob || !p->rhs) goto fail;
  }
  if (matched == 1) {
    /* the step times the mean of the extreme resistances (mj/regime.py, matched inertia); the model is
       written into, as quadroar_mj's rematching does */
    mjModel* mm = (mjModel*)m;
    for (int b = 0; b < p->n; b++) {
      const double* c = p->coef + 6 * b;
      int body = m->site_bodyid[p->site[b]];
      double t = 0.5 * (fmin(c[0], fmin(c[1], c[2])) + fmax(c[0], fmax(c[1], c[2])));
      double r = 0.5 * (fmin(c[3], fmin(c[4], c[5])) + fmax(c[3], fmax(c[4], c[5])));
      mm->body_mass[body] = m->opt.timestep * t;
      mm->body_inertia[3 * body] = mm->body_inertia[3 * body + 1] = mm->body_inertia[3 * body + 2] =
          m->opt.timestep * r;
    }
  }
  return p;
fail:
  qm_free(p);
  return NULL;
}

/* ---- the plugin's methods ---- */

/* model host: the loads key's count of state numbers, where the registry's coupled path keeps each step's
   loads (qm_coupled_step; quadroar_mj's build declares 6 n + 1 for a coupled fluid); otherwise none. */
static int qm_nstate(const mjModel* m, int instance) {
  const char *text = mj_getPluginConfig(m, instance, "loads"), *kind = mj_getPluginConfig(m, instance, "model");
  if (!kind || strcmp(kind, "host") || !text || !*text) return 0; /* a bad model key: qm_configure says so */
  char* end = NULL;
  long count = strtol(text, &end, 10);
  if (*end || count < 0 || count > 6 * QM_MAX_COUPLED + 1) {
    mju_warning("quadroar.lowre: config key loads must be a count from 0 to %d, got '%s'", 6 * QM_MAX_COUPLED + 1, text);
    return 0;
  }
  return (int)count;
}

static int qm_init(const mjModel* m, mjData* d, int instance) {
  qm_plugin* p = qm_configure(m, instance);
  if (!p) return -1;
  d->plugin_data[instance] = (uintptr_t)p;
  return 0;
}

static void qm_destroy(mjData* d, int instance) {
  qm_free((qm_plugin*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void qm_reset(const mjModel* m, mjtNum* state, void* data, int instance) {}

static void qm_compute(const mjModel* m, mjData* d, int instance, int capability) {
  const qm_plugin* p = (const qm_plugin*)d->plugin_data[instance];
  if (!(capability & mjPLUGIN_PASSIVE) || !p) return;
  int nloads = m->plugin_statenum[instance];
  double* loads = nloads > 0 ? d->plugin_state + m->plugin_stateadr[instance] : NULL;
  if (qm_apply_registered(m, d, 1, loads, nloads) || p->host) return;
  if (p->walls) {
    qm_walls_apply(p, m, d);
    return;
  }
  for (int b = 0; b < p->n; b++) {
    if (p->rpy && p->shape[b] == QM_SPHERE) continue;
    int id = p->site[b];
    const double* c = p->coef + 6 * b;
    mjtNum vel[6], local[6], force[3], torque[3];
    mj_objectVelocity(m, d, mjOBJ_SITE, id, vel, 1); /* site frame: (angular, linear) */
    for (int j = 0; j < 3; j++) {
      local[j] = -c[j] * vel[3 + j];
      local[3 + j] = -c[3 + j] * vel[j];
    }
    const mjtNum* R = d->site_xmat + 9 * id;
    mju_mulMatVec3(force, R, local);
    mju_mulMatVec3(torque, R, local + 3);
    mj_applyFT(m, d, force, torque, d->site_xpos + 3 * id, m->site_bodyid[id], d->qfrc_passive);
  }
  if (p->nsphere && qm_rpy_apply(p, m, d) != 0)
    mju_warning("quadroar.lowre: the spheres' RPY mobility is not positive definite at time %g", d->time);
}

/* The principal resistances the instance applies to each body, for tests and tools: n bodies at most;
   writes sites (n) and coefs (n, 6); returns the number of bodies, or -1. */
int qm_plugin_bodies(const mjData* d, int instance, int n, int* sites, double* coefs) {
  const qm_plugin* p = (const qm_plugin*)d->plugin_data[instance];
  if (!p) return -1;
  for (int b = 0; b < p->n && b < n; b++) {
    sites[b] = p->site[b];
    memcpy(coefs + 6 * b, p->coef + 6 * b, 6 * sizeof(double));
  }
  return p->n;
}

const char* qm_plugin_name(void) { return "quadroar.lowre"; }

mjPLUGIN_LIB_INIT(quadroar_lowre) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = "quadroar.lowre";
  plugin.capabilityflags |= mjPLUGIN_PASSIVE;
  plugin.nattribute = sizeof(qm_attributes) / sizeof(qm_attributes[0]);
  plugin.attributes = qm_attributes;
  plugin.nstate = qm_nstate;
  plugin.init = qm_init;
  plugin.destroy = qm_destroy;
  plugin.reset = qm_reset;
  plugin.compute = qm_compute;
  mjp_registerPlugin(&plugin);
}
