/* Fuzz the one-step ECBF filter's builds (vehicles/marty-bounded.toml: slipguard_bounded_,
 * its float twin slipguard_bounded_f32_ and the scheduled slipguard_bounded_sched_; the default
 * vehicle file's look-ahead builds, ~100x costlier a step, are tests/c/fuzz_backup.c's) over every
 * input class: states over and beyond the physical range, NaN, +-Inf, signed zeros,
 * subnormals, huge magnitudes, V at and below the minimum speed, |beta| at pi/2; for the
 * scheduled filter also the friction estimate mu: inside, at and beyond the fitted range, NaN,
 * +-Inf, huge, subnormal. Checks the status (and the scheduled schedule_status) of every input
 * against the documented rules, the active/clipped flags against the output, and that every
 * output is finite. Usage: fuzz N SEED. Run under ASan+UBSan by the tests. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "slipguard_bounded_filter.h"
#include "slipguard_bounded_f32_filter.h"
#ifndef SG_FUZZ_CORPUS /* tests/c/count_step.c includes this file for draw() only and links */
#include "slipguard_bounded_sched_filter.h" /* no scheduled filter: the scheduled part is left out */
#endif

static int failed_shown = 0;

#define FUZZ_V_MIN SLIPGUARD_BOUNDED_V_MIN
#define FUZZ_DELTA_ABS_MAX SLIPGUARD_BOUNDED_DELTA_ABS_MAX
#ifndef SG_FUZZ_CORPUS
#define FUZZ_MU_LO SLIPGUARD_BOUNDED_SCHED_SCHED_MU_LO
#define FUZZ_MU_HI SLIPGUARD_BOUNDED_SCHED_SCHED_MU_HI
#endif
#include "fuzz_draw.h"

#define SG(name) slipguard_bounded_##name
#define SG_REAL slipguard_bounded_real
#define slipguard_bounded_ERR_STATE_NONFINITE_V SLIPGUARD_BOUNDED_ERR_STATE_NONFINITE
#define slipguard_bounded_ERR_SPEED_LOW_V SLIPGUARD_BOUNDED_ERR_SPEED_LOW
#define slipguard_bounded_ERR_SIDESLIP_RANGE_V SLIPGUARD_BOUNDED_ERR_SIDESLIP_RANGE
#define slipguard_bounded_ERR_STATE_RANGE_V SLIPGUARD_BOUNDED_ERR_STATE_RANGE
#define slipguard_bounded_ERR_REQUEST_NONFINITE_V SLIPGUARD_BOUNDED_ERR_REQUEST_NONFINITE
#define slipguard_bounded_ERR_REQUEST_RANGE_V SLIPGUARD_BOUNDED_ERR_REQUEST_RANGE
#define slipguard_bounded_OK_V SLIPGUARD_BOUNDED_OK
#define slipguard_bounded_V_MIN_V SLIPGUARD_BOUNDED_V_MIN
#define slipguard_bounded_V_MAX_V SLIPGUARD_BOUNDED_V_MAX
#define slipguard_bounded_R_MAX_V SLIPGUARD_BOUNDED_R_MAX
#define slipguard_bounded_BETA_LIMIT_V SLIPGUARD_BOUNDED_BETA_LIMIT
#define slipguard_bounded_DELTA_ABS_MAX_V SLIPGUARD_BOUNDED_DELTA_ABS_MAX
#define slipguard_bounded_TAU_MIN_V SLIPGUARD_BOUNDED_TAU_MIN
#define slipguard_bounded_TAU_MAX_V SLIPGUARD_BOUNDED_TAU_MAX
#define slipguard_bounded_DELTA_RATE_MAX_V SLIPGUARD_BOUNDED_DELTA_RATE_MAX
#define slipguard_bounded_TAU_RATE_MAX_V SLIPGUARD_BOUNDED_TAU_RATE_MAX
#include "fuzz_body.h"
#undef SG
#undef SG_REAL

#define SG(name) slipguard_bounded_f32_##name
#define SG_REAL slipguard_bounded_f32_real
#define slipguard_bounded_f32_ERR_STATE_NONFINITE_V SLIPGUARD_BOUNDED_F32_ERR_STATE_NONFINITE
#define slipguard_bounded_f32_ERR_SPEED_LOW_V SLIPGUARD_BOUNDED_F32_ERR_SPEED_LOW
#define slipguard_bounded_f32_ERR_SIDESLIP_RANGE_V SLIPGUARD_BOUNDED_F32_ERR_SIDESLIP_RANGE
#define slipguard_bounded_f32_ERR_STATE_RANGE_V SLIPGUARD_BOUNDED_F32_ERR_STATE_RANGE
#define slipguard_bounded_f32_ERR_REQUEST_NONFINITE_V SLIPGUARD_BOUNDED_F32_ERR_REQUEST_NONFINITE
#define slipguard_bounded_f32_ERR_REQUEST_RANGE_V SLIPGUARD_BOUNDED_F32_ERR_REQUEST_RANGE
#define slipguard_bounded_f32_OK_V SLIPGUARD_BOUNDED_F32_OK
#define slipguard_bounded_f32_V_MIN_V SLIPGUARD_BOUNDED_F32_V_MIN
#define slipguard_bounded_f32_V_MAX_V SLIPGUARD_BOUNDED_F32_V_MAX
#define slipguard_bounded_f32_R_MAX_V SLIPGUARD_BOUNDED_F32_R_MAX
#define slipguard_bounded_f32_BETA_LIMIT_V SLIPGUARD_BOUNDED_F32_BETA_LIMIT
#define slipguard_bounded_f32_DELTA_ABS_MAX_V SLIPGUARD_BOUNDED_F32_DELTA_ABS_MAX
#define slipguard_bounded_f32_TAU_MIN_V SLIPGUARD_BOUNDED_F32_TAU_MIN
#define slipguard_bounded_f32_TAU_MAX_V SLIPGUARD_BOUNDED_F32_TAU_MAX
#define slipguard_bounded_f32_DELTA_RATE_MAX_V SLIPGUARD_BOUNDED_F32_DELTA_RATE_MAX
#define slipguard_bounded_f32_TAU_RATE_MAX_V SLIPGUARD_BOUNDED_F32_TAU_RATE_MAX
#include "fuzz_body.h"
#undef SG
#undef SG_REAL

#ifndef SG_FUZZ_CORPUS
#define SG(name) slipguard_bounded_sched_##name
#define SG_REAL slipguard_bounded_sched_real
#define SG_SCHED
#define slipguard_bounded_sched_ERR_STATE_NONFINITE_V SLIPGUARD_BOUNDED_SCHED_ERR_STATE_NONFINITE
#define slipguard_bounded_sched_ERR_SPEED_LOW_V SLIPGUARD_BOUNDED_SCHED_ERR_SPEED_LOW
#define slipguard_bounded_sched_ERR_SIDESLIP_RANGE_V SLIPGUARD_BOUNDED_SCHED_ERR_SIDESLIP_RANGE
#define slipguard_bounded_sched_ERR_STATE_RANGE_V SLIPGUARD_BOUNDED_SCHED_ERR_STATE_RANGE
#define slipguard_bounded_sched_ERR_REQUEST_NONFINITE_V SLIPGUARD_BOUNDED_SCHED_ERR_REQUEST_NONFINITE
#define slipguard_bounded_sched_ERR_REQUEST_RANGE_V SLIPGUARD_BOUNDED_SCHED_ERR_REQUEST_RANGE
#define slipguard_bounded_sched_ERR_SCHEDULE_RANGE_V SLIPGUARD_BOUNDED_SCHED_ERR_SCHEDULE_RANGE
#define slipguard_bounded_sched_OK_V SLIPGUARD_BOUNDED_SCHED_OK
#define slipguard_bounded_sched_V_MIN_V SLIPGUARD_BOUNDED_SCHED_V_MIN
#define slipguard_bounded_sched_V_MAX_V SLIPGUARD_BOUNDED_SCHED_V_MAX
#define slipguard_bounded_sched_R_MAX_V SLIPGUARD_BOUNDED_SCHED_R_MAX
#define slipguard_bounded_sched_BETA_LIMIT_V SLIPGUARD_BOUNDED_SCHED_BETA_LIMIT
#define slipguard_bounded_sched_DELTA_ABS_MAX_V SLIPGUARD_BOUNDED_SCHED_DELTA_ABS_MAX
#define slipguard_bounded_sched_TAU_MIN_V SLIPGUARD_BOUNDED_SCHED_TAU_MIN
#define slipguard_bounded_sched_TAU_MAX_V SLIPGUARD_BOUNDED_SCHED_TAU_MAX
#define slipguard_bounded_sched_DELTA_RATE_MAX_V SLIPGUARD_BOUNDED_SCHED_DELTA_RATE_MAX
#define slipguard_bounded_sched_TAU_RATE_MAX_V SLIPGUARD_BOUNDED_SCHED_TAU_RATE_MAX
#define slipguard_bounded_sched_SCHED_MU_LO_V SLIPGUARD_BOUNDED_SCHED_SCHED_MU_LO
#define slipguard_bounded_sched_SCHED_MU_HI_V SLIPGUARD_BOUNDED_SCHED_SCHED_MU_HI
#define slipguard_bounded_sched_SCHED_V_LO_V SLIPGUARD_BOUNDED_SCHED_SCHED_V_LO
#define slipguard_bounded_sched_SCHED_V_HI_V SLIPGUARD_BOUNDED_SCHED_SCHED_V_HI
#include "fuzz_body.h"
#undef SG
#undef SG_REAL
#undef SG_SCHED
#endif

int main(int argc, char **argv) {
  long n, i, failed = 0, counts_d[16] = {0}, counts_f[16] = {0}, counts_s[16] = {0};
  int k, s;
  if (argc != 3) {
    printf("usage: fuzz N SEED\n");
    return 2;
  }
  n = atol(argv[1]);
  rng_state ^= (unsigned long long)atol(argv[2]) * 0x9E3779B97F4A7C15ULL;
#ifndef SG_FUZZ_CORPUS
  mu_rng_state ^= (unsigned long long)atol(argv[2]) * 0x9E3779B97F4A7C15ULL;
#endif
  for (i = 0; i < n; ++i) {
    double x[5], u[2];
    for (k = 0; k < 5; ++k) x[k] = draw(k);
    for (k = 0; k < 2; ++k) u[k] = draw(5 + k);
    failed += slipguard_bounded_fuzz_one(x, u, counts_d);
    failed += slipguard_bounded_f32_fuzz_one(x, u, counts_f);
#ifndef SG_FUZZ_CORPUS
    failed += slipguard_bounded_sched_fuzz_one(x, u, draw_mu(), counts_s);
#endif
  }
  printf("statuses (double build):");
  for (s = 0; s < 9; ++s) printf(" %s=%ld", slipguard_bounded_status_name(s), counts_d[s]);
  printf("\nstatuses (float build): ");
  for (s = 0; s < 9; ++s) printf(" %s=%ld", slipguard_bounded_f32_status_name(s), counts_f[s]);
#ifndef SG_FUZZ_CORPUS
  printf("\nstatuses (scheduled):   ");
  for (s = 0; s < 10; ++s) printf(" %s=%ld", slipguard_bounded_sched_status_name(s), counts_s[s]);
#endif
  printf("\nactive / clipped: double %ld / %ld, float %ld / %ld, scheduled %ld / %ld", counts_d[14],
         counts_d[15], counts_f[14], counts_f[15], counts_s[14], counts_s[15]);
  printf("\nfuzz: %ld inputs x 3 builds (slipguard_bounded_, _f32_, _sched_), %ld failed\n", n,
         failed);
  return failed != 0;
}
