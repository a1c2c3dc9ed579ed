/* dzsym's adaptive integrator: an embedded Dormand-Prince 5(4) pair with step-size control, dense
 * output, exact projection of estimates and location of switching events, around the generated
 * right-hand side and event functions (compiled together with them: the file that includes this
 * one defines DZ_RHS, DZ_RHS_WORK, DZ_EVENTS, DZ_EVENTS_WORK and includes the generated C first).
 *
 * Method: Hairer, Norsett and Wanner, Solving ODEs I, II.5 (DOPRI5: the tableau, the error
 * estimate b5 - b4, the step-size controller with Lund stabilisation, the 4th-order dense output).
 *
 * Events. g_i(t, x, p) are the switching functions of the law (a Piecewise's conditions, the
 * arguments of sat +- 1, sign, Abs, Heaviside, Min/Max and each projection edge). The mode of an
 * event is sign(g_i) in {-1, 0, 1}. After an accepted step from t to t + h whose end mode differs,
 * the first change is bracketed by bisection on the dense output to [tl, tr], tr - tl <= event_tol;
 * the step is rejected and retaken from t to tl (all its stages then lie on the old side), and the
 * integration hops from tl to tr (an Euler step of at most event_tol) and restarts there with a
 * fresh first stage, on the new side.
 *
 * Sliding (Filippov). At each located crossing of a surface g_i with a nonzero gradient, the two
 * one-sided fields f-, f+ are the limits on the surface, each extrapolated linearly from the points
 * of the same normal where g_i = -delta, -2 delta (and +delta, +2 delta): a component that is
 * continuous across the surface (an estimate's rate |s_eps| that is zero on s = epsilon) then has no
 * O(delta) error, which the convex combination below would integrate into a drift of V at a rate
 * proportional to delta, whatever the tolerance. When both point at the surface (dg/dt > 0 below,
 * < 0 above) the solution slides: the
 * right-hand side becomes (1 - a) f- + a f+, a = s-/(s- - s+) (dg_i/dt = 0), the surfaces that
 * change sign between the two points are not located, and the sliding ends (located by bisection
 * on the dense output) where the condition stops holding. Chattering guard, for surfaces where
 * that is not possible: an event that crosses more than chatter_count times within min_dwell
 * seconds (a hop across it that leaves it on the same side counts as a crossing) is not located
 * again until min_dwell has passed (the steps then go across it under error control alone, as a
 * blind method does).
 *
 * Projection: after every accepted step (and every hop and sample) each projected estimate is
 * clipped onto [lo, hi]; the first stage is re-evaluated when a clip moved the state.
 *
 * Monitor (when the including file defines DZ_MONITOR, DZ_MONITOR_WORK): a function of (t, x, p)
 * returning 2 n_mon values, f_1..f_n_mon then g_1..g_n_mon, evaluated at the end of every accepted
 * step and every hop; for each k the driver keeps the smallest g_k - f_k (NaN or infinity counts as
 * -infinity), its time and f_k, g_k there, so a property read at every step costs no memory.
 */

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  long n, n_ev;
  const double* p;
  const casadi_real** arg;
  casadi_real** res;
  casadi_int* iw;
  casadi_real* w;
  long rhs_calls, event_calls;
  int failed;
  long slide;        /* the surface slid on, or -1 */
  double delta;      /* half-width of the two sides, in units of g */
  double *xm, *xp, *fm, *fp, *x2, *f2, *jg, *jx, *jt, *gs; /* scratch */
} dz_ctx;

static void dz_raw(dz_ctx* c, double t, const double* x, double* out) {
  c->arg[0] = &t; c->arg[1] = x; c->arg[2] = c->p; c->res[0] = out;
  if (DZ_RHS(c->arg, c->res, c->iw, c->w, 0)) c->failed = 1;
  c->rhs_calls++;
}

static void dz_g(dz_ctx* c, double t, const double* x, double* out) {
  c->arg[0] = &t; c->arg[1] = x; c->arg[2] = c->p; c->res[0] = out;
  if (DZ_EVENTS(c->arg, c->res, c->iw, c->w, 0)) c->failed = 1;
  c->event_calls++;
}

/* The one-sided fields of surface i at (t, x): c->fm, c->fp, the limits on the surface of the fields
 * below and above it, from the points of the gradient's line where g_i = -delta, -2 delta and +delta,
 * +2 delta (c->xm, c->xp are left at -delta, +delta); *sm, *sp their dg_i/dt. 0 when the gradient is 0. */
static int dz_sides(dz_ctx* c, double t, const double* x, long i, double* sm, double* sp) {
  long n = c->n, n_ev = c->n_ev, k;
  c->arg[0] = &t; c->arg[1] = x; c->arg[2] = c->p;
  c->res[0] = c->jg; c->res[1] = c->jx; c->res[2] = c->jt;
  if (DZ_EVJAC(c->arg, c->res, c->iw, c->w, 0)) c->failed = 1;
  c->event_calls++;
  double norm2 = 0.0, gi = c->jg[i], gt = c->jt[i];
  for (k = 0; k < n; k++) norm2 += c->jx[i + n_ev * k] * c->jx[i + n_ev * k];
  if (!(norm2 > 0) || !isfinite(norm2)) return 0;
  for (k = 0; k < n; k++) {
    double d = c->jx[i + n_ev * k] / norm2;
    c->xm[k] = x[k] + (-c->delta - gi) * d;
    c->xp[k] = x[k] + (c->delta - gi) * d;
  }
  dz_raw(c, t, c->xm, c->fm);
  dz_raw(c, t, c->xp, c->fp);
  for (long side = -1; side <= 1; side += 2) {
    double* f1 = side < 0 ? c->fm : c->fp;
    for (k = 0; k < n; k++) c->x2[k] = x[k] + (2.0 * side * c->delta - gi) * (c->jx[i + n_ev * k] / norm2);
    dz_raw(c, t, c->x2, c->f2);
    for (k = 0; k < n; k++) f1[k] = 2.0 * f1[k] - c->f2[k];
  }
  double a = gt, b = gt;
  for (k = 0; k < n; k++) { a += c->jx[i + n_ev * k] * c->fm[k]; b += c->jx[i + n_ev * k] * c->fp[k]; }
  *sm = a; *sp = b;
  return 1;
}

static void dz_f(dz_ctx* c, double t, const double* x, double* out) {
  if (c->slide < 0) { dz_raw(c, t, x, out); return; }
  double sm, sp, a = 0.5;
  if (!dz_sides(c, t, x, c->slide, &sm, &sp)) { dz_raw(c, t, x, out); return; }
  if (sm - sp != 0) a = sm / (sm - sp);
  if (a < 0) a = 0; else if (a > 1) a = 1;
  for (long k = 0; k < c->n; k++) out[k] = (1 - a) * c->fm[k] + a * c->fp[k];
}

/* Whether the solution slides on surface i at (t, x). */
static int dz_slides(dz_ctx* c, double t, const double* x, long i) {
  double sm, sp;
  return dz_sides(c, t, x, i, &sm, &sp) && sm > 0 && sp < 0;
}

static int dz_sign(double v) { return (v > 0) - (v < 0); }

/* The first event (not guarded, not coupled to the sliding surface) whose mode differs; -1 if none.
 * Leaving a surface the state sits exactly on (mode 0: a state that starts at qdot = 0) is not located:
 * there is no crossing to bracket, and an Euler hop of event_tol from g = 0 may leave g = 0 exactly (a
 * rate that is zero there), which would hop again and again without the step ever growing. */
static long dz_changed(long n_ev, const double* g, const int* mode, const double* guard, const int* coupled,
                       double t) {
  for (long i = 0; i < n_ev; i++)
    if (!coupled[i] && mode[i] != 0 && dz_sign(g[i]) != mode[i] && !(t < guard[i])) return i;
  return -1;
}

static int dz_clip(long n_proj, const long* idx, const double* lo, const double* hi, double* x) {
  int moved = 0;
  for (long j = 0; j < n_proj; j++) {
    double v = x[idx[j]];
    if (v > hi[j]) { x[idx[j]] = hi[j]; moved = 1; }
    else if (v < lo[j]) { x[idx[j]] = lo[j]; moved = 1; }
  }
  return moved;
}

static double dz_norm(long n, const double* e, const double* y, const double* y1, double rtol, double atol) {
  double s = 0.0;
  for (long i = 0; i < n; i++) {
    double sk = atol + rtol * fmax(fabs(y[i]), fabs(y1[i]));
    double r = e[i] / sk;
    s += r * r;
  }
  return sqrt(s / (double)n);
}

/* The dense output at theta in [0, 1] of the step [t, t + h] (Hairer's CONTD5). */
static void dz_dense(long n, const double* r1, const double* r2, const double* r3, const double* r4,
                     const double* r5, double theta, double* out) {
  double theta1 = 1.0 - theta;
  for (long i = 0; i < n; i++)
    out[i] = r1[i] + theta * (r2[i] + theta1 * (r3[i] + theta * (r4[i] + theta1 * r5[i])));
}

enum { DZ_OK = 0, DZ_STEP_TOO_SMALL = 1, DZ_TOO_MANY_STEPS = 2, DZ_BAD_STATE = 3, DZ_EVAL_FAILED = 4,
       DZ_NO_MEMORY = 5 };

/* stats (out, 17 entries): 0 accepted steps, 1 rejected steps, 2 rhs calls, 3 events located,
 * 4 t reached, 5 index of the offending state (-1 none), 6 samples written, 7 guards started,
 * 8 event function calls, 9 steps retaken to an event, 10 smallest step, 11 largest step,
 * 12 sliding phases, 13 time spent sliding, 14 crossings logged, 15 the surface slid on at the end (-1
 * none), 16 hops that did not cross. event_log (out, 2 log_size): the
 * first log_size located crossings as (time just past the crossing, event index). crossings (out, 2 n_ev, may be NULL): per event, the
 * crossings located, then the crossings stepped over (guarded or coupled). mon_out (out, 4 n_mon,
 * with DZ_MONITOR): per monitored pair k, the smallest g_k - f_k over the accepted steps, its time,
 * f_k and g_k there (mon_out[4k .. 4k + 3]). */
CASADI_SYMBOL_EXPORT long dz_adaptive_run(
    long n, const double* p, const double* x0, double t0, long n_out, const double* t_out, double* X_out,
    double rtol, double atol, double h_init, double h_max, long max_steps,
    long n_proj, const long* proj_idx, const double* proj_lo, const double* proj_hi, const double* limits,
    long n_ev, int locate, double event_tol, double min_dwell, long chatter_count, int sliding, double delta,
    double* stats, double* crossings, long log_size, double* event_log, long n_mon, double* mon_out) {
  static const double c2 = 0.2, c3 = 0.3, c4 = 0.8, c5 = 8.0 / 9.0;
  static const double a21 = 0.2, a31 = 3.0 / 40.0, a32 = 9.0 / 40.0, a41 = 44.0 / 45.0, a42 = -56.0 / 15.0,
      a43 = 32.0 / 9.0, a51 = 19372.0 / 6561.0, a52 = -25360.0 / 2187.0, a53 = 64448.0 / 6561.0,
      a54 = -212.0 / 729.0, a61 = 9017.0 / 3168.0, a62 = -355.0 / 33.0, a63 = 46732.0 / 5247.0,
      a64 = 49.0 / 176.0, a65 = -5103.0 / 18656.0, a71 = 35.0 / 384.0, a73 = 500.0 / 1113.0,
      a74 = 125.0 / 192.0, a75 = -2187.0 / 6784.0, a76 = 11.0 / 84.0;
  static const double e1 = 71.0 / 57600.0, e3 = -71.0 / 16695.0, e4 = 71.0 / 1920.0, e5 = -17253.0 / 339200.0,
      e6 = 22.0 / 525.0, e7 = -1.0 / 40.0;
  static const double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
      d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
      d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;
  const double beta = 0.04, expo1 = 0.2 - beta * 0.75, safe = 0.9;
  casadi_int sz_arg, sz_res, sz_iw, sz_w, a2, r2, i2, w2;
  long i, j = 0, code = DZ_OK, n_log = 0;
  double t = t0, h, t_end = t_out[n_out - 1], facold = 1e-4;
  int reject = 0;
  double t_event_right = 0.0, h_saved = 0.0, slide_start = 0.0;
  int to_event = 0, hopped = 0, exit_slide = 0, hop_mode = 0;
  long hop_event = -1;

  for (i = 0; i < 17; i++) stats[i] = 0.0;
  stats[5] = -1; stats[10] = INFINITY;
  DZ_RHS_WORK(&sz_arg, &sz_res, &sz_iw, &sz_w);
  if (n_ev > 0) {
    DZ_EVENTS_WORK(&a2, &r2, &i2, &w2);
    if (a2 > sz_arg) sz_arg = a2;
    if (r2 > sz_res) sz_res = r2;
    if (i2 > sz_iw) sz_iw = i2;
    if (w2 > sz_w) sz_w = w2;
    DZ_EVJAC_WORK(&a2, &r2, &i2, &w2);
    if (a2 > sz_arg) sz_arg = a2;
    if (r2 > sz_res) sz_res = r2;
    if (i2 > sz_iw) sz_iw = i2;
    if (w2 > sz_w) sz_w = w2;
  }
#ifdef DZ_MONITOR
  DZ_MONITOR_WORK(&a2, &r2, &i2, &w2);
  if (a2 > sz_arg) sz_arg = a2;
  if (r2 > sz_res) sz_res = r2;
  if (i2 > sz_iw) sz_iw = i2;
  if (w2 > sz_w) sz_w = w2;
#else
  n_mon = 0;
#endif
  long m = n_ev > 0 ? n_ev : 1;
  double* work = (double*)calloc((size_t)(21 * n + 7 * m + m * n + 2 * n_mon + sz_w + 8), sizeof(double));
  int* mode = (int*)calloc((size_t)m, sizeof(int));
  int* coupled = (int*)calloc((size_t)m, sizeof(int));
  long* count = (long*)calloc((size_t)m, sizeof(long));
  const casadi_real** arg = (const casadi_real**)calloc((size_t)(sz_arg + 3), sizeof(void*));
  casadi_real** res = (casadi_real**)calloc((size_t)(sz_res + 3), sizeof(void*));
  casadi_int* iw = (casadi_int*)calloc((size_t)(sz_iw + 1), sizeof(casadi_int));
  if (!work || !mode || !coupled || !count || !arg || !res || !iw) {
    free(work); free(mode); free(coupled); free(count); free(arg); free(res); free(iw);
    return DZ_NO_MEMORY;
  }
  double *y = work, *y1 = y + n, *k1 = y1 + n, *k2 = k1 + n, *k3 = k2 + n, *k4 = k3 + n, *k5 = k4 + n,
         *k6 = k5 + n, *k7 = k6 + n, *ys = k7 + n, *r1 = ys + n, *rc2 = r1 + n, *rc3 = rc2 + n, *rc4 = rc3 + n,
         *rc5 = rc4 + n, *xm = rc5 + n, *xp = xm + n, *fm = xp + n, *fp = fm + n,
         *x2 = fp + n, *f2 = x2 + n, *g = f2 + n, *gm = g + m, *window = gm + m, *guard = window + m,
         *jg = guard + m, *jt = jg + m,
         *gs = jt + m, *jx = gs + m, *mon = jx + m * n, *cw = mon + 2 * n_mon;
  dz_ctx ctx = {n, n_ev, p, arg, res, iw, cw, 0, 0, 0, -1, delta, xm, xp, fm, fp, x2, f2, jg, jx, jt, gs};

/* (after dz_slides at T on surface I, which left the two sides in xm, xp) */
#define DZ_ENTER_SLIDING(T, I) do {                                                              \
    long k_;                                                                                     \
    ctx.slide = (I); slide_start = (T); stats[12] += 1;                                          \
    dz_g(&ctx, (T), xm, gm); dz_g(&ctx, (T), xp, gs);                                            \
    for (k_ = 0; k_ < n_ev; k_++) coupled[k_] = dz_sign(gm[k_]) != dz_sign(gs[k_]);              \
    coupled[(I)] = 1;                                                                            \
  } while (0)

#define DZ_REFRESH_MODES(T, Y) do {                                                              \
    dz_g(&ctx, (T), (Y), g);                                                                     \
    for (i = 0; i < n_ev; i++) {                                                                 \
      int s_ = dz_sign(g[i]);                                                                    \
      if (s_ != mode[i] && !coupled[i]) {                                                        \
        if (n_log < log_size) { event_log[2 * n_log] = (T); event_log[2 * n_log + 1] = (double)i; } \
        n_log++;                                                                                 \
        stats[3] += 1;                                                                           \
        if (crossings) crossings[i] += 1;                                                        \
        if ((T) - window[i] > min_dwell) { window[i] = (T); count[i] = 1; }                      \
        else if (++count[i] > chatter_count) {                                                   \
          guard[i] = (T) + min_dwell; count[i] = 0; window[i] = -INFINITY; stats[7] += 1;        \
        }                                                                                        \
        if (sliding && ctx.slide < 0 && dz_slides(&ctx, (T), (Y), i)) DZ_ENTER_SLIDING((T), i);    \
      }                                                                                          \
      mode[i] = s_;                                                                              \
    }                                                                                            \
  } while (0)

  for (i = 0; i < n_mon; i++) {
    mon_out[4 * i] = INFINITY; mon_out[4 * i + 1] = NAN; mon_out[4 * i + 2] = NAN; mon_out[4 * i + 3] = NAN;
  }

/* the monitored pairs at (T, Y): the running minimum of each g_k - f_k */
#ifdef DZ_MONITOR
#define DZ_WATCH(T, Y) do {                                                                      \
    if (n_mon > 0) {                                                                             \
      double t_ = (T);                                                                           \
      ctx.arg[0] = &t_; ctx.arg[1] = (Y); ctx.arg[2] = p; ctx.res[0] = mon;                      \
      if (DZ_MONITOR(ctx.arg, ctx.res, ctx.iw, ctx.w, 0)) ctx.failed = 1;                        \
      for (i = 0; i < n_mon; i++) {                                                              \
        double gap_ = mon[n_mon + i] - mon[i];                                                   \
        if (!isfinite(gap_)) gap_ = -INFINITY;                                                   \
        if (gap_ < mon_out[4 * i] || isnan(mon_out[4 * i + 1])) {                                \
          mon_out[4 * i] = gap_; mon_out[4 * i + 1] = t_;                                        \
          mon_out[4 * i + 2] = mon[i]; mon_out[4 * i + 3] = mon[n_mon + i];                      \
        }                                                                                        \
      }                                                                                          \
    }                                                                                            \
  } while (0)
#else
#define DZ_WATCH(T, Y) do { } while (0)
#endif

  memcpy(y, x0, (size_t)n * sizeof(double));
  dz_clip(n_proj, proj_idx, proj_lo, proj_hi, y);
  for (i = 0; i < m; i++) { window[i] = -INFINITY; guard[i] = -INFINITY; }
  while (j < n_out && t_out[j] <= t) { memcpy(X_out + j * n, y, (size_t)n * sizeof(double)); j++; }
  dz_f(&ctx, t, y, k1);
  if (n_ev > 0) { dz_g(&ctx, t, y, g); for (i = 0; i < n_ev; i++) mode[i] = dz_sign(g[i]); }

  if (h_init > 0) {
    h = h_init;
  } else { /* Hairer's HINIT */
    double dnf = 0, dny = 0, der2 = 0, h0, h1, der12;
    for (i = 0; i < n; i++) {
      double sk = atol + rtol * fabs(y[i]);
      dnf += (k1[i] / sk) * (k1[i] / sk);
      dny += (y[i] / sk) * (y[i] / sk);
    }
    h0 = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : sqrt(dny / dnf) * 0.01;
    if (h0 > h_max) h0 = h_max;
    for (i = 0; i < n; i++) y1[i] = y[i] + h0 * k1[i];
    dz_f(&ctx, t + h0, y1, k2);
    for (i = 0; i < n; i++) {
      double sk = atol + rtol * fabs(y[i]);
      der2 += ((k2[i] - k1[i]) / sk) * ((k2[i] - k1[i]) / sk);
    }
    der2 = sqrt(der2) / h0;
    der12 = fmax(fabs(der2), sqrt(dnf));
    h1 = der12 <= 1e-15 ? fmax(1e-6, fabs(h0) * 1e-3) : pow(0.01 / der12, 0.2);
    h = fmin(100 * fabs(h0), h1);
  }
  if (!(h > 0) || !isfinite(h)) h = 1e-6;
  if (h > h_max) h = h_max;

  long steps = 0;
  while (t < t_end) {
    if (ctx.failed) { code = DZ_EVAL_FAILED; break; }
    if (steps >= max_steps) { code = DZ_TOO_MANY_STEPS; break; }
    double hmin = 16.0 * 2.220446049250313e-16 * fmax(fabs(t), 1.0);
    if (!to_event && t + 1.01 * h >= t_end) h = t_end - t;
    if (t + h > t_end) h = t_end - t;
    if (h < hmin) {
      code = DZ_STEP_TOO_SMALL;
      for (i = 0; i < n; i++) if (!isfinite(y1[i])) { stats[5] = (double)i; break; }
      break;
    }
    steps++;
    for (i = 0; i < n; i++) y1[i] = y[i] + h * a21 * k1[i];
    dz_f(&ctx, t + c2 * h, y1, k2);
    for (i = 0; i < n; i++) y1[i] = y[i] + h * (a31 * k1[i] + a32 * k2[i]);
    dz_f(&ctx, t + c3 * h, y1, k3);
    for (i = 0; i < n; i++) y1[i] = y[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
    dz_f(&ctx, t + c4 * h, y1, k4);
    for (i = 0; i < n; i++) y1[i] = y[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
    dz_f(&ctx, t + c5 * h, y1, k5);
    for (i = 0; i < n; i++)
      ys[i] = y[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
    double tph = t + h;
    dz_f(&ctx, tph, ys, k6);
    for (i = 0; i < n; i++)
      y1[i] = y[i] + h * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i] + a76 * k6[i]);
    dz_f(&ctx, tph, y1, k7);
    for (i = 0; i < n; i++)  /* rc5 holds the error until the dense output needs it */
      rc5[i] = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
    double err = dz_norm(n, rc5, y, y1, rtol, atol);
    if (!isfinite(err)) err = INFINITY;
    double fac11 = isfinite(err) ? pow(err, expo1) : 1e10;
    double fac = fac11 / pow(facold, beta);
    fac = fmax(0.1, fmin(5.0, fac / safe));
    double hnew = h / fac;
    if (!(err <= 1.0)) {
      h = h / fmin(5.0, fac11 / safe);
      if (!isfinite(h) || h <= 0) h = 0.1 * (tph - t);
      to_event = 0; exit_slide = 0; /* a retaken step cut short: located again when a step reaches it */
      stats[1] += 1;
      if (reject && sliding && locate && ctx.slide < 0 && n_ev > 0) {
        /* Rejected twice in a row: a surface the step's stages cross while its ends stay on one side
           (the solution pressed onto it from both sides) is slid on. */
        long k_, cand = -1;
        ctx.arg[0] = &t; ctx.arg[1] = y; ctx.arg[2] = p;
        ctx.res[0] = jg; ctx.res[1] = jx; ctx.res[2] = jt;
        if (DZ_EVJAC(ctx.arg, ctx.res, ctx.iw, ctx.w, 0)) ctx.failed = 1;
        ctx.event_calls++;
        double scale = 0.0;
        for (k_ = 0; k_ < n; k_++) scale = fmax(scale, fabs(y[k_]));
        scale = 10.0 * (atol + rtol * scale);
        for (i = 0; i < n_ev; i++) {
          /* near the surface: within ten times the step's error scale of it, along its normal */
          double norm2 = 0.0;
          for (k_ = 0; k_ < n; k_++) norm2 += jx[i + n_ev * k_] * jx[i + n_ev * k_];
          gm[i] = (!coupled[i] && !(t < guard[i]) && norm2 > 0 && fabs(jg[i]) <= scale * sqrt(norm2)) ? 1.0 : 0.0;
        }
        for (i = 0; i < n_ev && cand < 0; i++)
          if (gm[i] != 0.0 && dz_slides(&ctx, t, y, i)) cand = i;
        if (cand >= 0) {
          DZ_ENTER_SLIDING(t, cand);
          dz_f(&ctx, t, y, k1);
        }
      }
      reject = 1;
      continue;
    }
    /* accepted on error: the dense output */
    for (i = 0; i < n; i++) {
      double ydiff = y1[i] - y[i], bspl = h * k1[i] - ydiff;
      r1[i] = y[i]; rc2[i] = ydiff; rc3[i] = bspl; rc4[i] = ydiff - h * k7[i] - bspl;
      rc5[i] = h * (d1 * k1[i] + d3 * k3[i] + d4 * k4[i] + d5 * k5[i] + d6 * k6[i] + d7 * k7[i]);
    }
    if (ctx.slide >= 0 && !exit_slide && !dz_slides(&ctx, tph, y1, ctx.slide)) {
      /* the sliding ends inside the step: bisection for where, retake the step to there */
      double lo = 0.0, hi = 1.0;
      while ((hi - lo) * h > event_tol) {
        double mid = 0.5 * (lo + hi);
        if (!(mid > lo && mid < hi)) break;
        dz_dense(n, r1, rc2, rc3, rc4, rc5, mid, ys);
        if (dz_slides(&ctx, t + mid * h, ys, ctx.slide)) lo = mid; else hi = mid;
      }
      exit_slide = 1;
      if (lo * h > hmin) {
        to_event = 1; t_event_right = t + lo * h; h_saved = h; h = lo * h; stats[9] += 1;
        continue;
      }
      /* it ends at the start of the step */
      ctx.slide = -1; exit_slide = 0;
      for (i = 0; i < n_ev; i++) coupled[i] = 0;
      stats[13] += t - slide_start;
      DZ_REFRESH_MODES(t, y);
      dz_f(&ctx, t, y, k1);
      continue;
    }
    if (n_ev > 0 && locate && !exit_slide) {
      dz_g(&ctx, tph, y1, g);
      long first = dz_changed(n_ev, g, mode, guard, coupled, tph);
      if (first >= 0) {
        double lo = 0.0, hi = 1.0;
        while ((hi - lo) * h > event_tol) {
          double mid = 0.5 * (lo + hi);
          if (!(mid > lo && mid < hi)) break;
          dz_dense(n, r1, rc2, rc3, rc4, rc5, mid, ys);
          dz_g(&ctx, t + mid * h, ys, gm);
          if (dz_changed(n_ev, gm, mode, guard, coupled, t + mid * h) >= 0) hi = mid; else lo = mid;
        }
        double tl = t + lo * h, tr = t + hi * h;
        if (lo * h > hmin) { /* retake the step to tl, then hop across */
          to_event = 1;
          t_event_right = tr;
          h_saved = h;
          h = tl - t;
          stats[9] += 1;
          continue;
        }
        /* the crossing is at the start of the step: hop across it from t */
        for (i = 0; i < n; i++) y1[i] = y[i] + (tr - t) * k1[i];
        h_saved = h;
        tph = tr; h = tr - t;
        hopped = 1; to_event = 0; hop_event = first; hop_mode = mode[first];
        for (i = 0; i < n; i++) { r1[i] = y[i]; rc2[i] = y1[i] - y[i]; rc3[i] = rc4[i] = rc5[i] = 0.0; }
      }
    }
    /* accept [t, tph] */
    stats[0] += 1;
    if (h < stats[10]) stats[10] = h;
    if (h > stats[11]) stats[11] = h;
    while (j < n_out && t_out[j] <= tph) {
      double theta = (t_out[j] - t) / h;
      if (t_out[j] == tph) memcpy(X_out + j * n, y1, (size_t)n * sizeof(double));
      else dz_dense(n, r1, rc2, rc3, rc4, rc5, theta, X_out + j * n);
      dz_clip(n_proj, proj_idx, proj_lo, proj_hi, X_out + j * n);
      j++;
    }
    facold = fmax(err, 1e-4);
    int moved = dz_clip(n_proj, proj_idx, proj_lo, proj_hi, y1);
    memcpy(y, y1, (size_t)n * sizeof(double));
    t = tph;
    for (i = 0; i < n; i++) {
      if (!isfinite(y[i]) || fabs(y[i]) > limits[i]) { code = DZ_BAD_STATE; stats[5] = (double)i; break; }
    }
    if (code != DZ_OK) break;
    DZ_WATCH(t, y);
    if (hopped) { /* at tr: restart on the new side */
      hopped = 0;
      DZ_REFRESH_MODES(t, y);
      if (mode[hop_event] == hop_mode && !coupled[hop_event]) {
        /* The hop did not cross: the step's stages leave the surface while the field at the state keeps
         * it on its side (pressed onto the surface, or grazing it). Slide on it if both sides push onto
         * it; otherwise count the hop as a crossing for the chattering guard, which stops locating the
         * surface for min_dwell (the steps go across it under error control), rather than hopping
         * event_tol at a time without end (theorem 2 at the LuGre observer's |.| term near qdot = 0:
         * 300,000 hops of 2e-10 s). */
        stats[16] += 1;
        if (sliding && ctx.slide < 0 && dz_slides(&ctx, t, y, hop_event)) DZ_ENTER_SLIDING(t, hop_event);
        else if (t - window[hop_event] > min_dwell) { window[hop_event] = t; count[hop_event] = 1; }
        else if (++count[hop_event] > chatter_count) {
          guard[hop_event] = t + min_dwell; count[hop_event] = 0; window[hop_event] = -INFINITY; stats[7] += 1;
        }
      }
      dz_f(&ctx, t, y, k1);
      reject = 0;
      h = fmin(fmax(h_saved, 4.0 * event_tol), h_max);
      continue;
    }
    if (to_event && exit_slide) { /* the retaken step ended where the sliding ends */
      to_event = 0; exit_slide = 0;
      ctx.slide = -1;
      for (i = 0; i < n_ev; i++) coupled[i] = 0;
      stats[13] += t - slide_start;
      DZ_REFRESH_MODES(t, y);
      dz_f(&ctx, t, y, k1);
      reject = 0;
      h = fmin(fmax(h_saved, 4.0 * event_tol), h_max);
      continue;
    }
    if (to_event) { /* the retaken step ended at tl: hop across to tr */
      double dt_hop = t_event_right - t;
      if (moved) dz_f(&ctx, t, y, k7);
      for (i = 0; i < n; i++) y[i] += dt_hop * k7[i];
      dz_clip(n_proj, proj_idx, proj_lo, proj_hi, y);
      double t_hop = t_event_right;
      while (j < n_out && t_out[j] <= t_hop) { memcpy(X_out + j * n, y, (size_t)n * sizeof(double)); j++; }
      t = t_hop;
      to_event = 0;
      DZ_WATCH(t, y);
      DZ_REFRESH_MODES(t, y);
      dz_f(&ctx, t, y, k1);
      reject = 0;
      /* the step that found the event is a good guess for the next one */
      h = fmin(fmax(h_saved, 4.0 * event_tol), h_max);
      continue;
    }
    if (n_ev > 0) { /* modes of guarded, coupled (or unlocated) events follow the state */
      if (!locate) dz_g(&ctx, t, y, g);
      for (i = 0; i < n_ev; i++) {
        int s = dz_sign(g[i]);
        if (s != mode[i] && crossings) crossings[n_ev + i] += 1;
        mode[i] = s;
      }
    }
    if (moved) dz_f(&ctx, t, y, k1); else memcpy(k1, k7, (size_t)n * sizeof(double));
    if (reject) hnew = fmin(hnew, h);
    reject = 0;
    h = fmin(hnew, h_max);
  }
  if (ctx.slide >= 0) stats[13] += t - slide_start;
  stats[2] = (double)ctx.rhs_calls;
  stats[4] = t;
  stats[6] = (double)j;
  stats[8] = (double)ctx.event_calls;
  stats[14] = (double)n_log;
  stats[15] = (double)ctx.slide;
  if (code == DZ_OK && ctx.failed) code = DZ_EVAL_FAILED;
  free(work); free(mode); free(coupled); free(count); free(arg); free(res); free(iw);
  return code;
#undef DZ_REFRESH_MODES
#undef DZ_WATCH
}
