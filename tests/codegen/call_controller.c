/* Links a generated controller and prints v for (t, x, p) read from stdin, one number after another.
 * Build: cc -DDZ_HEADER='"wang2004.h"' -DDZ_F=wang2004_controller -I generated/wang2004 \
 *        call_controller.c generated/wang2004/wang2004.c -lm */
#include <stdio.h>
#include DZ_HEADER

#define CAT(a, b) a##b
#define XCAT(a, b) CAT(a, b)
#define F_SPARSITY_IN XCAT(DZ_F, _sparsity_in)
#define F_SZ_IW XCAT(DZ_F, _SZ_IW)
#define F_SZ_W XCAT(DZ_F, _SZ_W)

int main(void) {
  static casadi_real inputs[3][256];
  const casadi_real* arg[3];
  casadi_real v;
  casadi_real* res[1];
  static casadi_int iw[F_SZ_IW + 1];
  static casadi_real w[F_SZ_W + 1];
  for (int i = 0; i < 3; ++i) {
    const casadi_int* sparsity = F_SPARSITY_IN(i);
    casadi_int n = sparsity[0] * sparsity[1];
    if (n > 256) return 2;
    for (casadi_int k = 0; k < n; ++k) {
      if (scanf("%lf", &inputs[i][k]) != 1) return 3;
    }
    arg[i] = inputs[i];
  }
  res[0] = &v;
  if (DZ_F(arg, res, iw, w, 0)) return 4;
  printf("%.17g\n", v);
  return 0;
}
