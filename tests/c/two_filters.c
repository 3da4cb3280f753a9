/* Two filters generated from two vehicle files (prefixes slipguard_ and slipguard_paper_).
 * Built three ways: -DWITH_DEFAULT, -DWITH_PAPER, and both; the printed answers (hex floats)
 * must be the same whether a filter is linked alone or beside the other. */
#include <stdio.h>

#ifdef WITH_DEFAULT
#include "slipguard_filter.h"
#endif
#ifdef WITH_PAPER
#include "slipguard_paper_filter.h"
#endif

int main(void) {
  int i;
  for (i = 0; i < 200; ++i) {
    const double s = (double)i / 200.0;
    const double x[5] = {1.6 * s - 0.8, 0.9 - 1.8 * s, 4.0 + 8.0 * s, 0.7 - 1.4 * s, 850.0 * s};
    const double u[2] = {3.0 - 6.0 * s, 2e4 * s - 1e4};
    double out[2];
#ifdef WITH_DEFAULT
    slipguard_info a;
    int sa = slipguard_filter_step(x, u, out, &a);
    printf("default %d %a %a %a %d\n", sa, out[0], out[1], a.slack, a.active);
#endif
#ifdef WITH_PAPER
    slipguard_paper_info b;
    int sb = slipguard_paper_filter_step(x, u, out, &b);
    printf("paper %d %a %a %a %d\n", sb, out[0], out[1], b.slack, b.active);
#endif
  }
  return 0;
}
