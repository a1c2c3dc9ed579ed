/* Hand-written RK4 of theorem 2 (paper 000) on the LuGre link: the reference the generated code is
 * timed against.
 *
 * Written by hand from derivations/jasim_t2.py and jasim_t1.py (closed_loop()), not generated.
 * The plant (LuGre friction, bristle states z_1, z_2), the observer Zhat and the law:
 *
 *   x_d = sin(2t/5),  s = lambda (q - x_d) + qdot - x_d',  A = s/eps,  s_eps = eps (A - sat(A))
 *   w = |qdot| / (10 - 5 exp(-10^4 qdot^2))                     (|qdot|/g(qdot), LuGre)
 *   alpha = (17/5) (lambda (qdot - x_d') - x_d''),   r = [|Zhat_1|, |340 Zhat_2 w - qdot|, |qdot|]
 *   v = -k_d s - (Phihat |alpha| + Psihat^T r) sat(A) - betahat sgn(s_eps)
 *   u = D(v) (m_r, b_r / m_l, b_l as in law S)
 *   qdot' = (5/17) (u - (sigma_2 + sigma_3) qdot - sigma_1 z_1) + 100 sigma_2 z_2 w
 *   z_i' = qdot - 340 z_i w
 *   Zhat_1' = -340 Zhat_1 w + qdot - s_eps/P_1,  Zhat_2' = -340 Zhat_2 w + qdot + 340 s_eps w / P_2
 *   Phihat' = eta |alpha| |s_eps|,  Psihat_i' = Gamma_i r_i |s_eps|,  betahat' = gamma_beta |s_eps|,
 *   each 0 once the estimate is at (or above) its upper bound.
 *
 * sat(A) = min(1, max(-1, A)); s_eps is written eps (A - sat(A)) so that it is exactly 0 inside the
 * boundary layer (sgn(0) = 0), as dzsym's translator does. After every step each estimate is
 * clipped to [lower, upper] (the projection), as dzsym's rk4_step does.
 *
 * States: q, qdot, z_1, z_2, Zhat_1, Zhat_2, Phihat, Psihat_1..3, betahat. Parameters, in
 * ClosedLoop.parameters order (checked by dzsym.benchmarks.reference against dzref_parameters()). */

#include <math.h>
#include <stddef.h>

#define NX 11

static const char PARAMETERS[] =
    "k_d eta epsilon lambda Gamma_1 Gamma_2 Gamma_3 P_1 P_2 gamma_beta Phi_min Psimin_1 Psimin_2 "
    "Psimin_3 Phi_max Psimax_1 Psimax_2 Psimax_3 beta_min beta_max sigma_1 sigma_2 sigma_3 b_r b_l m_r m_l";
const char *dzref_parameters(void) { return PARAMETERS; }
int dzref_n_states(void) { return NX; }
int dzref_n_parameters(void) { return 27; }

enum { K_D, ETA, EPS, LAMBDA, GAMMA_1, GAMMA_2, GAMMA_3, P_1, P_2, GAMMA_BETA, PHI_MIN, PSIMIN_1,
       PSIMIN_2, PSIMIN_3, PHI_MAX, PSIMAX_1, PSIMAX_2, PSIMAX_3, BETA_MIN, BETA_MAX, SIGMA_1,
       SIGMA_2, SIGMA_3, B_R, B_L, M_R, M_L };
enum { Q, QDOT, Z_1, Z_2, ZHAT_1, ZHAT_2, PHIHAT, PSIHAT_1, PSIHAT_2, PSIHAT_3, BETAHAT };

static inline double dead_zone(double v, const double *p) {
  if (v >= p[B_R]) return p[M_R] * (v - p[B_R]);
  if (v <= p[B_L]) return p[M_L] * (v - p[B_L]);
  return 0.0;
}

static inline double sat(double a) { return fmin(1.0, fmax(-1.0, a)); }
static inline double sgn(double a) { return (double)((a > 0.0) - (a < 0.0)); }

static inline void rhs(double t, const double *x, const double *p, double *xdot) {
  const double qdot = x[QDOT];
  const double wt = 0.4 * t, sin_wt = sin(wt), cos_wt = cos(wt);
  const double xd = sin_wt, xd_dot = 0.4 * cos_wt, xd_ddot = -0.16 * sin_wt;
  const double s = p[LAMBDA] * (x[Q] - xd) + qdot - xd_dot;
  const double a = s / p[EPS], sat_a = sat(a);
  const double s_eps = p[EPS] * (a - sat_a), abs_s_eps = fabs(s_eps);
  const double w = fabs(qdot) / (10.0 - 5.0 * exp(-10000.0 * qdot * qdot));
  const double alpha = fabs(3.4 * (p[LAMBDA] * (qdot - xd_dot) - xd_ddot));
  const double r1 = fabs(x[ZHAT_1]), r2 = fabs(340.0 * x[ZHAT_2] * w - qdot), r3 = fabs(qdot);
  const double robust = x[PHIHAT] * alpha + x[PSIHAT_1] * r1 + x[PSIHAT_2] * r2 + x[PSIHAT_3] * r3;
  const double v = -p[K_D] * s - robust * sat_a - x[BETAHAT] * sgn(s_eps);
  const double u = dead_zone(v, p);
  xdot[Q] = qdot;
  xdot[QDOT] = (5.0 / 17.0) * (u - (p[SIGMA_2] + p[SIGMA_3]) * qdot - p[SIGMA_1] * x[Z_1])
               + 100.0 * p[SIGMA_2] * x[Z_2] * w;
  xdot[Z_1] = qdot - 340.0 * x[Z_1] * w;
  xdot[Z_2] = qdot - 340.0 * x[Z_2] * w;
  xdot[ZHAT_1] = -340.0 * x[ZHAT_1] * w + qdot - s_eps / p[P_1];
  xdot[ZHAT_2] = -340.0 * x[ZHAT_2] * w + qdot + 340.0 * s_eps * w / p[P_2];
  xdot[PHIHAT] = x[PHIHAT] < p[PHI_MAX] ? p[ETA] * alpha * abs_s_eps : 0.0;
  xdot[PSIHAT_1] = x[PSIHAT_1] < p[PSIMAX_1] ? p[GAMMA_1] * r1 * abs_s_eps : 0.0;
  xdot[PSIHAT_2] = x[PSIHAT_2] < p[PSIMAX_2] ? p[GAMMA_2] * r2 * abs_s_eps : 0.0;
  xdot[PSIHAT_3] = x[PSIHAT_3] < p[PSIMAX_3] ? p[GAMMA_3] * r3 * abs_s_eps : 0.0;
  xdot[BETAHAT] = x[BETAHAT] < p[BETA_MAX] ? p[GAMMA_BETA] * abs_s_eps : 0.0;
}

static inline double clip(double value, double lower, double upper) {
  return fmin(upper, fmax(lower, value));
}

/* n_steps RK4 steps from (t0, x0), each followed by the projection clip; the state after every
 * decimation-th step goes to column j of X (NX x n_steps/decimation, column-major) unless X is
 * NULL. Returns the number of columns written. */
long dzref_run(double t0, const double *x0, const double *p, double dt, long n_steps, long decimation,
               double *x_final, double *X) {
  double x[NX], k1[NX], k2[NX], k3[NX], k4[NX], stage[NX];
  long column = 0;
  int i;
  for (i = 0; i < NX; ++i) x[i] = x0[i];
  for (long k = 0; k < n_steps; ++k) {
    const double t = t0 + (double)k * dt, half = 0.5 * dt;
    rhs(t, x, p, k1);
    for (i = 0; i < NX; ++i) stage[i] = x[i] + half * k1[i];
    rhs(t + half, stage, p, k2);
    for (i = 0; i < NX; ++i) stage[i] = x[i] + half * k2[i];
    rhs(t + half, stage, p, k3);
    for (i = 0; i < NX; ++i) stage[i] = x[i] + dt * k3[i];
    rhs(t + dt, stage, p, k4);
    for (i = 0; i < NX; ++i) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    x[PHIHAT] = clip(x[PHIHAT], p[PHI_MIN], p[PHI_MAX]);
    x[PSIHAT_1] = clip(x[PSIHAT_1], p[PSIMIN_1], p[PSIMAX_1]);
    x[PSIHAT_2] = clip(x[PSIHAT_2], p[PSIMIN_2], p[PSIMAX_2]);
    x[PSIHAT_3] = clip(x[PSIHAT_3], p[PSIMIN_3], p[PSIMAX_3]);
    x[BETAHAT] = clip(x[BETAHAT], p[BETA_MIN], p[BETA_MAX]);
    if (X != NULL && (k + 1) % decimation == 0) {
      for (i = 0; i < NX; ++i) X[column * NX + i] = x[i];
      ++column;
    }
  }
  for (i = 0; i < NX; ++i) x_final[i] = x[i];
  return X != NULL ? column : 0;
}
