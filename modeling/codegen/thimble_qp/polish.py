r"""``_thimble_qp.c``, part 2: the exact polishing step on OSQP's active set.

Assembled by :mod:`haptic_codegen.modeling.codegen.thimble_qp.template` (``{prefix}`` is the
symbol prefix of OSQP's workspace, ``{{``/``}}`` follow ``str.format``).
"""

from __future__ import annotations

__all__ = ["POLISH"]

POLISH = r"""
/* ---- polishing: the equality-constrained QP on OSQP's active set ------------------------
 * The rule and the regularised, iteratively refined KKT solve of OSQP's polish.c; accepted
 * when the point is feasible and the multipliers have the signs of their bounds. */
static void hc_rows(double t, double f_max, int row, double *a, double *lo, double *hi) {{
  int i = row / 5, k = row % 5;
  memset(a, 0, NX * sizeof(double));
  a[3 * i + 2] = (k == 0) ? 1.0 : ((k % 2) ? -t : t);
  if (k == 1 || k == 2) a[3 * i] = 1.0;
  if (k == 3 || k == 4) a[3 * i + 1] = 1.0;
  *lo = (k == 0 || k == 2 || k == 4) ? 0.0 : -HC_INF;
  *hi = (k == 0) ? f_max : ((k % 2) ? 0.0 : HC_INF);
}}

static int hc_lu(double *m, int n, int *pivot) {{
  int i, j, k;
  for (k = 0; k < n; ++k) {{
    int best = k;
    for (i = k + 1; i < n; ++i)
      if (fabs(m[i * n + k]) > fabs(m[best * n + k])) best = i;
    if (m[best * n + k] == 0.0) return -1;
    pivot[k] = best;
    if (best != k)
      for (j = 0; j < n; ++j) {{
        double tmp = m[k * n + j];
        m[k * n + j] = m[best * n + j];
        m[best * n + j] = tmp;
      }}
    for (i = k + 1; i < n; ++i) {{
      double factor = (m[i * n + k] /= m[k * n + k]);
      for (j = k + 1; j < n; ++j) m[i * n + j] -= factor * m[k * n + j];
    }}
  }}
  return 0;
}}

static void hc_lu_solve(const double *m, int n, const int *pivot, double *b) {{
  int i, j;
  for (i = 0; i < n; ++i) {{
    double tmp = b[pivot[i]];
    b[pivot[i]] = b[i];
    b[i] = tmp;
    for (j = 0; j < i; ++j) b[i] -= m[i * n + j] * b[j];
  }}
  for (i = n - 1; i >= 0; --i) {{
    for (j = i + 1; j < n; ++j) b[i] -= m[i * n + j] * b[j];
    b[i] /= m[i * n + i];
  }}
}}

/* Solve the equality-constrained QP on the rows flagged in `active`: sol = [x; multipliers
 * of the active rows]; 0 if the regularised KKT matrix is singular. */
static int hc_equality_qp(const hc_state *s, const double *q, const int *active, double *x,
                          double *multiplier, double *scale_out) {{
  double rows[NC][NX], kkt[NK * NK], reg[NK * NK], rhs[NK], sol[NK], res[NK], scale = 1.0;
  int index[NC], pivot[NK], m = 0, n, i, j, it;
  for (i = 0; i < NC; ++i) {{
    double lo, hi;
    if (!active[i]) continue;
    hc_rows(s->tan_tilt, s->f_max, i, rows[m], &lo, &hi);
    rhs[NX + m] = active[i] > 0 ? hi : lo;
    index[m++] = i;
  }}
  n = NX + m;
  memset(kkt, 0, sizeof(double) * (size_t)(n * n));
  for (i = 0; i < NX; ++i)
    for (j = 0; j < NX; ++j) kkt[i * n + j] = s->p[i * NX + j];
  for (i = 0; i < m; ++i)
    for (j = 0; j < NX; ++j) kkt[(NX + i) * n + j] = kkt[j * n + NX + i] = rows[i][j];
  memcpy(reg, kkt, sizeof(double) * (size_t)(n * n));
  for (i = 0; i < n; ++i) reg[i * n + i] += (i < NX) ? POLISH_DELTA : -POLISH_DELTA;
  if (hc_lu(reg, n, pivot)) return 0;
  for (i = 0; i < NX; ++i) rhs[i] = -q[i];
  for (i = 0; i < n; ++i) scale = fmax(scale, fabs(rhs[i]));
  memset(sol, 0, sizeof sol);
  for (it = 0; it < POLISH_REFINE; ++it) {{
    double step = 0.0;
    for (i = 0; i < n; ++i) {{
      res[i] = rhs[i];
      for (j = 0; j < n; ++j) res[i] -= kkt[i * n + j] * sol[j];
    }}
    hc_lu_solve(reg, n, pivot, res);
    for (i = 0; i < n; ++i) {{
      sol[i] += res[i];
      step = fmax(step, fabs(res[i]));
    }}
    if (step <= 1e-15 * scale) break;
  }}
  for (i = 0; i < n; ++i) {{  /* the unregularised KKT system must hold */
    res[i] = rhs[i];
    for (j = 0; j < n; ++j) res[i] -= kkt[i * n + j] * sol[j];
    if (!(fabs(res[i]) <= 1e-12 * scale)) return 0;
  }}
  memcpy(x, sol, NX * sizeof(double));
  for (i = 0; i < NC; ++i) multiplier[i] = 0.0;
  for (i = 0; i < m; ++i) multiplier[index[i]] = sol[NX + i];
  *scale_out = scale;
  return 1;
}}

/* OSQP's active set of an ADMM iterate (the rule of OSQP's polish.c): lower bound active
 * when z - l < -y, upper when u - z < y, with z = A x. */
static void hc_active_set(const hc_state *s, const double *x, const double *y, int *active) {{
  int i, j;
  for (i = 0; i < NC; ++i) {{
    double a[NX], lo, hi, z = 0.0;
    hc_rows(s->tan_tilt, s->f_max, i, a, &lo, &hi);
    for (j = 0; j < NX; ++j) z += a[j] * x[j];
    active[i] = (hi - z < y[i]) ? 1 : ((z - lo < -y[i]) ? -1 : 0);
  }}
}}

/* Polishing: from the active set `active` (in/out), solve the equality QP exactly and
 * correct the set until the point is feasible and every multiplier has the sign of its
 * bound (a primal-dual active-set step; OSQP's polishing stops after the first solve). The
 * accepted point satisfies the KKT conditions of the QP, so it is its unique minimiser.
 * 1 = accepted (`out` written). */
static int hc_polish(const hc_state *s, const double *q, int *active, double *out) {{
  int i, j, round;
  double point[NX], multiplier[NC], scale;
  for (round = 0; round < POLISH_ROUNDS; ++round) {{
    int worst_row = -1, worst_kind = 0;
    double worst = 0.0;
    if (!hc_equality_qp(s, q, active, point, multiplier, &scale)) return 0;
    for (i = 0; i < NC; ++i) {{
      /* OSQP's sign convention: y > 0 pushes on an upper bound, y < 0 on a lower one */
      double wrong = active[i] > 0 ? -multiplier[i] : (active[i] < 0 ? multiplier[i] : 0.0);
      if (wrong > 1e-12 * scale && wrong > worst) {{
        worst = wrong;
        worst_row = i;
        worst_kind = 0;
      }}
    }}
    if (worst_row < 0) {{
      for (i = 0; i < NC; ++i) {{
        double a[NX], lo, hi, z = 0.0;
        if (active[i]) continue;
        hc_rows(s->tan_tilt, s->f_max, i, a, &lo, &hi);
        for (j = 0; j < NX; ++j) z += a[j] * point[j];
        if (z - hi > 1e-12 * scale && z - hi > worst) {{
          worst = z - hi;
          worst_row = i;
          worst_kind = 1;
        }}
        if (lo - z > 1e-12 * scale && lo - z > worst) {{
          worst = lo - z;
          worst_row = i;
          worst_kind = -1;
        }}
      }}
    }}
    if (worst_row < 0) {{
      memcpy(out, point, sizeof point);
      return 1;
    }}
    active[worst_row] = worst_kind;  /* drop a wrong-signed row or add the most violated */
  }}
  return 0;
}}

"""[1:]  # the text starts on the line after the quotes
