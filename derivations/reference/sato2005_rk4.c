/* Hand-written RK4 of law S on paper 001's plant: the reference the generated code is timed against.
 *
 * Written by hand from derivations/sato2005.py (closed_loop()), not generated. The closed loop:
 *
 *   x_d = 2.5 sin t,   s = lambda (x_1 - x_d) + x_2 - x_d',   u_fd = x_d'' - lambda (x_2 - x_d')
 *   Y = [(e^{-x_1} - 1)/(1 + e^{-x_1}),  (2 x_1 + x_2^2) sin x_2,  x_1 sin(3t)/2]
 *   v = -k_d s + phihat u_fd + Y^T thetahat - s/(2 delta)                      (paper 001 eq. 14)
 *   u = D(v) = m_r (v - b_r) if v >= b_r;  m_l (v - b_l) if v <= b_l;  0 otherwise
 *   x_1' = x_2,   x_2' = -a^T Y + b u
 *   thetahat' = -gamma Y s,   phihat' = -eta u_fd s                          (paper 001 eqs. 15-16)
 *
 * States: x_1, x_2, thetahat_1..3, phihat. Parameters, in ClosedLoop.parameters order (checked by
 * dzsym.benchmarks.reference against dzref_parameters()):
 *   k_d gamma eta delta lambda a_1 a_2 a_3 b b_r b_l m_r m_l
 * Classical RK4, step k at t0 + k dt; no projection (law S has none). */

#include <math.h>
#include <stddef.h>

#define NX 6

static const char PARAMETERS[] = "k_d gamma eta delta lambda a_1 a_2 a_3 b b_r b_l m_r m_l";
const char *dzref_parameters(void) { return PARAMETERS; }
int dzref_n_states(void) { return NX; }
int dzref_n_parameters(void) { return 13; }

static inline double dead_zone(double v, double b_r, double b_l, double m_r, double m_l) {
  if (v >= b_r) return m_r * (v - b_r);
  if (v <= b_l) return m_l * (v - b_l);
  return 0.0;
}

static inline void rhs(double t, const double *x, const double *p, double *xdot) {
  const double k_d = p[0], gamma = p[1], eta = p[2], delta = p[3], lambda = p[4];
  const double a_1 = p[5], a_2 = p[6], a_3 = p[7], b = p[8];
  const double sin_t = sin(t), cos_t = cos(t);
  const double xd = 2.5 * sin_t, xd_dot = 2.5 * cos_t, xd_ddot = -2.5 * sin_t;
  const double s = lambda * (x[0] - xd) + x[1] - xd_dot;
  const double u_fd = xd_ddot - lambda * (x[1] - xd_dot);
  const double e = exp(-x[0]);
  const double y1 = (e - 1.0) / (1.0 + e);
  const double y2 = (2.0 * x[0] + x[1] * x[1]) * sin(x[1]);
  const double y3 = 0.5 * x[0] * sin(3.0 * t);
  const double v = -k_d * s + x[5] * u_fd + x[2] * y1 + x[3] * y2 + x[4] * y3 - s / (2.0 * delta);
  const double u = dead_zone(v, p[9], p[10], p[11], p[12]);
  xdot[0] = x[1];
  xdot[1] = -a_1 * y1 - a_2 * y2 - a_3 * y3 + b * u;
  xdot[2] = -gamma * y1 * s;
  xdot[3] = -gamma * y2 * s;
  xdot[4] = -gamma * y3 * s;
  xdot[5] = -eta * u_fd * s;
}

/* n_steps RK4 steps from (t0, x0); the state after every decimation-th step goes to column j of X
 * (NX x n_steps/decimation, column-major) unless X is NULL. Returns the number of columns. */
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
    if (X != NULL && (k + 1) % decimation == 0) {
      for (i = 0; i < NX; ++i) X[column * NX + i] = x[i];
      ++column;
    }
  }
  for (i = 0; i < NX; ++i) x_final[i] = x[i];
  return X != NULL ? column : 0;
}
