/* fluid.model stokes in C. Near plane walls: the native callback's and the engine plugin's coupled entry
   point (qm_coupled_fn of drag.c) for disks above no-slip walls, so that a MuJoCo run near walls in
   Stokes flow compiles no kernel for its steps (numba took 30-40 s for this path's first run, against
   well under a second of C compiler), and R itself for the analytic backend (qm_stokes_walls_resistance).
   In free space (the second half of the file): fluids.stokes.solver's assembly and solve for a frameless
   swimmer, R of one configuration (drag.c's qm_resistances takes it over a batch of the analytic solver's
   shapes).

   It is quadroar_mj.fluids.stokes.near_wall.wall_resistance (the analytic backend's path; that module's
   and images.py's and wall_rules.py's docstrings give the model), step for step:
   - each disk's degree from its rim gap and tilt to the nearest wall (wall_rules.disk_degree,
     nearest_wall), its points and weighted basis on its degree's default rule (wall_rules.disk_points);
   - its own block: the free-space self block (exact, from params) plus the walls' images on a rule
     refined near the walls, or graded towards the rim point nearest a wall for a tilted disk
     (wall_rules.own_rule, images.own_image_block), its densities above the far degree eliminated when no
     other disk is close (near_wall._eliminate); or, for such a lone disk near one wall, that reduced block
     from own_table's packed table where it serves (own_table.block: sw_table_block);
   - the blocks between disks, the Stokeslet and the images together (images.image_block), at the full
     degrees between close disks and at the far degree otherwise;
   - R = B^T A^-1 B by one Cholesky factor with the unloaded densities first (linalg.cholesky_solve_gram).
   params is WallSolver.native_params (near_wall._pack's layout). The arithmetic is the kernels' with
   reassociated sums (the file is compiled with the fast-math flags of the numba kernels' FINITE level,
   mj/native/__init__.py), so R agrees with the compiled Python to round-off, not bit for bit;
   tests/test_stokes_walls_native.py holds the two together and checks the constants below against the
   Python ones. */

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "qm.h"

#define SW_HEAD 5                 /* near_wall._HEAD */
#define SW_ROW 7                  /* near_wall._ROW */
#define SW_CLOSE 2.5              /* near_wall.CLOSE */
#define SW_FAR_DEGREE 2           /* discretization.DEFAULT_DEGREE */
#define SW_LEGENDRE_FROM 9        /* discretization.LEGENDRE_FROM */
#define SW_FILM 0.15              /* wall_rules.FILM */
#define SW_NEAR 0.4               /* wall_rules.NEAR */
#define SW_MIDDLE 2.0             /* wall_rules.MIDDLE */
#define SW_TILTED_FROM 0.3        /* wall_rules.TILTED_FROM */
#define SW_GRADED_TILT 0.8        /* wall_rules.GRADED_TILT */
#define SW_TABLE_FLOOR 0.1        /* own_table.FLOOR */
#define SW_TABLE_PATCH 7          /* own_table._PATCH */

/* The hot loops also in a version for AVX2 and FMA (x86-64-v3), chosen when the library is loaded, as numba
   compiles for the host's own instructions; elsewhere the compiler's default. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__)
#define SW_HOT __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define SW_HOT
#endif

enum { SW_OK = 0, SW_TOUCH = 1, SW_INDEFINITE = 2, SW_NOMEM = 3 };

static int imin(int a, int b) { return a < b ? a : b; }
static int imax(int a, int b) { return a > b ? a : b; }

/* wall_rules.disk_degree */
static int sw_disk_degree(int top, double gap, int tilted) {
  if (gap < SW_FILM) return top;
  int far = imin(top, imax(SW_FAR_DEGREE, top - 4));
  if (gap >= SW_MIDDLE) return far;
  int d = gap < SW_NEAR ? imin(top, imax(4, top - 1)) : imin(top, imax(4, top - 2));
  if (tilted && gap >= SW_TILTED_FROM) return imax(far, d - 1);
  return d;
}

/* wall_rules.nearest_wall: the rim gap (radii) to the nearest wall; tilted, the tilt's sine and phi0 */
static double sw_nearest_wall(const double* c, const double* E, double a, const double* walls, int W,
                              int* tilted, double* sin_tilt, double* phi0) {
  int nearest = 0;
  double best = INFINITY, second = INFINITY;
  for (int w = 0; w < W; w++) {
    double g = qm_rim_gap(a, E, c, walls + 4 * w) / a;
    if (g < best) {
      second = best;
      best = g;
      nearest = w;
    } else if (g < second) {
      second = g;
    }
  }
  const double* n = walls + 4 * nearest;
  double ct = n[0] * E[2] + n[1] * E[5] + n[2] * E[8];
  *sin_tilt = sqrt(fmax(0.0, 1.0 - ct * ct));
  double d0 = n[0] * E[0] + n[1] * E[3] + n[2] * E[6];
  double d1 = n[0] * E[1] + n[1] * E[4] + n[2] * E[7];
  *tilted = *sin_tilt >= sin(SW_GRADED_TILT) && second >= SW_MIDDLE;
  *phi0 = atan2(-d1, -d0);
  return best;
}

/* wall_rules.refined_rule */
static void sw_refined_rule(int radial, int angular, double gap, double refine, int* rad, int* ang) {
  double g = fmin(fmax(gap, 1e-3), 1.0);
  double film = 1.0 + 0.5 * fmin(1.0, fmax(0.0, log(0.1 / g) / log(5.0)));
  double scale = refine * film / g;
  *rad = imax(radial, (int)ceil(1.5 * scale));
  *ang = imax(angular, 2 * (int)ceil(3.0 * scale));
}

/* wall_rules.gauss_legendre: n nodes ascending, weights */
static void sw_gauss_legendre(int n, double* x, double* w) {
  for (int i = 0; i < (n + 1) / 2; i++) {
    double z = cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 1.0;
    for (int it = 0; it < 100; it++) {
      double p1 = 1.0, p0 = 0.0;
      for (int j = 1; j <= n; j++) {
        double p = ((2.0 * j - 1.0) * z * p1 - (j - 1.0) * p0) / j;
        p0 = p1;
        p1 = p;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      double step = p1 / dp;
      z -= step;
      if (fabs(step) < 1e-16) break;
    }
    x[i] = -z;
    x[n - 1 - i] = z;
    w[i] = w[n - 1 - i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
}

/* A rule on the unit disk: Q points (xi, eta) and weights w, owned. */
typedef struct {
  int Q;
  double *xi, *eta, *w;
} sw_rule;

static int sw_rule_alloc(sw_rule* r, int Q) {
  r->Q = Q;
  r->xi = malloc(3 * (size_t)Q * sizeof(double));
  r->eta = r->xi + Q;
  r->w = r->xi + 2 * Q;
  return r->xi != NULL;
}

/* A product rule's start: r allocated for radial x angular points, and the 2 radial-point Gauss-Legendre
   rule (nodes, then weights, owned by the caller); NULL, nothing allocated, without memory. */
static double* sw_product_start(int radial, int angular, sw_rule* r) {
  double* v = malloc(4 * (size_t)radial * sizeof(double));
  if (!v || !sw_rule_alloc(r, radial * angular)) {
    free(v);
    return NULL;
  }
  sw_gauss_legendre(2 * radial, v, v + 2 * radial);
  return v;
}

/* wall_rules.product_rule */
static int sw_product_rule(int radial, int angular, sw_rule* r) {
  double* v = sw_product_start(radial, angular, r);
  if (!v) return 0;
  double* wv = v + 2 * radial;
  int q = 0;
  for (int i = radial; i < 2 * radial; i++) {
    double rho = sqrt(1.0 - v[i] * v[i]);
    for (int j = 0; j < angular; j++) {
      double phi = (j + 0.5) * (2.0 * M_PI / angular);
      r->xi[q] = rho * cos(phi);
      r->eta[q] = rho * sin(phi);
      r->w[q] = wv[i] * (2.0 * M_PI / angular);
      q++;
    }
  }
  free(v);
  return 1;
}

/* wall_rules.graded_points */
static void sw_graded_points(double gap, double refine, int* radial, int* angular) {
  if (gap >= 0.3) {
    *radial = (int)ceil(refine * 3.0);
    *angular = (int)ceil(refine * 16.0);
    return;
  }
  double rd = gap >= 0.2 ? 4.0 : 4.0 + 3.0 * log2(0.2 / fmax(gap, 1e-3));
  *radial = (int)ceil(refine * rd);
  *angular = imax((int)ceil(refine * 20.0), 4 * *radial);
}

/* wall_rules.graded_rule */
static int sw_graded_rule(int radial, int angular, double gap, double sin_tilt, double phi0, sw_rule* r) {
  double b = sqrt(2.0 * fmax(gap, 1e-3) / sin_tilt), lam = fmin(b, 1.0), mu = asinh(1.0 / b);
  double* u = sw_product_start(radial, angular, r);
  if (!u) return 0;
  double* wu = u + 2 * radial;
  double dt = 2.0 * M_PI / angular;
  int q = 0;
  for (int i = radial; i < 2 * radial; i++) {
    double v = b * sinh(mu * u[i]), wv = wu[i] * b * mu * cosh(mu * u[i]);
    double rho = sqrt(fmax(0.0, 1.0 - v * v));
    for (int j = 0; j < angular; j++) {
      double t = (j + 0.5) * dt - M_PI, c = cos(0.5 * t), sn = sin(0.5 * t);
      double phi = phi0 + 2.0 * atan2(lam * sn, c);
      r->xi[q] = rho * cos(phi);
      r->eta[q] = rho * sin(phi);
      r->w[q] = wv * dt * lam / (c * c + lam * lam * sn * sn);
      q++;
    }
  }
  free(u);
  return 1;
}

/* wall_rules.own_rule */
static int sw_own_rule(double gap, int radial, int angular, double refine, int tilted, double sin_tilt,
                       double phi0, sw_rule* r) {
  int rad, ang;
  sw_refined_rule(radial, angular, gap, refine, &rad, &ang);
  if (tilted) {
    int gr, ga;
    sw_graded_points(gap, refine, &gr, &ga);
    if (gr * ga < rad * ang) return sw_graded_rule(gr, ga, gap, sin_tilt, phi0, r);
  }
  return sw_product_rule(rad, ang, r);
}

/* One degree's data in params (near_wall._unpack). */
typedef struct {
  int K, Q, radial, angular;
  const double *C, *A0, *mom, *rule; /* K x K, 3K x 3K, 3 x K, 3 x Q */
} sw_degree;

static sw_degree sw_unpack(const double* p, int d) {
  sw_degree g;
  const double* row = p + SW_HEAD + SW_ROW * (d - 1);
  g.K = (d + 1) * (d + 2) / 2;
  g.C = p + (long)row[0];
  g.A0 = p + (long)row[1];
  g.mom = p + (long)row[2];
  g.rule = p + (long)row[3];
  g.Q = (int)row[4];
  g.radial = (int)row[5];
  g.angular = (int)row[6];
  return g;
}

/* A disk's points X (Q x 3) and weighted basis Wp (Q x K) on a rule (wall_rules.disk_points). */
typedef struct {
  int Q, K;
  double *X, *Wp;
} sw_points;

static int sw_disk_points(const double* centre, const double* E, double a, int degree, const double* rxi,
                          const double* reta, const double* rw, int Q, const double* C, int K, sw_points* out) {
  double px[32], py[32], mono[600];
  if (degree > 30 || K > 600) return 0;
  out->Q = Q;
  out->K = K;
  out->X = malloc((size_t)Q * (3 + K) * sizeof(double));
  if (!out->X) return 0;
  out->Wp = out->X + 3 * (size_t)Q;
  memset(out->Wp, 0, (size_t)Q * K * sizeof(double));
  for (int q = 0; q < Q; q++) {
    double xi = rxi[q], eta = reta[q];
    px[0] = py[0] = 1.0;
    if (degree >= SW_LEGENDRE_FROM) {
      px[1] = xi;
      py[1] = eta;
      for (int d = 1; d < degree; d++) {
        px[d + 1] = ((2 * d + 1) * xi * px[d] - d * px[d - 1]) / (d + 1);
        py[d + 1] = ((2 * d + 1) * eta * py[d] - d * py[d - 1]) / (d + 1);
      }
    } else {
      for (int d = 1; d <= degree; d++) {
        px[d] = px[d - 1] * xi;
        py[d] = py[d - 1] * eta;
      }
    }
    int m = 0;
    for (int d = 0; d <= degree; d++)
      for (int pp = d; pp >= 0; pp--) mono[m++] = px[pp] * py[d - pp];
    double wq = a * a * rw[q], *W = out->Wp + (size_t)q * K;
    for (int mm = 0; mm < K; mm++) {
      double f = wq * mono[mm];
      for (int k = 0; k < K; k++) W[k] += f * C[mm * K + k];
    }
    for (int c = 0; c < 3; c++) out->X[3 * q + c] = centre[c] + a * (xi * E[3 * c] + eta * E[3 * c + 1]);
  }
  return 1;
}

/* images._image_entries, from the point x to the points y (both in one wall's coordinates, y component-major,
   len of them): the image kernel's eight distinct entries g00, g01, g11, g02, g12, g20, g21, g22 (times
   8 pi mu) into the rows g0..g7. A loop of its own whose arguments are restrict each, so that it vectorises
   (with the rows as offsets of one pointer GCC 12 does not). */
SW_HOT static void sw_image_row(int len, double x0, double x1, double x2, const double* restrict y0,
                                const double* restrict y1, const double* restrict y2, double* restrict g0,
                                double* restrict g1, double* restrict g2, double* restrict g3, double* restrict g4,
                                double* restrict g5, double* restrict g6, double* restrict g7) {
  for (int s = 0; s < len; s++) {
    double h = y2[s], R0 = x0 - y0[s], R1 = x1 - y1[s], R2 = x2 + h;
    double rr = R0 * R0 + R1 * R1 + R2 * R2, iR = 1.0 / sqrt(rr), iR3 = iR / rr, iR5 = iR3 / rr;
    double h2 = 2.0 * h, c3 = 3.0 * iR5 * (R2 - h), d0 = h * iR3 - R2 * iR3;
    g0[s] = -(iR + R0 * R0 * iR3) + h2 * (d0 + c3 * R0 * R0);
    g1[s] = -(R0 * R1 * iR3) + h2 * (c3 * R0 * R1);
    g2[s] = -(iR + R1 * R1 * iR3) + h2 * (d0 + c3 * R1 * R1);
    g3[s] = -(R0 * R2 * iR3) - h2 * (c3 * R0 * R2 - R0 * iR3);
    g4[s] = -(R1 * R2 * iR3) - h2 * (c3 * R1 * R2 - R1 * iR3);
    g5[s] = -(R2 * R0 * iR3) + h2 * (c3 * R2 * R0 + R0 * iR3);
    g6[s] = -(R2 * R1 * iR3) + h2 * (c3 * R2 * R1 + R1 * iR3);
    g7[s] = -(iR + R2 * R2 * iR3) - h2 * (d0 + c3 * R2 * R2);
  }
}

/* The free-space Stokeslet delta_ij / r + r_i r_j / r^3 (r = x - y, x and y in one wall's coordinates, y's
   height h = y2: r_3 = x2 - h) added to the rows of G but G_10 (= G_01), vectorised as sw_image_row. */
SW_HOT static void sw_stokeslet_row(int len, double x0, double x1, double x2, const double* restrict y0,
                                    const double* restrict y1, const double* restrict y2, double* restrict g00,
                                    double* restrict g01, double* restrict g02, double* restrict g11,
                                    double* restrict g12, double* restrict g20, double* restrict g21,
                                    double* restrict g22) {
  for (int s = 0; s < len; s++) {
    double R0 = x0 - y0[s], R1 = x1 - y1[s], r2 = x2 - y2[s];
    double ir = 1.0 / sqrt(R0 * R0 + R1 * R1 + r2 * r2), ir3 = ir * ir * ir;
    g00[s] += ir + R0 * R0 * ir3;
    g11[s] += ir + R1 * R1 * ir3;
    g22[s] += ir + r2 * r2 * ir3;
    g01[s] += R0 * R1 * ir3;
    g02[s] += R0 * r2 * ir3;
    g20[s] += R0 * r2 * ir3;
    g12[s] += R1 * r2 * ir3;
    g21[s] += R1 * r2 * ir3;
  }
}

/* out[j] = sum_s g[s] w[j * ld + s] for j < nj: four rows of w a pass over g (solver.kernel_moments' blocking:
   five loads for four products, not two for one), or all six when there are six (the far degree's basis, in
   every block between lone disks: a pair block 3.9 -> 3.3 us). */
static inline void sw_dots(const double* g, const double* w, size_t ld, int len, int nj, double* out, size_t ostride) {
  int j = 0;
  if (nj == 6) {
    const double *w0 = w, *w1 = w0 + ld, *w2 = w1 + ld, *w3 = w2 + ld, *w4 = w3 + ld, *w5 = w4 + ld;
    double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0, a4 = 0.0, a5 = 0.0;
    for (int s = 0; s < len; s++) {
      double gs = g[s];
      a0 += gs * w0[s];
      a1 += gs * w1[s];
      a2 += gs * w2[s];
      a3 += gs * w3[s];
      a4 += gs * w4[s];
      a5 += gs * w5[s];
    }
    out[0] = a0;
    out[ostride] = a1;
    out[2 * ostride] = a2;
    out[3 * ostride] = a3;
    out[4 * ostride] = a4;
    out[5 * ostride] = a5;
    return;
  }
  for (; j + 4 <= nj; j += 4) {
    const double *w0 = w + j * ld, *w1 = w0 + ld, *w2 = w1 + ld, *w3 = w2 + ld;
    double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0;
    for (int s = 0; s < len; s++) {
      double gs = g[s];
      a0 += gs * w0[s];
      a1 += gs * w1[s];
      a2 += gs * w2[s];
      a3 += gs * w3[s];
    }
    out[j * ostride] = a0;
    out[(j + 1) * ostride] = a1;
    out[(j + 2) * ostride] = a2;
    out[(j + 3) * ostride] = a3;
  }
  for (; j < nj; j++) {
    const double* wj = w + j * ld;
    double acc = 0.0;
    for (int s = 0; s < len; s++) acc += g[s] * wj[s];
    out[j * ostride] = acc;
  }
}

/* solver.test_sums: L[m][i][j] = sum_q WT[i][q] V[m][j][q], WT (K x Q), V (M x Kn x Q) */
SW_HOT static void sw_test_sums(int M, int K, int Kn, int Q, const double* WT, const double* V, double* L) {
  for (int m = 0; m < M; m++)
    for (int i = 0; i < K; i++) sw_dots(WT + (size_t)i * Q, V + (size_t)m * Kn * Q, Q, Q, Kn, L + ((size_t)m * K + i) * Kn, 1);
}

/* images._to_disk_axes: out (3K x 3Kn, row stride ld) += Am^T Hw An / (8 pi mu), Hw rows (c, i), columns (d, j) */
SW_HOT static void sw_to_disk_axes(int K, int Kn, const double* Hw, const double* Am, const double* An, double inv8pimu,
                            double* U, double* out, int ld) {
  int n3 = 3 * Kn;
  for (int a = 0; a < 3; a++)
    for (int i = 0; i < K; i++)
      for (int dj = 0; dj < n3; dj++)
        U[(a * K + i) * n3 + dj] = Am[a] * Hw[i * n3 + dj] + Am[3 + a] * Hw[(K + i) * n3 + dj] +
                                   Am[6 + a] * Hw[(2 * K + i) * n3 + dj];
  for (int a = 0; a < 3; a++)
    for (int i = 0; i < K; i++) {
      const double* u = U + (a * K + i) * n3;
      for (int b = 0; b < 3; b++)
        for (int j = 0; j < Kn; j++) {
          double val = An[b] * u[j] + An[3 + b] * u[Kn + j] + An[6 + b] * u[2 * Kn + j];
          out[(size_t)(a * K + i) * ld + b * Kn + j] += val * inv8pimu;
        }
    }
}

/* A point set in a wall's frame (coordinates along t1, t2 and the height above the wall), component-major
   (3 x Q), and a disk's axes there (Am, 3 x 3: the wall frame's rows of E). */
static void sw_to_wall(const double* F, double offset, const double* X, int Q, const double* E, double* Xl,
                       double* Am) {
  for (int c = 0; c < 3; c++) {
    for (int q = 0; q < Q; q++)
      Xl[c * Q + q] = F[c] * X[3 * q] + F[3 + c] * X[3 * q + 1] + F[6 + c] * X[3 * q + 2];
    for (int a = 0; a < 3; a++) Am[3 * c + a] = F[c] * E[a] + F[3 + c] * E[3 + a] + F[6 + c] * E[6 + a];
  }
  for (int q = 0; q < Q; q++) Xl[2 * Q + q] -= offset;
}

/* images.image_block: out (3K x 3Kn, row stride ld) += the walls' image part between two point sets, and
   the free-space Stokeslet too with free (written in the first wall's frame). */
SW_HOT static int sw_image_block(const sw_points* Pm, const sw_points* Pn, const double* Em, const double* En,
                          double inv8pimu, const double* frames, const double* offsets, int W, double* out,
                          int ld, int free_) {
  int Q = Pm->Q, K = Pm->K, S = Pn->Q, Kn = Pn->K;
  size_t need = 3 * (size_t)Q + 3 * (size_t)S + (size_t)Kn * S + (size_t)K * Q + 9 * (size_t)S +
                9 * (size_t)Kn * Q + 9 * (size_t)K * Kn + 9 * (size_t)K * Kn + 9 * (size_t)K * Kn;
  double* buf = malloc(need * sizeof(double));
  if (!buf) return 0;
  double *Xl = buf, *Yl = Xl + 3 * Q, *WnT = Yl + 3 * S, *WmT = WnT + (size_t)Kn * S, *g = WmT + (size_t)K * Q;
  double *V = g + 9 * S, *L = V + 9 * (size_t)Kn * Q, *Hw = L + 9 * (size_t)K * Kn, *U = Hw + 9 * (size_t)K * Kn;
  double Am[9], An[9];
  for (int s = 0; s < S; s++)
    for (int j = 0; j < Kn; j++) WnT[(size_t)j * S + s] = Pn->Wp[(size_t)s * Kn + j];
  for (int q = 0; q < Q; q++)
    for (int i = 0; i < K; i++) WmT[(size_t)i * Q + q] = Pm->Wp[(size_t)q * K + i];
  for (int k = 0; k < W; k++) {
    const double* F = frames + 9 * k;
    sw_to_wall(F, offsets[k], Pm->X, Q, Em, Xl, Am);
    sw_to_wall(F, offsets[k], Pn->X, S, En, Yl, An);
    double *g00 = g, *g01 = g + S, *g02 = g + 2 * S, *g11 = g + 4 * S, *g12 = g + 5 * S, *g20 = g + 6 * S;
    double *g21 = g + 7 * S, *g22 = g + 8 * S;
    for (int q = 0; q < Q; q++) {
      double x0 = Xl[q], x1 = Xl[Q + q], x2 = Xl[2 * Q + q];
      sw_image_row(S, x0, x1, x2, Yl, Yl + S, Yl + 2 * S, g00, g01, g11, g02, g12, g20, g21, g22);
      if (free_ && k == 0) sw_stokeslet_row(S, x0, x1, x2, Yl, Yl + S, Yl + 2 * S, g00, g01, g02, g11, g12, g20, g21, g22);
      /* solver.kernel_moments: V[m][j][q] = sum_s g[m][s] WnT[j][s]; G_10 = G_01 in the wall's frame (both the
         images' and the Stokeslet's), so row 3 is row 1's */
      for (int m = 0; m < 9; m++)
        if (m != 3) sw_dots(g + (size_t)m * S, WnT, S, S, Kn, V + (size_t)m * Kn * Q + q, Q);
    }
    memcpy(V + 3 * (size_t)Kn * Q, V + (size_t)Kn * Q, (size_t)Kn * Q * sizeof(double));
    sw_test_sums(9, K, Kn, Q, WmT, V, L);
    for (int c = 0; c < 3; c++)
      for (int d = 0; d < 3; d++)
        for (int i = 0; i < K; i++)
          for (int j = 0; j < Kn; j++) Hw[(c * K + i) * 3 * Kn + d * Kn + j] = L[((3 * c + d) * K + i) * Kn + j];
    sw_to_disk_axes(K, Kn, Hw, Am, An, inv8pimu, U, out, ld);
  }
  free(buf);
  return 1;
}

/* images.own_image_block: out (3K x 3K) += a disk's own image block, half the point pairs by reciprocity. */
SW_HOT static int sw_own_image_block(const sw_points* P, const double* E, double inv8pimu, const double* frames,
                              const double* offsets, int W, double* out) {
  static const int which[9] = {0, 1, 3, 1, 2, 4, 5, 6, 7};
  int Q = P->Q, K = P->K;
  size_t need = 3 * (size_t)Q + (size_t)K * Q + 8 * (size_t)Q + 8 * (size_t)K * Q + 8 * (size_t)K * K +
                18 * (size_t)K * K;
  double* buf = malloc(need * sizeof(double));
  if (!buf) return 0;
  double *Xl = buf, *WT = Xl + 3 * Q, *g = WT + (size_t)K * Q, *V = g + 8 * Q, *L = V + 8 * (size_t)K * Q;
  double *Hw = L + 8 * (size_t)K * K, *U = Hw + 9 * (size_t)K * K;
  double Am[9];
  for (int q = 0; q < Q; q++)
    for (int i = 0; i < K; i++) WT[(size_t)i * Q + q] = P->Wp[(size_t)q * K + i];
  for (int k = 0; k < W; k++) {
    sw_to_wall(frames + 9 * k, offsets[k], P->X, Q, E, Xl, Am);
    const double *restrict y0 = Xl, *restrict y1 = Xl + Q, *restrict y2 = Xl + 2 * Q;
    double* restrict gg = g;
    for (int q = 0; q < Q; q++) {
      double x0 = y0[q], x1 = y1[q], x2 = y2[q];
      sw_image_row(q + 1, x0, x1, x2, y0, y1, y2, gg, gg + Q, gg + 2 * Q, gg + 3 * Q, gg + 4 * Q, gg + 5 * Q,
                   gg + 6 * Q, gg + 7 * Q);
      for (int m = 0; m < 8; m++) {
        double* gm = g + (size_t)m * Q;
        gm[q] *= 0.5;
        sw_dots(gm, WT, Q, q + 1, K, V + (size_t)m * K * Q + q, Q);
      }
    }
    sw_test_sums(8, K, K, Q, WT, V, L);
    for (int c = 0; c < 3; c++)
      for (int d = 0; d < 3; d++) {
        int m = which[3 * c + d], mt = which[3 * d + c];
        for (int i = 0; i < K; i++)
          for (int j = 0; j < K; j++)
            Hw[(c * K + i) * 3 * K + d * K + j] = L[(m * K + i) * K + j] + L[(mt * K + j) * K + i];
      }
    sw_to_disk_axes(K, K, Hw, Am, Am, inv8pimu, U, out, 3 * K);
  }
  free(buf);
  return 1;
}

/* linalg.cholesky: L (n x n, row stride ld, lower part read) becomes its lower Cholesky factor; 0 if not
   positive definite. Left-looking, two columns (j, j + 1) and four rows at a time: each pass over a row's
   earlier entries serves eight dot products. */
SW_HOT static int sw_cholesky(double* restrict L, int n, int ld) {
  int j = 0;
  for (; j + 1 < n; j += 2) {
    double *rj = L + (size_t)j * ld, *rk = rj + ld;
    double d0 = rj[j], e = rk[j], d1 = rk[j + 1];
    for (int k = 0; k < j; k++) {
      d0 -= rj[k] * rj[k];
      e -= rk[k] * rj[k];
      d1 -= rk[k] * rk[k];
    }
    if (!(d0 > 0.0)) return 0;
    d0 = sqrt(d0);
    rj[j] = d0;
    double inv0 = 1.0 / d0;
    e *= inv0;
    rk[j] = e;
    d1 -= e * e;
    if (!(d1 > 0.0)) return 0;
    d1 = sqrt(d1);
    rk[j + 1] = d1;
    double inv1 = 1.0 / d1;
    int i = j + 2;
    for (; i + 3 < n; i += 4) {
      double *r0 = L + (size_t)i * ld, *r1 = r0 + ld, *r2 = r1 + ld, *r3 = r2 + ld;
      double a0 = r0[j], a1 = r1[j], a2 = r2[j], a3 = r3[j];
      double b0 = r0[j + 1], b1 = r1[j + 1], b2 = r2[j + 1], b3 = r3[j + 1];
      for (int k = 0; k < j; k++) {
        double f = rj[k], g = rk[k];
        a0 -= r0[k] * f;
        a1 -= r1[k] * f;
        a2 -= r2[k] * f;
        a3 -= r3[k] * f;
        b0 -= r0[k] * g;
        b1 -= r1[k] * g;
        b2 -= r2[k] * g;
        b3 -= r3[k] * g;
      }
      a0 *= inv0;
      a1 *= inv0;
      a2 *= inv0;
      a3 *= inv0;
      r0[j] = a0;
      r1[j] = a1;
      r2[j] = a2;
      r3[j] = a3;
      r0[j + 1] = (b0 - a0 * e) * inv1;
      r1[j + 1] = (b1 - a1 * e) * inv1;
      r2[j + 1] = (b2 - a2 * e) * inv1;
      r3[j + 1] = (b3 - a3 * e) * inv1;
    }
    for (; i < n; i++) {
      double* row = L + (size_t)i * ld;
      double a = row[j], b = row[j + 1];
      for (int k = 0; k < j; k++) {
        a -= row[k] * rj[k];
        b -= row[k] * rk[k];
      }
      a *= inv0;
      row[j] = a;
      row[j + 1] = (b - a * e) * inv1;
    }
  }
  if (j < n) { /* the last column of an odd size */
    double* rj = L + (size_t)j * ld;
    double d = rj[j];
    for (int k = 0; k < j; k++) d -= rj[k] * rj[k];
    if (!(d > 0.0)) return 0;
    rj[j] = sqrt(d);
  }
  return 1;
}

/* near_wall._rigid_loads: out (3K x 6) */
static void sw_rigid_loads(const double* E, double a, const double* mom, int K, double* out) {
  for (int alpha = 0; alpha < 3; alpha++) {
    double c0[3], c1[3];
    for (int i = 0; i < 3; i++) {
      int j = (i + 1) % 3, k = (i + 2) % 3;
      c0[i] = E[3 * j] * E[3 * k + alpha] - E[3 * k] * E[3 * j + alpha];
      c1[i] = E[3 * j + 1] * E[3 * k + alpha] - E[3 * k + 1] * E[3 * j + alpha];
    }
    for (int m = 0; m < K; m++) {
      double* row = out + 6 * (alpha * K + m);
      for (int i = 0; i < 3; i++) {
        row[i] = a * a * mom[m] * E[3 * i + alpha];
        row[3 + i] = a * a * a * (mom[K + m] * c0[i] + mom[2 * K + m] * c1[i]);
      }
    }
  }
}

/* near_wall._eliminate: M (3K x 3K) reduced to its low densities (i < Kl, nl = 3 Kl), S (nl x nl) the
   Schur complement, from one Cholesky factor ordered high densities first; 0 if not positive definite. */
static int sw_eliminate(const double* M, int nl, int K, int Kl, double* S) {
  int n = 3 * K, nh = n - nl;
  int* order = malloc((size_t)n * sizeof(int));
  double* L = malloc((size_t)n * n * sizeof(double));
  int ok = order && L;
  if (ok) {
    for (int al = 0; al < 3; al++)
      for (int i = 0; i < K; i++) order[i < Kl ? al * Kl + i : nl + al * (K - Kl) + i - Kl] = al * K + i;
    for (int r = 0; r < n; r++) {
      int rr = order[(r + nl) % n];
      for (int c = 0; c <= r; c++) L[(size_t)r * n + c] = M[(size_t)rr * n + order[(c + nl) % n]];
    }
    ok = sw_cholesky(L, n, n);
  }
  if (ok)
    for (int a = 0; a < nl; a++) {
      const double* ra = L + (size_t)(nh + a) * n + nh;
      for (int b = 0; b <= a; b++) {
        const double* rb = L + (size_t)(nh + b) * n + nh;
        double acc = 0.0;
        for (int k = 0; k <= b; k++) acc += ra[k] * rb[k];
        S[a * nl + b] = S[b * nl + a] = acc;
      }
    }
  free(order);
  free(L);
  return ok;
}

/* linalg.cholesky_solve_gram: R (m x m) = B^T A^-1 B, A (n x n, lower part read) symmetric positive
   definite, B (n x m); the unloaded rows (zero in B) ordered first, where Y = L^-1 B vanishes. */
SW_HOT static int sw_solve_gram(const double* A, const double* B, int n, int m, double* R) {
  int* order = malloc((size_t)(n + m) * sizeof(int));
  double* L = malloc((size_t)n * n * sizeof(double));
  double* Y = calloc((size_t)m * n, sizeof(double));
  int ok = order && L && Y;
  if (!ok) goto done;
  int h = 0;
  for (int i = 0; i < n; i++) {
    int loaded = 0;
    for (int c = 0; c < m && !loaded; c++) loaded = B[(size_t)i * m + c] != 0.0;
    if (!loaded) h++;
  }
  int lo = 0, hi = h;
  for (int i = 0; i < n; i++) {
    int loaded = 0;
    for (int c = 0; c < m && !loaded; c++) loaded = B[(size_t)i * m + c] != 0.0;
    order[loaded ? hi++ : lo++] = i;
  }
  for (int i = 0; i < n; i++)
    for (int j = 0; j <= i; j++) {
      int a = order[i], b = order[j];
      L[(size_t)i * n + j] = a >= b ? A[(size_t)a * n + b] : A[(size_t)b * n + a];
    }
  ok = sw_cholesky(L, n, n);
  if (!ok) goto done;
  int* first = order + n; /* each column's first loaded row: Y is zero above it */
  for (int c = 0; c < m; c++) {
    first[c] = n;
    for (int i = h; i < n; i++)
      if (B[(size_t)order[i] * m + c] != 0.0) {
        first[c] = i;
        break;
      }
  }
  int c = 0;
  for (; c + 3 < m; c += 4) { /* four right-hand sides at a time share the loads of L's row */
    int f = first[c];
    for (int q = 1; q < 4; q++) f = first[c + q] < f ? first[c + q] : f;
    double *y0 = Y + (size_t)c * n, *y1 = y0 + n, *y2 = y1 + n, *y3 = y2 + n;
    for (int i = f; i < n; i++) {
      const double* row = L + (size_t)i * n;
      const double* b = B + (size_t)order[i] * m + c;
      double a0 = b[0], a1 = b[1], a2 = b[2], a3 = b[3];
      for (int k = f; k < i; k++) {
        double g = row[k];
        a0 -= g * y0[k];
        a1 -= g * y1[k];
        a2 -= g * y2[k];
        a3 -= g * y3[k];
      }
      double inv = 1.0 / row[i];
      y0[i] = a0 * inv;
      y1[i] = a1 * inv;
      y2[i] = a2 * inv;
      y3[i] = a3 * inv;
    }
  }
  for (; c < m; c++) {
    double* y = Y + (size_t)c * n;
    for (int i = first[c]; i < n; i++) {
      const double* row = L + (size_t)i * n;
      double acc = B[(size_t)order[i] * m + c];
      for (int k = first[c]; k < i; k++) acc -= row[k] * y[k];
      y[i] = acc / row[i];
    }
  }
  for (int a = 0; a < m; a++)
    for (int b = a; b < m; b++) {
      int from = first[a] > first[b] ? first[a] : first[b];
      const double *ya = Y + (size_t)a * n, *yb = Y + (size_t)b * n;
      double acc = 0.0;
      for (int k = from; k < n; k++) acc += ya[k] * yb[k];
      R[a * m + b] = R[b * m + a] = acc;
    }
done:
  free(order);
  free(L);
  free(Y);
  return ok;
}

/* own_table.serves: the patch serving a lone disk at rim gap g (radii), tilted as sw_nearest_wall says, or -1 */
static int sw_table_serves(const double* table, double g, int tilted) {
  if (!table || !(g >= SW_TABLE_FLOOR && g < SW_MIDDLE)) return -1;
  int band = 0;
  if (g >= SW_FILM) band = g < SW_TILTED_FROM ? 1 : (g < SW_NEAR ? 2 : 3);
  return 2 * band + (tilted ? 1 : 0);
}

/* own_table._weights: the barycentric weights of n Chebyshev-Lobatto points on [lo, hi] at x */
static void sw_table_weights(int n, double lo, double hi, double x, double* out) {
  double t = 2.0 * (x - lo) / (hi - lo) - 1.0, total = 0.0;
  for (int k = 0; k < n; k++) {
    double node = cos(M_PI * k / (n - 1));
    if (t == node) {
      for (int j = 0; j < n; j++) out[j] = 0.0;
      out[k] = 1.0;
      return;
    }
    double w = (k % 2 == 0 ? 1.0 : -1.0) * (k == 0 || k == n - 1 ? 0.5 : 1.0) / (t - node);
    out[k] = w;
    total += w;
  }
  for (int k = 0; k < n; k++) out[k] /= total;
}

/* own_table.block: out (3K x 3K, K the far degree's 6) = a unit disk's reduced own block (mu = 1) at rim gap
   g (radii), the wall's normal nu in its axes, from the packed table's patch: P D S D P^T, P = Rz (x) T. */
SW_HOT static int sw_table_block(const double* table, int patch, double g, const double* nu, double* out) {
  enum { K = 6, N = 18 };
  int nnz = (int)table[1];
  const double* rec = table + 2 + 2 * nnz + 2 * K * K + SW_TABLE_PATCH * patch;
  int ng = (int)rec[4], nt = (int)rec[5];
  const double* data = table + (long)rec[6];
  double sin_tilt = sqrt(fmax(0.0, 1.0 - nu[2] * nu[2])), theta = atan2(sin_tilt, fabs(nu[2]));
  double wg[64], wt[64], vals[N * N], S[N * N];
  if (ng > 64 || nt > 64 || nnz > N * N) return 0; /* not a table this code reads */
  sw_table_weights(ng, log(rec[0]), log(rec[1]), log(g), wg);
  sw_table_weights(nt, rec[2], rec[3], theta, wt);
  for (int e = 0; e < nnz; e++) vals[e] = 0.0;
  for (int i = 0; i < ng; i++)
    for (int j = 0; j < nt; j++) {
      double w = wg[i] * wt[j];
      const double* v = data + (size_t)(i * nt + j) * nnz;
      for (int e = 0; e < nnz; e++) vals[e] += w * v[e];
    }
  memset(S, 0, sizeof(S));
  int mirror = nu[2] < 0.0;
  for (int e = 0; e < nnz; e++) {
    int r = (int)table[2 + e], c = (int)table[2 + nnz + e];
    double v = vals[e];
    if (mirror && ((r / K == 2) != (c / K == 2))) v = -v;
    S[r * N + c] = S[c * N + r] = v;
  }
  /* the rotation about the normal from the canonical frame (own_table._rotation) */
  double rho = sqrt(nu[0] * nu[0] + nu[1] * nu[1]), co = 1.0, si = 0.0;
  if (rho > 0.0) {
    co = nu[0] / rho;
    si = nu[1] / rho;
  }
  double Pm[K * K] = {0}, T[K * K], Rz[9] = {co, -si, 0.0, si, co, 0.0, 0.0, 0.0, 1.0};
  Pm[0] = 1.0;
  Pm[1 * K + 1] = co, Pm[2 * K + 1] = si, Pm[1 * K + 2] = -si, Pm[2 * K + 2] = co;
  Pm[3 * K + 3] = co * co, Pm[4 * K + 3] = 2.0 * co * si, Pm[5 * K + 3] = si * si;
  Pm[3 * K + 4] = -co * si, Pm[4 * K + 4] = co * co - si * si, Pm[5 * K + 4] = co * si;
  Pm[3 * K + 5] = si * si, Pm[4 * K + 5] = -2.0 * co * si, Pm[5 * K + 5] = co * co;
  const double *C = table + 2 + 2 * nnz, *Ci = C + K * K;
  for (int i = 0; i < K; i++)
    for (int j = 0; j < K; j++) {
      double acc = 0.0;
      for (int k = 0; k < K; k++)
        for (int m = 0; m < K; m++) acc += Ci[i * K + k] * Pm[k * K + m] * C[m * K + j];
      T[i * K + j] = acc;
    }
  double Y[9 * K * K], tmp[K * K]; /* T S_cd T^T for each 3 x 3 block (c, d), then mixed by Rz */
  for (int c = 0; c < 3; c++)
    for (int d = 0; d < 3; d++) {
      for (int i = 0; i < K; i++)
        for (int j = 0; j < K; j++) {
          double acc = 0.0;
          for (int k = 0; k < K; k++) acc += T[i * K + k] * S[(c * K + k) * N + d * K + j];
          tmp[i * K + j] = acc;
        }
      double* y = Y + (3 * c + d) * K * K;
      for (int i = 0; i < K; i++)
        for (int j = 0; j < K; j++) {
          double acc = 0.0;
          for (int k = 0; k < K; k++) acc += tmp[i * K + k] * T[j * K + k];
          y[i * K + j] = acc;
        }
    }
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++)
      for (int ij = 0; ij < K * K; ij++) {
        double acc = 0.0;
        for (int c = 0; c < 3; c++)
          for (int d = 0; d < 3; d++) acc += Rz[3 * a + c] * Rz[3 * b + d] * Y[(3 * c + d) * K * K + ij];
        out[(a * K + ij / K) * N + b * K + ij % K] = acc;
      }
  return 1;
}

/* One disk's part of the assembly. */
typedef struct {
  int degree, K, N, start; /* degree, basis size, size in the system (its lower densities, eliminated), row */
  int patch;               /* own_table's patch for its own block, or -1 */
  double gap, sin_tilt, phi0;
  int tilted, lone;
  sw_points full, far;
} sw_disk;

/* near_wall.wall_galerkin with reduce, into A (total x total, lower and upper) and B (total x 6n). */
static int sw_assemble(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                       const double* p, sw_disk* disks, double** A_out, double** B_out, int* total_out) {
  int W = (int)p[0], top = (int)p[2], graded = p[3] != 0.0;
  double refine = p[1];
  const double* table = p[4] > 0.0 ? p + (long)p[4] : NULL;
  int o = SW_HEAD + SW_ROW * top;
  const double *walls = p + o, *wframes = p + o + 4 * W, *offsets = p + o + 13 * W;
  int far = sw_disk_degree(top, INFINITY, 0), Kf = (far + 1) * (far + 2) / 2;
  for (int k = 0; k < n; k++) {
    sw_disk* D = disks + k;
    double gap = INFINITY;
    for (int w = 0; w < W; w++) gap = fmin(gap, qm_rim_gap(radii[k], xmat + 9 * k, xpos + 3 * k, walls + 4 * w));
    if (!(gap > 0.0)) return SW_TOUCH;
    int tilted;
    sw_nearest_wall(xpos + 3 * k, xmat + 9 * k, radii[k], walls, W, &tilted, &D->sin_tilt, &D->phi0);
    D->gap = gap / radii[k];
    D->tilted = tilted && graded;
    D->degree = sw_disk_degree(top, D->gap, D->tilted);
    D->K = (D->degree + 1) * (D->degree + 2) / 2;
    D->lone = 1;
  }
  for (int k = 0; k < n; k++)
    for (int m = k + 1; m < n; m++) {
      const double *ck = xpos + 3 * k, *cm = xpos + 3 * m;
      double dist = sqrt((ck[0] - cm[0]) * (ck[0] - cm[0]) + (ck[1] - cm[1]) * (ck[1] - cm[1]) +
                         (ck[2] - cm[2]) * (ck[2] - cm[2]));
      if (dist < SW_CLOSE * (radii[k] + radii[m])) disks[k].lone = disks[m].lone = 0;
    }
  int total = 0;
  for (int k = 0; k < n; k++) {
    sw_disk* D = disks + k;
    D->N = D->lone && D->degree > far ? Kf : D->K;
    D->patch = D->N < D->K && Kf == 6 ? sw_table_serves(table, D->gap, D->tilted) : -1; /* the table's K */
    D->start = total;
    total += 3 * D->N;
  }
  *total_out = total;
  double* A = calloc((size_t)total * total, sizeof(double));
  double* B = calloc((size_t)total * 6 * n, sizeof(double));
  *A_out = A;
  *B_out = B;
  if (!A || !B) return SW_NOMEM;
  for (int k = 0; k < n; k++) { /* each disk's points on its degree's default rule, and on the far degree's */
    sw_disk* D = disks + k;
    if (D->patch >= 0) { /* its own block the table's: the far degree's points alone, for the other disks */
      sw_degree f = sw_unpack(p, far);
      if (!sw_disk_points(xpos + 3 * k, xmat + 9 * k, radii[k], far, f.rule, f.rule + f.Q, f.rule + 2 * f.Q, f.Q,
                          f.C, f.K, &D->far))
        return SW_NOMEM;
      continue;
    }
    sw_degree g = sw_unpack(p, D->degree);
    if (!sw_disk_points(xpos + 3 * k, xmat + 9 * k, radii[k], D->degree, g.rule, g.rule + g.Q, g.rule + 2 * g.Q,
                        g.Q, g.C, g.K, &D->full))
      return SW_NOMEM;
    if (D->degree > far) {
      sw_degree f = sw_unpack(p, far);
      if (!sw_disk_points(xpos + 3 * k, xmat + 9 * k, radii[k], far, f.rule, f.rule + f.Q, f.rule + 2 * f.Q, f.Q,
                          f.C, f.K, &D->far))
        return SW_NOMEM;
    }
  }
  double inv8pimu = 1.0 / (8.0 * M_PI * mu);
  for (int k = 0; k < n; k++) { /* the own blocks */
    sw_disk* D = disks + k;
    const double* E = xmat + 9 * k;
    double a = radii[k];
    if (D->patch >= 0) { /* the table's block and the far degree's loads */
      double nu[3], M[18 * 18], loads[18 * 6], scale = a * a * a / mu;
      for (int c = 0; c < 3; c++) nu[c] = walls[0] * E[c] + walls[1] * E[3 + c] + walls[2] * E[6 + c];
      if (!sw_table_block(table, D->patch, D->gap, nu, M)) return SW_NOMEM;
      sw_degree f = sw_unpack(p, far);
      sw_rigid_loads(E, a, f.mom, Kf, loads);
      for (int i = 0; i < 3 * Kf; i++) {
        for (int j = 0; j < 3 * Kf; j++) A[(size_t)(D->start + i) * total + D->start + j] = scale * M[i * 3 * Kf + j];
        for (int j = 0; j < 6; j++) B[(size_t)(D->start + i) * 6 * n + 6 * k + j] = loads[i * 6 + j];
      }
      continue;
    }
    sw_degree g = sw_unpack(p, D->degree);
    int K = g.K, n3 = 3 * K, rad, ang;
    sw_refined_rule(g.radial, g.angular, D->gap, refine, &rad, &ang);
    sw_points own = D->full, refined = {0, 0, NULL, NULL};
    if (rad != g.radial || ang != g.angular) {
      sw_rule r = {0, NULL, NULL, NULL};
      int ok = sw_own_rule(D->gap, g.radial, g.angular, refine, D->tilted, D->sin_tilt, D->phi0, &r) &&
               sw_disk_points(xpos + 3 * k, E, a, D->degree, r.xi, r.eta, r.w, r.Q, g.C, K, &refined);
      free(r.xi);
      if (!ok) return SW_NOMEM;
      own = refined;
    }
    double* blk = calloc((size_t)n3 * n3 * 2 + 18 * (size_t)K, sizeof(double));
    if (!blk) {
      free(refined.X);
      return SW_NOMEM;
    }
    double *M = blk + (size_t)n3 * n3, *loads = M + (size_t)n3 * n3;
    int ok = sw_own_image_block(&own, E, inv8pimu, wframes, offsets, W, blk);
    free(refined.X);
    if (!ok) {
      free(blk);
      return SW_NOMEM;
    }
    double scale = a * a * a / mu;
    for (int i = 0; i < n3; i++)
      for (int j = 0; j < n3; j++)
        M[i * n3 + j] = scale * 0.5 * (g.A0[i * n3 + j] + g.A0[j * n3 + i]) + 0.5 * (blk[i * n3 + j] + blk[j * n3 + i]);
    sw_rigid_loads(E, a, g.mom, K, loads);
    int N = D->N, lo = D->start;
    const double* Ms = M;
    if (N < K) { /* the higher densities eliminated: the lower ones' rows (alpha, i < N) */
      if (!sw_eliminate(M, 3 * N, K, N, blk)) {
        free(blk);
        return SW_INDEFINITE;
      }
      Ms = blk;
    }
    for (int al = 0; al < 3; al++)
      for (int i = 0; i < N; i++) {
        for (int be = 0; be < 3; be++)
          for (int j = 0; j < N; j++)
            A[(size_t)(lo + al * N + i) * total + lo + be * N + j] = Ms[(al * N + i) * 3 * N + be * N + j];
        for (int j = 0; j < 6; j++) B[(size_t)(lo + al * N + i) * 6 * n + 6 * k + j] = loads[(al * K + i) * 6 + j];
      }
    free(blk);
  }
  for (int k = 0; k < n; k++) /* the blocks between disks */
    for (int m = k + 1; m < n; m++) {
      sw_disk *Dk = disks + k, *Dm = disks + m;
      const double *ck = xpos + 3 * k, *cm = xpos + 3 * m;
      double dist = sqrt((ck[0] - cm[0]) * (ck[0] - cm[0]) + (ck[1] - cm[1]) * (ck[1] - cm[1]) +
                         (ck[2] - cm[2]) * (ck[2] - cm[2]));
      int close = dist < SW_CLOSE * (radii[k] + radii[m]);
      const sw_points *Pk = close || Dk->degree <= far ? &Dk->full : &Dk->far;
      const sw_points *Pm = close || Dm->degree <= far ? &Dm->full : &Dm->far;
      int Kk = Pk->K, Km = Pm->K, swap = Pk->Q > Pm->Q;
      double* blk = calloc(9 * (size_t)Kk * Km, sizeof(double));
      if (!blk) return SW_NOMEM;
      int ok = swap ? sw_image_block(Pm, Pk, xmat + 9 * m, xmat + 9 * k, inv8pimu, wframes, offsets, W, blk, 3 * Kk, 1)
                    : sw_image_block(Pk, Pm, xmat + 9 * k, xmat + 9 * m, inv8pimu, wframes, offsets, W, blk, 3 * Km, 1);
      if (!ok) {
        free(blk);
        return SW_NOMEM;
      }
      for (int al = 0; al < 3; al++)
        for (int i = 0; i < Kk; i++) {
          int r = Dk->start + al * Dk->N + i;
          for (int be = 0; be < 3; be++) {
            int c = Dm->start + be * Dm->N;
            for (int j = 0; j < Km; j++) {
              double v = swap ? blk[(be * Km + j) * 3 * Kk + al * Kk + i] : blk[(al * Kk + i) * 3 * Km + be * Km + j];
              A[(size_t)r * total + c + j] = v;
              A[(size_t)(c + j) * total + r] = v;
            }
          }
        }
      free(blk);
    }
  return SW_OK;
}

/* R (6n x 6n, row major) of n disks (at most QM_MAX_COUPLED) above the walls in params
   (WallSolver.native_params); returns 0 (near_wall._OK), 1 (a disk touches or crosses a wall), 2 (the
   Galerkin matrix is not positive definite), 3 (out of memory) or -1 (too many disks), R untouched unless 0. */
int qm_stokes_walls_resistance(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                               const double* params, int nparams, double* R) {
  sw_disk disks[QM_MAX_COUPLED];
  double *A = NULL, *B = NULL;
  int total = 0;
  (void)nparams;
  if (n < 1 || n > QM_MAX_COUPLED) return -1;
  memset(disks, 0, sizeof(disks));
  int status = sw_assemble(n, radii, mu, xmat, xpos, params, disks, &A, &B, &total);
  if (status == SW_OK && !sw_solve_gram(A, B, total, 6 * n, R)) status = SW_INDEFINITE;
  for (int k = 0; k < n; k++) {
    free(disks[k].full.X);
    free(disks[k].far.X);
  }
  free(A);
  free(B);
  return status;
}

/* The coupled entry point (drag.c's qm_coupled_fn): R twist and R's diagonal 6x6 blocks (near_wall.wall_cfunc's
   outputs before it), NaN where qm_stokes_walls_resistance fails (MuJoCo then flags the bad state). */
void qm_stokes_walls_coupled(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                             const double* twist, const double* params, int nparams, double* wrench, double* diag) {
  int m = 6 * n;
  double* R = n >= 1 && n <= QM_MAX_COUPLED ? malloc((size_t)m * m * sizeof(double)) : NULL;
  if (!R || qm_stokes_walls_resistance(n, radii, mu, xmat, xpos, params, nparams, R) != SW_OK) {
    for (int i = 0; i < m; i++) wrench[i] = NAN;
    for (int i = 0; i < 36 * n; i++) diag[i] = NAN;
    free(R);
    return;
  }
  for (int i = 0; i < m; i++) {
    double acc = 0.0;
    for (int j = 0; j < m; j++) acc += R[i * m + j] * twist[j];
    wrench[i] = acc;
  }
  for (int k = 0; k < n; k++)
    for (int i = 0; i < 6; i++)
      for (int j = 0; j < 6; j++) diag[36 * k + 6 * i + j] = R[(6 * k + i) * m + 6 * k + j];
  free(R);
}

/* --- free space: fluids.stokes.solver's assembly and solve (frameless), from Solver.native_params -------- */

/* The Stokeslet's seven scalar kernels 1/r and d_c d_d / r^3 (d = x - y) from the point x to the points y
   (component-major, len of them), into k0..k6; restrict arguments, so that it vectorises (sw_image_row). */
SW_HOT static void sw_stokeslet_kernels(int len, double x0, double x1, double x2, const double* restrict y0,
                                        const double* restrict y1, const double* restrict y2, double* restrict k0,
                                        double* restrict k1, double* restrict k2, double* restrict k3,
                                        double* restrict k4, double* restrict k5, double* restrict k6) {
  for (int s = 0; s < len; s++) {
    double d0 = x0 - y0[s], d1 = x1 - y1[s], d2 = x2 - y2[s];
    double r2 = d0 * d0 + d1 * d1 + d2 * d2, ir = 1.0 / sqrt(r2), ir3 = ir / r2;
    k0[s] = ir;
    k1[s] = d0 * d0 * ir3;
    k2[s] = d0 * d1 * ir3;
    k3[s] = d0 * d2 * ir3;
    k4[s] = d1 * d1 * ir3;
    k5[s] = d1 * d2 * ir3;
    k6[s] = d2 * d2 * ir3;
  }
}

/* solver._pair_block: out (3K x 3Kn, row stride ld) += the Stokeslet's Galerkin block between disk m (points
   X (Q x 3), weighted basis Wm (Q x K), axes Em) and disk n (Y, Wn, En): the seven scalar kernels 1/r and
   d_c d_d / r^3 against both bases, turned into the disks' axes once. 0 without memory. */
static size_t sw_free_pair_scratch(int Q, int K, int S, int Kn) {
  return (size_t)3 * S + (size_t)Kn * S + (size_t)Q * 7 * S + (size_t)K * 7 * S + 8 * (size_t)K * Kn;
}

/* scratch: sw_free_pair_scratch doubles, or NULL (then allocated here) */
SW_HOT static int sw_free_pair_block(const sw_points* Pm, const sw_points* Pn, const double* Em, const double* En,
                                     double inv8pimu, double* out, int ld, double* scratch) {
  int Q = Pm->Q, K = Pm->K, S = Pn->Q, Kn = Pn->K, CS = 7 * S;
  double* buf = scratch ? scratch : malloc(sw_free_pair_scratch(Q, K, S, Kn) * sizeof(double));
  if (!buf) return 0;
  double *YT = buf, *WnT = YT + 3 * S, *G = WnT + (size_t)Kn * S, *V = G + (size_t)Q * CS, *H = V + (size_t)K * CS;
  double* blk = H + 7 * (size_t)K * Kn;
  for (int s = 0; s < S; s++) {
    for (int c = 0; c < 3; c++) YT[c * S + s] = Pn->X[3 * s + c];
    for (int j = 0; j < Kn; j++) WnT[(size_t)j * S + s] = Pn->Wp[(size_t)s * Kn + j];
  }
  for (int q = 0; q < Q; q++) {
    double* g = G + (size_t)q * CS;
    sw_stokeslet_kernels(S, Pm->X[3 * q], Pm->X[3 * q + 1], Pm->X[3 * q + 2], YT, YT + S, YT + 2 * S, g, g + S,
                         g + 2 * S, g + 3 * S, g + 4 * S, g + 5 * S, g + 6 * S);
  }
  memset(V, 0, (size_t)K * CS * sizeof(double)); /* V = Wm^T G: the test sums first */
  for (int i = 0; i < K; i++)
    for (int q = 0; q < Q; q++) {
      double f = Pm->Wp[(size_t)q * K + i];
      const double* g = G + (size_t)q * CS;
      double* v = V + (size_t)i * CS;
      for (int ks = 0; ks < CS; ks++) v[ks] += f * g[ks];
    }
  for (int i = 0; i < K; i++) /* H_k = V_k Wn */
    for (int k = 0; k < 7; k++) sw_dots(V + (size_t)i * CS + (size_t)k * S, WnT, S, S, Kn, H + (size_t)k * K * Kn + i * Kn, 1);
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++) {
      double p0 = Em[a], p1 = Em[3 + a], p2 = Em[6 + a], r0 = En[b], r1 = En[3 + b], r2 = En[6 + b];
      double c[7] = {(p0 * r0 + p1 * r1 + p2 * r2) * inv8pimu, p0 * r0 * inv8pimu, (p0 * r1 + p1 * r0) * inv8pimu,
                     (p0 * r2 + p2 * r0) * inv8pimu, p1 * r1 * inv8pimu, (p1 * r2 + p2 * r1) * inv8pimu,
                     p2 * r2 * inv8pimu};
      for (int ij = 0; ij < K * Kn; ij++) {
        double acc = 0.0;
        for (int k = 0; k < 7; k++) acc += c[k] * H[(size_t)k * K * Kn + ij];
        blk[ij] = acc;
      }
      for (int i = 0; i < K; i++)
        for (int j = 0; j < Kn; j++) out[(size_t)(a * K + i) * ld + b * Kn + j] += blk[i * Kn + j];
    }
  if (!scratch) free(buf);
  return 1;
}

/* solver.near_pair_block: the block between two close disks on each disk's rule graded towards the rim point
   facing the other (wall_rules.graded_rule for half their rim gap), at the degree with basis C (K x K). */
static int sw_near_pair_block(const double* cm, const double* Em, double am, const double* cn, const double* En,
                              double an, int degree, const double* C, int K, double refine, double inv8pimu,
                              double* out, int ld) {
  double d0 = cn[0] - cm[0], d1 = cn[1] - cm[1], d2 = cn[2] - cm[2];
  double gap = sqrt(d0 * d0 + d1 * d1 + d2 * d2) / (0.5 * (am + an)) - 2.0, half = 0.5 * fmax(gap, 2e-3);
  int radial, angular;
  sw_graded_points(half, refine, &radial, &angular);
  double phi_m = atan2(d0 * Em[1] + d1 * Em[4] + d2 * Em[7], d0 * Em[0] + d1 * Em[3] + d2 * Em[6]);
  double phi_n = atan2(-d0 * En[1] - d1 * En[4] - d2 * En[7], -d0 * En[0] - d1 * En[3] - d2 * En[6]);
  sw_rule rm = {0, NULL, NULL, NULL}, rn = {0, NULL, NULL, NULL};
  sw_points Pm = {0, 0, NULL, NULL}, Pn = {0, 0, NULL, NULL};
  int ok = sw_graded_rule(radial, angular, half, 1.0, phi_m, &rm) && sw_graded_rule(radial, angular, half, 1.0, phi_n, &rn) &&
           sw_disk_points(cm, Em, am, degree, rm.xi, rm.eta, rm.w, rm.Q, C, K, &Pm) &&
           sw_disk_points(cn, En, an, degree, rn.xi, rn.eta, rn.w, rn.Q, C, K, &Pn) &&
           sw_free_pair_block(&Pm, &Pn, Em, En, inv8pimu, out, ld, NULL);
  free(rm.xi);
  free(rn.xi);
  free(Pm.X);
  free(Pn.X);
  return ok;
}

/* R (6n x 6n, row major) of n disks in unbounded Stokes flow (solver.Solver.resistance of a frameless
   solver: its assembly and linalg.cholesky_solve_gram), params Solver.native_params (the rods' part, if
   any, is not read); returns 0, 1 where the disks overlap (the single layer is not positive), 3 without
   memory, -1 past QM_MAX_COUPLED disks; R untouched unless 0. */
int qm_stokes_free_resistance(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                              const double* p, int nparams, double* R) {
  (void)nparams;
  if (n < 1 || n > QM_MAX_COUPLED) return -1;
  int K = (int)p[0], Q = (int)p[1], M = 3 * K, total = n * M, status = SW_OK;
  const double *A0 = p + 2, *mom = A0 + M * M, *xi = mom + 3 * K, *eta = xi + Q, *w = eta + Q, *P = w + Q;
  const double* near = P + (size_t)Q * K;
  double below = near[0], refine = near[2];
  int degree = (int)near[1];
  const double* C = near + 3;
  /* one allocation: A, B, the loads, the disks' points and the pair blocks' scratch */
  size_t nA = (size_t)total * total, nB = (size_t)total * 6 * n, nL = 18 * (size_t)K, nX = (size_t)Q * (3 + K);
  double* A = calloc(nA + nB + nL + n * nX + sw_free_pair_scratch(Q, K, Q, K), sizeof(double));
  if (!A) return SW_NOMEM;
  double *B = A + nA, *loads = B + nB, *scratch = loads + nL + n * nX;
  sw_points pts[QM_MAX_COUPLED];
  for (int m = 0; m < n; m++) { /* each disk's points and weighted basis on the rule */
    const double *c = xpos + 3 * m, *E = xmat + 9 * m;
    double a = radii[m];
    pts[m].Q = Q;
    pts[m].K = K;
    pts[m].X = loads + nL + m * nX;
    pts[m].Wp = pts[m].X + 3 * (size_t)Q;
    for (int q = 0; q < Q; q++) {
      for (int k = 0; k < 3; k++) pts[m].X[3 * q + k] = c[k] + a * (xi[q] * E[3 * k] + eta[q] * E[3 * k + 1]);
      for (int i = 0; i < K; i++) pts[m].Wp[(size_t)q * K + i] = a * a * w[q] * P[(size_t)q * K + i];
    }
    double scale = a * a * a / mu; /* the own block, exact, and the rigid-motion loads */
    for (int i = 0; i < M; i++)
      for (int j = 0; j < M; j++) A[(size_t)(m * M + i) * total + m * M + j] = scale * A0[i * M + j];
    sw_rigid_loads(E, a, mom, K, loads);
    for (int r = 0; r < M; r++)
      for (int j = 0; j < 6; j++) B[(size_t)(m * M + r) * 6 * n + 6 * m + j] = loads[6 * r + j];
  }
  double inv8pimu = 1.0 / (8.0 * M_PI * mu);
  for (int m = 0; m < n && status == SW_OK; m++)
    for (int k = m + 1; k < n && status == SW_OK; k++) {
      const double *cm = xpos + 3 * m, *ck = xpos + 3 * k;
      double d0 = ck[0] - cm[0], d1 = ck[1] - cm[1], d2 = ck[2] - cm[2];
      double* blk = A + (size_t)(m * M) * total + k * M;
      int ok = sqrt(d0 * d0 + d1 * d1 + d2 * d2) < 0.5 * (radii[m] + radii[k]) * below
                   ? sw_near_pair_block(cm, xmat + 9 * m, radii[m], ck, xmat + 9 * k, radii[k], degree, C, K, refine,
                                        inv8pimu, blk, total)
                   : sw_free_pair_block(pts + m, pts + k, xmat + 9 * m, xmat + 9 * k, inv8pimu, blk, total, scratch);
      if (!ok) status = SW_NOMEM;
      for (int i = 0; i < M && ok; i++) /* the single layer is symmetric */
        for (int j = 0; j < M; j++) A[(size_t)(k * M + i) * total + m * M + j] = blk[(size_t)j * total + i];
    }
  if (status == SW_OK && !sw_solve_gram(A, B, total, 6 * n, R)) status = 1;
  free(A);
  return status;
}
