/* What the native library's files share (drag.c, plugin.c, disk_walls.c, stokes_walls.c): the coupled path's limits,
   the entry points' signatures, and the functions one file calls in another. */

#ifndef QM_H
#define QM_H

#include <mujoco/mujoco.h>

#define QM_MAX_COUPLED 16 /* disks on the coupled path, disk_walls.c's included */
#define QM_MAX_WALLS 64   /* walls of disk_walls.c (fluids.disk_walls.NATIVE_MAX_WALLS) */

/* given n disks' poses and twists: R times the twists and R's diagonal 6x6 blocks (resistance.COUPLED_SIG) */
typedef void (*qm_coupled_fn)(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                              const double* twist, const double* params, int nparams, double* wrench,
                              double* diag);
/* a model's R itself (6n x 6n, row major) from the same params: 0 where it did (FluidModel.native_resistance_entry) */
typedef int (*qm_resistance_entry)(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                                   const double* params, int nparams, double* R);
/* the matched (mass, inertia) of a disk's 6x6 resistance for the step dt */
typedef void (*qm_matched_fn)(const double* R, double dt, double* out);

/* drag.c */
int qm_apply_registered(const mjModel* m, mjData* d, int plugin, double* loads, int nloads);
void qm_coupled_step(const mjModel* m, mjData* d, int n, const int* sites, const double* radii, double mu,
                     qm_coupled_fn fn, const double* params, int nparams, qm_matched_fn matched, double dt,
                     double* loads, int nloads);

/* disk_walls.c */
void qm_disk_walls_coupled(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                           const double* twist, const double* params, int nparams, double* wrench,
                           double* diag);
void qm_matched_mass(const double* R, double dt, double* out);
/* the rim gap of a disk (radius a, site matrix F, centre) above a wall (n, offset): walls.rim_gap */
double qm_rim_gap(double a, const double* F, const double* centre, const double* wall);

/* stokes_walls.c */
void qm_stokes_walls_coupled(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                             const double* twist, const double* params, int nparams, double* wrench,
                             double* diag);

/* the table's generated source (mj/native/__init__.py: _wall_table_source) */
extern const double qm_wall_table_head[4];
extern const int qm_wall_table_size;
extern const double qm_wall_table[];

#endif
