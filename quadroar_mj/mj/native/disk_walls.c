/* fluid.model disk_walls (and, at the end, oseen: the same point-force coupling in free space) in C: the
   native callback's and the engine plugin's coupled entry point for disks near plane walls (qm_coupled_fn
   of drag.c), so that a MuJoCo run near walls needs no numba kernel compiled for its steps.

   It computes R times the disks' twists and R's diagonal blocks, R the resistance that
   quadroar_mj.fluids.disk_walls.coupled_resistance gives the analytic backend (that module's docstring
   and wall_table.py's give the model), line for line, in IEEE arithmetic:
   - each disk's resistance near each wall from the table (wall_table.disk_table: free space plus, per
     wall, the tabulated correction in the wall's canonical frame, interpolated by cubic Lagrange in the
     rim gap's logarithm and the tilt coordinate, continued beyond the table by its leading orders and
     floored below it);
   - the disks coupled as point forces, directly and through the walls (the Stokeslet and Blake's
     images, stokes/images.py), each coupling capped at 0.5 / (N - 1) of the geometric mean of the two
     disks' smallest translational mobilities (disk_walls._coupled_mobility);
   - the grand mobility inverted through the translations' Schur complement, without forming R
     (mobility.interacting_wrench); uncoupled (each disk's own block) if it is not positive definite.
   params is disk_walls' own array (wall_table.parameters): (number of walls, table gaps, table tilts,
   log of the first gap, its step), the walls (n, offset), their frames (t1, t2, n as columns, row
   major), then the table's twelve features at each node. tests/test_disk_walls_native.py checks this
   file against the compiled Python kernels to round-off. */

#include <math.h>
#include <string.h>

#include "qm.h"

#define DW_NF 12            /* features a table node (wall_table._KEEP) */
#define DW_GAP_FLOOR 0.05   /* wall_table.GAP_FLOOR: the table's first gap (radii) */
#define DW_GAP_TOP 20.0     /* wall_table._GAP_TOP: its last */
#define DW_PI 3.14159265358979323846

/* The correlations the table keeps (wall_table._PAIRS). */
static const int dw_pairs[6][2] = {{0, 2}, {0, 4}, {2, 4}, {1, 3}, {1, 5}, {3, 5}};

static void dw_lagrange4(double x, double* w) {
  w[0] = -(x - 1.0) * (x - 2.0) * (x - 3.0) / 6.0;
  w[1] = x * (x - 2.0) * (x - 3.0) / 2.0;
  w[2] = -x * (x - 1.0) * (x - 3.0) / 2.0;
  w[3] = x * (x - 1.0) * (x - 2.0) / 6.0;
}

static int dw_stencil(double x, int n, double* rel) {
  int i = (int)floor(x) - 1;
  if (i < 0) i = 0;
  if (i > n - 4) i = n - 4;
  *rel = x - i;
  return i;
}

/* wall_table.table_entries: a unit disk's nonzero resistance entries in its canonical frame at rim gap
   `gap` (within the table, or its top row beyond) and tilt beta: the diagonal, then the pairs. */
static void dw_table_entries(const double* params, double gap, double beta, double* e) {
  int nw = (int)params[0], ng = (int)params[1], nt = (int)params[2];
  double u0 = params[3], du = params[4];
  int base = 5 + 13 * nw, iu, first;
  double wu[4] = {0, 0, 0, 0}, wt[4], t, xu, xt, f[DW_NF];
  if (gap >= DW_GAP_TOP) {
    iu = ng - 4;
    first = 3;
    wu[3] = 1.0;
    t = log(1.0 + beta / (0.5 * DW_PI) / DW_GAP_TOP) / log(1.0 + 1.0 / DW_GAP_TOP) * (nt - 1);
  } else {
    iu = dw_stencil((log(gap) - u0) / du, ng, &xu);
    first = 0;
    dw_lagrange4(xu, wu);
    t = log(1.0 + beta / (0.5 * DW_PI) / gap) / log(1.0 + 1.0 / gap) * (nt - 1);
  }
  int it = dw_stencil(t, nt, &xt);
  dw_lagrange4(xt, wt);
  for (int k = 0; k < DW_NF; k++) f[k] = 0.0;
  for (int a = first; a < 4; a++) {
    for (int b = 0; b < 4; b++) {
      double w = wu[a] * wt[b];
      const double* node = params + base + ((iu + a) * nt + it + b) * DW_NF;
      for (int k = 0; k < DW_NF; k++) f[k] += w * node[k];
    }
  }
  for (int i = 0; i < 6; i++) e[i] = exp(0.5 * f[i]);
  for (int k = 0; k < 6; k++) e[6 + k] = e[dw_pairs[k][0]] * e[dw_pairs[k][1]] * f[6 + k];
  for (int i = 0; i < 6; i++) e[i] = e[i] * e[i];
}

/* wall_table._reflection: Blake's point-force reflection of the disk's own tensor, to first order in 1/h. */
static void dw_reflection(double h, double s, double c, double* out) {
  double m = -3.0 / (32.0 * DW_PI * h);
  double a00 = 3.0 / 32.0 + m * (1.0 + s * s);
  double a22 = 1.0 / 16.0 + m * (1.0 + c * c);
  double a02 = -m * s * c;
  double det = a00 * a22 - a02 * a02;
  out[0] = a22 / det - 32.0 / 3.0;
  out[1] = 1.0 / (3.0 / 32.0 + m) - 32.0 / 3.0;
  out[2] = a00 / det - 16.0;
  out[3] = -a02 / det;
}

/* wall_table._turned: F C F^T's (0,0), (1,1), (0,1), (2,2), (0,2), (1,2) entries. */
static void dw_turned(double c0, double c1, double c2, double c02, double x, double y, double sign, double* d) {
  double xx = x * x, yy = y * y, xy = x * y;
  d[0] = c0 * xx + c1 * yy;
  d[1] = c0 * yy + c1 * xx;
  d[2] = (c0 - c1) * xy;
  d[3] = c2;
  d[4] = sign * c02 * x;
  d[5] = sign * c02 * y;
}

/* walls.rim_gap: the centre's height above the wall less the disk's extent along its normal (stokes_walls.c
   calls it too). */
double qm_rim_gap(double a, const double* F, const double* centre, const double* wall) {
  double h = wall[0] * centre[0] + wall[1] * centre[1] + wall[2] * centre[2] - wall[3];
  double c = wall[0] * F[2] + wall[1] * F[5] + wall[2] * F[8];
  double s = 1.0 - c * c;
  return h - a * sqrt(s > 0.0 ? s : 0.0);
}

/* wall_table.disk_table: out (6x6, row major) the disk's resistance near the walls, world components; F
   its frame (row major, columns the disk axes). */
/* resistance.disk_resistance: out (6x6, row major) a disk's free-space resistance about its centre, world
   components, from its normal (F's third column): (32/3) mu a edgewise, 16 mu a broadside, (32/3) mu a^3. */
static void dw_disk_free(double a, double mu, const double* F, double* out) {
  double edge = mu * (32.0 / 3.0) * a, extra = mu * 16.0 * a - edge, rot = mu * (32.0 / 3.0) * a * a * a;
  double n3[3] = {F[2], F[5], F[8]};
  memset(out, 0, 36 * sizeof(double));
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) out[6 * i + j] = extra * n3[i] * n3[j] + (i == j ? edge : 0.0);
    out[6 * (3 + i) + 3 + i] = rot;
  }
}

static void dw_disk_table(double a, double mu, const double* F, const double* centre, const double* params,
                          double* out) {
  double i30 = F[2], i31 = F[5], i32 = F[8];
  dw_disk_free(a, mu, F, out);
  int nw = (int)params[0];
  double t00 = 0, t01 = 0, t11 = 0, t02 = 0, t12 = 0, t22 = 0;
  double w00 = 0, w01 = 0, w11 = 0, w02 = 0, w12 = 0, w22 = 0;
  double x00 = 0, x01 = 0, x02 = 0, x10 = 0, x11 = 0, x12 = 0, x20 = 0, x21 = 0;
  double last_c = -1.0, beta = 0.0, e[DW_NF], d[6];
  for (int w = 0; w < nw; w++) {
    const double* wall = params + 5 + 4 * w;
    double n0 = wall[0], n1 = wall[1], n2 = wall[2];
    double gap = qm_rim_gap(a, F, centre, wall) / a;
    double v0 = n0 * F[0] + n1 * F[3] + n2 * F[6]; /* the wall normal in the disk's axes */
    double v1 = n0 * F[1] + n1 * F[4] + n2 * F[7];
    double c = n0 * i30 + n1 * i31 + n2 * i32;
    double sign = c >= 0.0 ? 1.0 : -1.0;
    c = fabs(c);
    double rho = sqrt(v0 * v0 + v1 * v1), x, y;
    if (rho > 1e-9) {
      x = -v0 / rho;
      y = -v1 / rho;
    } else { /* a flat disk: any direction in its plane */
      x = 1.0;
      y = 0.0;
    }
    double g = gap > DW_GAP_FLOOR ? gap : DW_GAP_FLOOR;
    if (c != last_c) {
      last_c = c;
      beta = acos(c < 1.0 ? c : 1.0);
    }
    dw_table_entries(params, g < DW_GAP_TOP ? g : DW_GAP_TOP, beta, e);
    double c0 = e[0] - 32.0 / 3.0, c1 = e[1] - 32.0 / 3.0, c2 = e[2] - 16.0, c02 = e[6];
    double r0 = e[3] - 32.0 / 3.0, r1 = e[4] - 32.0 / 3.0, r2 = e[5] - 32.0 / 3.0, r02 = e[11];
    double a01 = e[7], a21 = e[8], a10 = e[9], a12 = e[10];
    if (g > DW_GAP_TOP) { /* beyond the table: its top continued by the leading orders (wall_table._far) */
      double s2 = 1.0 - c * c, sin_tilt = sqrt(s2 > 0.0 ? s2 : 0.0);
      double q = (DW_GAP_TOP + sin_tilt) / (g + sin_tilt), q2 = q * q, dd[4], tt[4];
      double h = g + sin_tilt;
      dw_reflection(h, sin_tilt, c, dd);
      dw_reflection(h * q, sin_tilt, c, tt);
      c0 = dd[0] + q2 * (c0 - tt[0]);
      c1 = dd[1] + q2 * (c1 - tt[1]);
      c2 = dd[2] + q2 * (c2 - tt[2]);
      c02 = dd[3] + q2 * (c02 - tt[3]);
      a01 *= q2;
      a21 *= q2;
      a10 *= q2;
      a12 *= q2;
      r0 *= q * q2;
      r1 *= q * q2;
      r2 *= q * q2;
      r02 *= q * q2;
    }
    dw_turned(c0, c1, c2, c02, x, y, sign, d);
    t00 += d[0], t11 += d[1], t01 += d[2], t22 += d[3], t02 += d[4], t12 += d[5];
    dw_turned(r0, r1, r2, r02, x, y, sign, d);
    w00 += d[0], w11 += d[1], w01 += d[2], w22 += d[3], w02 += d[4], w12 += d[5];
    double xx = x * x, yy = y * y, xy = x * y, s10 = sign * a10, s01 = sign * a01;
    x00 -= (s10 + s01) * xy;
    x11 += (s10 + s01) * xy;
    x01 += s01 * xx - s10 * yy;
    x10 += s10 * xx - s01 * yy;
    x20 -= a21 * y;
    x21 += a21 * x;
    x02 -= a12 * y;
    x12 += a12 * x;
  }
  /* out += E S E^T block by block, S the sum scaled to the radius and the viscosity */
  double st = mu * a, sc = mu * a * a, sr = mu * a * a * a;
  for (int i = 0; i < 3; i++) {
    double f0 = F[3 * i], f1 = F[3 * i + 1], f2 = F[3 * i + 2];
    double u0 = st * (f0 * t00 + f1 * t01 + f2 * t02), u1 = st * (f0 * t01 + f1 * t11 + f2 * t12);
    double u2 = st * (f0 * t02 + f1 * t12 + f2 * t22);
    double p0 = sc * (f0 * x00 + f1 * x10 + f2 * x20), p1 = sc * (f0 * x01 + f1 * x11 + f2 * x21);
    double p2 = sc * (f0 * x02 + f1 * x12);
    double q0 = sr * (f0 * w00 + f1 * w01 + f2 * w02), q1 = sr * (f0 * w01 + f1 * w11 + f2 * w12);
    double q2 = sr * (f0 * w02 + f1 * w12 + f2 * w22);
    for (int j = 0; j < 3; j++) {
      double g0 = F[3 * j], g1 = F[3 * j + 1], g2 = F[3 * j + 2];
      double v = p0 * g0 + p1 * g1 + p2 * g2;
      out[6 * i + 3 + j] += v;
      out[6 * (3 + j) + i] += v;
      if (j >= i) {
        v = u0 * g0 + u1 * g1 + u2 * g2;
        out[6 * i + j] += v;
        if (j > i) out[6 * j + i] += v;
        v = q0 * g0 + q1 * g1 + q2 * g2;
        out[6 * (3 + i) + 3 + j] += v;
        if (j > i) out[6 * (3 + j) + 3 + i] += v;
      }
    }
  }
}

/* mobility.inverse3: out = A^-1 (A with row stride s) by cofactors; returns det A. */
static double dw_inverse3(const double* A, int s, double* out) {
#define A_(i, j) A[(i) * s + (j)]
  double c00 = A_(1, 1) * A_(2, 2) - A_(1, 2) * A_(2, 1);
  double c01 = A_(1, 2) * A_(2, 0) - A_(1, 0) * A_(2, 2);
  double c02 = A_(1, 0) * A_(2, 1) - A_(1, 1) * A_(2, 0);
  double det = A_(0, 0) * c00 + A_(0, 1) * c01 + A_(0, 2) * c02;
  double inv = 1.0 / det;
  out[0] = c00 * inv;
  out[3] = c01 * inv;
  out[6] = c02 * inv;
  out[1] = (A_(0, 2) * A_(2, 1) - A_(0, 1) * A_(2, 2)) * inv;
  out[4] = (A_(0, 0) * A_(2, 2) - A_(0, 2) * A_(2, 0)) * inv;
  out[7] = (A_(0, 1) * A_(2, 0) - A_(0, 0) * A_(2, 1)) * inv;
  out[2] = (A_(0, 1) * A_(1, 2) - A_(0, 2) * A_(1, 1)) * inv;
  out[5] = (A_(0, 2) * A_(1, 0) - A_(0, 0) * A_(1, 2)) * inv;
  out[8] = (A_(0, 0) * A_(1, 1) - A_(0, 1) * A_(1, 0)) * inv;
#undef A_
  return det;
}

/* walls.sym3_spread: the mean eigenvalue q, the spread p and the off-diagonal squares p1 of a symmetric
   3x3 (row stride s). */
static void dw_sym3_spread(const double* A, int s, double* q, double* p, double* p1) {
  *p1 = A[1] * A[1] + A[2] * A[2] + A[s + 2] * A[s + 2];
  *q = (A[0] + A[s + 1] + A[2 * s + 2]) / 3.0;
  double d0 = A[0] - *q, d1 = A[s + 1] - *q, d2 = A[2 * s + 2] - *q;
  *p = sqrt((d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * *p1) / 6.0);
}

/* walls._sym3_angle: the eigenvalues of a symmetric 3x3 (row stride s) are q + 2 p cos(phi + 2 pi k / 3);
   returns 1 (p and phi not computed) where it is diagonal to round-off. */
static int dw_sym3_angle(const double* A, int s, double* q, double* p, double* phi) {
  double p1;
  dw_sym3_spread(A, s, q, p, &p1);
  if (p1 <= 1e-30 * (*q * *q + 1e-300)) return 1;
  double b00 = A[0] - *q, b11 = A[s + 1] - *q, b22 = A[2 * s + 2] - *q, b01 = A[1], b02 = A[2], b12 = A[s + 2];
  double det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02);
  double r = 0.5 * det / (*p * *p * *p);
  r = r < -1.0 ? -1.0 : (r > 1.0 ? 1.0 : r);
  *phi = acos(r) / 3.0;
  return 0;
}

/* walls.sym3_largest: the largest eigenvalue of a symmetric 3x3 (closed form, Smith 1961). */
static double dw_sym3_largest(const double* A) {
  double q, p, phi;
  if (dw_sym3_angle(A, 3, &q, &p, &phi)) return fmax(A[0], fmax(A[4], A[8]));
  return q + 2.0 * p * cos(phi);
}

/* The mean of the smallest and the largest eigenvalue (row stride s), walls.sym3_largest's closed form
   with its two cosines summed into one: q + p cos(phi + pi/3). */
static double dw_sym3_extremes_mean(const double* A, int s) {
  double q, p, phi;
  if (dw_sym3_angle(A, s, &q, &p, &phi)) {
    double d0 = A[0], d1 = A[s + 1], d2 = A[2 * s + 2];
    return 0.5 * (fmin(d0, fmin(d1, d2)) + fmax(d0, fmax(d1, d2)));
  }
  return q + p * cos(phi + DW_PI / 3.0);
}

/* drag.c's qm_matched_fn, and mj/regime.py's matched_mass (its one implementation): out = (mass,
   inertia) matched to a disk's 6x6 resistance R (row major) for the step dt, dt times the mean of the
   extreme eigenvalues of its translational and of its rotational block ("matched" inertia). */
void qm_matched_mass(const double* R, double dt, double* out) {
  out[0] = dt * dw_sym3_extremes_mean(R, 6);
  out[1] = dt * dw_sym3_extremes_mean(R + 21, 6);
}

/* mobility.torque_free_resistance: out = R_tt - R_tr R_rr^-1 R_rt of a 6x6 R. */
static void dw_torque_free(const double* R, double* out) {
  double P[9];
  dw_inverse3(R + 21, 6, P);
  for (int i = 0; i < 3; i++) {
    double h[3];
    for (int c = 0; c < 3; c++) h[c] = R[6 * i + 3] * P[c] + R[6 * i + 4] * P[3 + c] + R[6 * i + 5] * P[6 + c];
    for (int j = 0; j < 3; j++) out[3 * i + j] = R[6 * i + j] - (h[0] * R[18 + j] + h[1] * R[24 + j] + h[2] * R[30 + j]);
  }
}

/* stokes.images._image_entries: the walls' image kernel in the wall's frame, times 8 pi mu. */
static void dw_image_entries(double R0, double R1, double R2, double h, double* g) {
  double rr = R0 * R0 + R1 * R1 + R2 * R2, iR = 1.0 / sqrt(rr), iR3 = iR / rr, iR5 = iR3 / rr, h2 = 2.0 * h;
  double c3 = 3.0 * iR5 * (R2 - h), d0 = h * iR3 - R2 * iR3;
  g[0] = -(iR + R0 * R0 * iR3) + h2 * (d0 + c3 * R0 * R0);  /* g00 */
  g[1] = -(R0 * R1 * iR3) + h2 * (c3 * R0 * R1);            /* g01 = g10 */
  g[2] = -(iR + R1 * R1 * iR3) + h2 * (d0 + c3 * R1 * R1);  /* g11 */
  g[3] = -(R0 * R2 * iR3) - h2 * (c3 * R0 * R2 - R0 * iR3); /* g02 */
  g[4] = -(R1 * R2 * iR3) - h2 * (c3 * R1 * R2 - R1 * iR3); /* g12 */
  g[5] = -(R2 * R0 * iR3) + h2 * (c3 * R2 * R0 + R0 * iR3); /* g20 */
  g[6] = -(R2 * R1 * iR3) + h2 * (c3 * R2 * R1 + R1 * iR3); /* g21 */
  g[7] = -(iR + R2 * R2 * iR3) - h2 * (d0 + c3 * R2 * R2);  /* g22 */
}

/* disk_walls._coupled_mobility: blocks (n, 36) each disk's table resistance, T (3n x 3n, zeros on entry)
   the capped couplings between their translations. */
static void dw_mobility(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                        const double* params, double* blocks, double* T) {
  int nw = (int)params[0], m3 = 3 * n;
  const double* wframes = params + 5 + 4 * nw;
  double soft[QM_MAX_COUPLED], low[QM_MAX_COUPLED], loc[QM_MAX_COUPLED][3 * QM_MAX_WALLS], q, p, p1;
  for (int i = 0; i < n; i++) {
    dw_disk_table(radii[i], mu, xmat + 9 * i, xpos + 3 * i, params, blocks + 36 * i);
    dw_sym3_spread(blocks + 36 * i, 6, &q, &p, &p1);
    low[i] = 1.0 / (q + 2.0 * p * (1.0 + 1e-12));
    soft[i] = 0.0;
    for (int w = 0; w < nw; w++) {
      const double* Q = wframes + 9 * w;
      const double* x = xpos + 3 * i;
      for (int c = 0; c < 3; c++) loc[i][3 * w + c] = Q[c] * x[0] + Q[3 + c] * x[1] + Q[6 + c] * x[2];
      loc[i][3 * w + 2] -= params[5 + 4 * w + 3];
    }
  }
  double cap = 0.5 / (n - 1 > 1 ? n - 1 : 1);
  for (int i = 0; i < n; i++) {
    for (int j = i + 1; j < n; j++) {
      double G[9] = {0}, g[8];
      for (int k = 0; k < nw; k++) { /* stokes.images.image_kernel_local */
        const double* Q = wframes + 9 * k;
        const double *X = loc[i] + 3 * k, *Y = loc[j] + 3 * k;
        double h = Y[2];
        dw_image_entries(X[0] - Y[0], X[1] - Y[1], X[2] + h, h, g);
        for (int r = 0; r < 3; r++) {
          double q0 = Q[3 * r], q1 = Q[3 * r + 1], q2 = Q[3 * r + 2];
          double a0 = q0 * g[0] + q1 * g[1] + q2 * g[5];
          double a1 = q0 * g[1] + q1 * g[2] + q2 * g[6];
          double a2 = q0 * g[3] + q1 * g[4] + q2 * g[7];
          for (int s = 0; s < 3; s++) G[3 * r + s] += a0 * Q[3 * s] + a1 * Q[3 * s + 1] + a2 * Q[3 * s + 2];
        }
      }
      const double *ci = xpos + 3 * i, *cj = xpos + 3 * j;
      double dv[3] = {ci[0] - cj[0], ci[1] - cj[1], ci[2] - cj[2]};
      double ir = 1.0 / sqrt(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]), norm = 0.0;
      for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) {
          double v = (G[3 * a + b] + dv[a] * dv[b] * ir * ir * ir + (a == b ? ir : 0.0)) / (8.0 * DW_PI * mu);
          G[3 * a + b] = v;
          norm += v * v;
        }
      }
      norm = sqrt(norm);
      double scale = 1.0;
      if (cap * sqrt(low[i] * low[j]) < norm) { /* the cap may bite: the torque-free mobilities */
        int pair[2] = {i, j};
        for (int t = 0; t < 2; t++) {
          int k = pair[t];
          if (soft[k] == 0.0) {
            double tf[9];
            dw_torque_free(blocks + 36 * k, tf);
            soft[k] = 1.0 / dw_sym3_largest(tf);
          }
        }
        double limit = cap * sqrt(soft[i] * soft[j]) / norm;
        scale = limit < 1.0 ? limit : 1.0;
      }
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) T[(3 * i + a) * m3 + 3 * j + b] = T[(3 * j + b) * m3 + 3 * i + a] = scale * G[3 * a + b];
    }
  }
}

/* mobility._spd_inverse3: out = A^-1 (3n x 3n, SPD) by sweeping its 3x3 blocks; A destroyed; 0 (out
   untouched) at the first pivot block that is not positive definite. */
static int dw_spd_inverse3(int n, double* A, double* out) {
  int m3 = 3 * n;
  double P[9], B[QM_MAX_COUPLED][9];
#define AB(i, j) (A + (3 * (i)) * m3 + 3 * (j))
  for (int k = 0; k < n; k++) {
    double* Akk = AB(k, k);
    double det = dw_inverse3(Akk, m3, P);
    if (!(Akk[0] > 0.0 && Akk[0] * Akk[m3 + 1] - Akk[1] * Akk[m3] > 0.0 && det > 0.0)) return 0;
    for (int j = 0; j < n; j++) {
      if (j == k) continue;
      const double* Akj = AB(k, j);
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
          B[j][3 * a + b] = P[3 * a] * Akj[b] + P[3 * a + 1] * Akj[m3 + b] + P[3 * a + 2] * Akj[2 * m3 + b];
    }
    for (int i = 0; i < n; i++) {
      if (i == k) continue;
      const double* Aki = AB(k, i);
      for (int j = i; j < n; j++) {
        if (j == k) continue;
        double* Aij = AB(i, j);
        for (int a = 0; a < 3; a++) {
          for (int b = 0; b < 3; b++) {
            Aij[a * m3 + b] -= Aki[a] * B[j][b] + Aki[m3 + a] * B[j][3 + b] + Aki[2 * m3 + a] * B[j][6 + b];
            if (j > i) A[(3 * j + b) * m3 + 3 * i + a] = Aij[a * m3 + b];
          }
        }
      }
    }
    for (int j = 0; j < n; j++) {
      if (j == k) continue;
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) A[(3 * k + a) * m3 + 3 * j + b] = A[(3 * j + b) * m3 + 3 * k + a] = B[j][3 * a + b];
    }
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++) Akk[a * m3 + b] = -0.5 * (P[3 * a + b] + P[3 * b + a]);
  }
#undef AB
  for (int i = 0; i < m3; i++) {
    for (int j = 0; j <= i; j++) {
      double v = -0.5 * (A[i * m3 + j] + A[j * m3 + i]);
      out[i * m3 + j] = out[j * m3 + i] = v;
    }
  }
  return 1;
}

/* mobility._diagonal_block: a disk's 6x6 diagonal block of R from S = (S^-1)_mm (row stride s), K_m, E_m. */
static void dw_diagonal_block(const double* S, int s, const double* K, const double* E, double* out) {
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      out[6 * i + j] = S[i * s + j];
      double h = S[i * s] * K[j] + S[i * s + 1] * K[3 + j] + S[i * s + 2] * K[6 + j];
      out[6 * i + 3 + j] = out[6 * (3 + j) + i] = h;
    }
  }
  for (int i = 0; i < 3; i++) {
    for (int j = i; j < 3; j++) {
      double v = (K[i] * out[3 + j] + K[3 + i] * out[9 + j] + K[6 + i] * out[15 + j]) + 0.5 * (E[3 * i + j] + E[3 * j + i]);
      out[6 * (3 + i) + 3 + j] = out[6 * (3 + j) + 3 + i] = v;
    }
  }
}

/* mobility._schur: K_m, E_m of each disk and Sinv (3n x 3n) = S^-1, the translations' Schur complement of
   the grand mobility (own blocks on its diagonal, T between the translations); T destroyed. 0 if not PD. */
static int dw_schur(int n, const double* own, double* T, double (*K)[9], double (*E)[9], double* Sinv) {
  int m3 = 3 * n;
  double P[9];
  for (int m = 0; m < n; m++) {
    const double* R = own + 36 * m;
    dw_inverse3(R, 6, P);
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) K[m][3 * i + j] = P[3 * i] * R[3 + j] + P[3 * i + 1] * R[9 + j] + P[3 * i + 2] * R[15 + j];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        E[m][3 * i + j] = R[6 * (3 + i) + 3 + j] -
                          (R[6 * (3 + i)] * K[m][j] + R[6 * (3 + i) + 1] * K[m][3 + j] + R[6 * (3 + i) + 2] * K[m][6 + j]);
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) T[(3 * m + i) * m3 + 3 * m + j] = 0.5 * (P[3 * i + j] + P[3 * j + i]);
  }
  return dw_spd_inverse3(n, T, Sinv);
}

/* mobility.interacting_wrench: wrench = R twist and diag R's diagonal blocks, R the inverse of the grand
   mobility; T destroyed. 0 if not PD. */
static int dw_interacting_wrench(int n, const double* own, double* T, const double* twist, double* wrench,
                                 double* diag) {
  int m3 = 3 * n;
  double K[QM_MAX_COUPLED][9], E[QM_MAX_COUPLED][9], Sinv[9 * QM_MAX_COUPLED * QM_MAX_COUPLED], y[3 * QM_MAX_COUPLED];
  if (!dw_schur(n, own, T, K, E, Sinv)) return 0;
  for (int m = 0; m < n; m++) {
    const double* w = twist + 6 * m + 3;
    for (int i = 0; i < 3; i++) y[3 * m + i] = twist[6 * m + i] + (K[m][3 * i] * w[0] + K[m][3 * i + 1] * w[1] + K[m][3 * i + 2] * w[2]);
  }
  for (int m = 0; m < n; m++) {
    for (int i = 0; i < 3; i++) {
      double acc = 0.0;
      for (int j = 0; j < m3; j++) acc += Sinv[(3 * m + i) * m3 + j] * y[j];
      wrench[6 * m + i] = acc;
    }
    const double *f = wrench + 6 * m, *w = twist + 6 * m + 3;
    for (int i = 0; i < 3; i++)
      wrench[6 * m + 3 + i] = (K[m][i] * f[0] + K[m][3 + i] * f[1] + K[m][6 + i] * f[2]) +
                              (E[m][3 * i] * w[0] + E[m][3 * i + 1] * w[1] + E[m][3 * i + 2] * w[2]);
    dw_diagonal_block(Sinv + (3 * m) * m3 + 3 * m, m3, K[m], E[m], diag + 36 * m);
  }
  return 1;
}

/* mobility.interacting_resistance: R (6n x 6n, row major) itself, the inverse of the grand mobility; T
   destroyed. 0 (R untouched) if not PD. */
static int dw_interacting_resistance(int n, const double* own, double* T, double* R) {
  int m3 = 3 * n, m6 = 6 * n;
  double K[QM_MAX_COUPLED][9], E[QM_MAX_COUPLED][9], Sinv[9 * QM_MAX_COUPLED * QM_MAX_COUPLED], D[36], H[9];
  if (!dw_schur(n, own, T, K, E, Sinv)) return 0;
  for (int m = 0; m < n; m++) {
    dw_diagonal_block(Sinv + (3 * m) * m3 + 3 * m, m3, K[m], E[m], D);
    for (int i = 0; i < 6; i++)
      for (int j = 0; j < 6; j++) R[(6 * m + i) * m6 + 6 * m + j] = D[6 * i + j];
    for (int q = m + 1; q < n; q++) {
      const double *S = Sinv + (3 * m) * m3 + 3 * q, *Kq = K[q], *Km = K[m];
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
          double s = S[i * m3 + j];
          R[(6 * m + i) * m6 + 6 * q + j] = R[(6 * q + j) * m6 + 6 * m + i] = s;
          H[3 * i + j] = S[i * m3] * Kq[j] + S[i * m3 + 1] * Kq[3 + j] + S[i * m3 + 2] * Kq[6 + j]; /* (S K)_mq */
        }
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
          R[(6 * m + i) * m6 + 6 * q + 3 + j] = R[(6 * q + 3 + j) * m6 + 6 * m + i] = H[3 * i + j];
          /* R_tr's (q, m) block is S_qm K_m = (K_m^T S_mq)^T */
          double v = Km[i] * S[j] + Km[3 + i] * S[m3 + j] + Km[6 + i] * S[2 * m3 + j];
          R[(6 * q + j) * m6 + 6 * m + 3 + i] = R[(6 * m + 3 + i) * m6 + 6 * q + j] = v;
        }
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
          double v = Km[i] * H[j] + Km[3 + i] * H[3 + j] + Km[6 + i] * H[6 + j]; /* (K^T S K)_mq */
          R[(6 * m + 3 + i) * m6 + 6 * q + 3 + j] = R[(6 * q + 3 + j) * m6 + 6 * m + 3 + i] = v;
        }
    }
  }
  return 1;
}

/* coupled_resistance's R (6n x 6n, row major) itself, for the analytic backend and MuJoCo's own evaluations
   (FluidModel.native_resistance_entry): 0, with R coupled, or with each disk's own block where the grand
   mobility was not positive definite (as coupled_resistance leaves it); -1 (nothing written) past 16 disks
   or 64 walls. */
int qm_disk_walls_resistance(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                             const double* params, int nparams, double* R) {
  double blocks[36 * QM_MAX_COUPLED], T[9 * QM_MAX_COUPLED * QM_MAX_COUPLED];
  (void)nparams;
  if (n < 1 || n > QM_MAX_COUPLED || (int)params[0] > QM_MAX_WALLS) return -1;
  memset(T, 0, 9 * n * n * sizeof(double));
  dw_mobility(n, radii, mu, xmat, xpos, params, blocks, T);
  if (dw_interacting_resistance(n, blocks, T, R)) return 0;
  memset(R, 0, 36 * n * n * sizeof(double));
  for (int m = 0; m < n; m++)
    for (int i = 0; i < 6; i++)
      for (int j = 0; j < 6; j++) R[(6 * m + i) * 6 * n + 6 * m + j] = blocks[36 * m + 6 * i + j];
  return 0;
}

/* The coupled entry point (drag.c's qm_coupled_fn): R twist and R's diagonal blocks (disk_walls.
   coupled_resistance's R, not formed) of n disks (at most 16) at
   xpos with site matrices xmat and twists (velocity, angular velocity; world components); params:
   wall_table.parameters of the walls. Returns 1 where the disks were coupled, 0 where the grand mobility
   was not positive definite and each disk got its own block, -1 (nothing written) past 16 disks or 64
   walls, which every caller refuses first. */
int qm_disk_walls_wrench(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                         const double* twist, const double* params, int nparams, double* wrench, double* diag) {
  double blocks[36 * QM_MAX_COUPLED], T[9 * QM_MAX_COUPLED * QM_MAX_COUPLED];
  (void)nparams;
  if (n < 1 || n > QM_MAX_COUPLED || (int)params[0] > QM_MAX_WALLS) return -1;
  memset(T, 0, 9 * n * n * sizeof(double));
  dw_mobility(n, radii, mu, xmat, xpos, params, blocks, T);
  if (dw_interacting_wrench(n, blocks, T, twist, wrench, diag)) return 1;
  for (int m = 0; m < n; m++) { /* uncoupled: each disk's own block */
    const double *R = blocks + 36 * m, *v = twist + 6 * m;
    for (int i = 0; i < 6; i++) {
      double acc = 0.0;
      for (int j = 0; j < 6; j++) acc += R[6 * i + j] * v[j];
      wrench[6 * m + i] = acc;
    }
    memcpy(diag + 36 * m, R, 36 * sizeof(double));
  }
  return 0;
}

/* The coupled entry point with drag.c's signature (void). */
void qm_disk_walls_coupled(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                           const double* twist, const double* params, int nparams, double* wrench, double* diag) {
  qm_disk_walls_wrench(n, radii, mu, xmat, xpos, twist, params, nparams, wrench, diag);
}

/* One disk's table resistance (out 6x6, row major): wall_table.disk_resistance_table, for the tests. */
void qm_disk_walls_table(double a, double mu, const double* xmat, const double* xpos, const double* params,
                         double* out) {
  dw_disk_table(a, mu, xmat, xpos, params, out);
}

/* --- fluid.model oseen (free space): the disks coupled as point forces by the Oseen tensor ---------------- */

/* oseen.oseen_resistance (a qm_resistance_entry): R (6n x 6n, row major) = M^-1, the disks' own free-space mobilities on M's
   diagonal and the Oseen tensor (I + d d^T / |d|^2) / (8 pi mu |d|) between the translations of different
   disks; 0, 1 where M is not positive definite (disks too close for the first reflection; R untouched), -1
   past 16 disks. params: none read (the model's native params, one zero). */
int qm_oseen_resistance(int n, const double* radii, double mu, const double* xmat, const double* xpos,
                        const double* params, int nparams, double* R) {
  double own[36 * QM_MAX_COUPLED], T[9 * QM_MAX_COUPLED * QM_MAX_COUPLED];
  (void)params;
  (void)nparams;
  if (n < 1 || n > QM_MAX_COUPLED) return -1;
  int m3 = 3 * n;
  memset(T, 0, 9 * n * n * sizeof(double));
  for (int k = 0; k < n; k++) {
    dw_disk_free(radii[k], mu, xmat + 9 * k, own + 36 * k);
    for (int j = 0; j < k; j++) {
      double d[3] = {xpos[3 * k] - xpos[3 * j], xpos[3 * k + 1] - xpos[3 * j + 1], xpos[3 * k + 2] - xpos[3 * j + 2]};
      double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], c = 1.0 / (8.0 * M_PI * mu * sqrt(r2));
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
          T[(3 * k + a) * m3 + 3 * j + b] = T[(3 * j + b) * m3 + 3 * k + a] = c * ((a == b ? 1.0 : 0.0) + d[a] * d[b] / r2);
    }
  }
  return dw_interacting_resistance(n, own, T, R) ? 0 : 1;
}
