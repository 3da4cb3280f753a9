/* Fuzz the generated filters (double, float and scheduled builds) over every input class: states
 * over and beyond the physical range, NaN, +-Inf, signed zeros, subnormals, huge magnitudes, V at
 * and below the minimum speed, |beta| at pi/2; for the scheduled filter also the friction
 * estimate mu: inside, at and beyond the fitted range, NaN, +-Inf, huge, subnormal. Checks the
 * status (and the scheduled schedule_status) of every input against the documented rules, the
 * active/clipped flags against the output, and that every output is finite.
 * Usage: fuzz N SEED. Run under ASan+UBSan by the tests. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "slipguard_filter.h"
#include "slipguard_f32_filter.h"
#ifndef SG_FUZZ_CORPUS /* tests/c/count_step.c includes this file for draw() only and links */
#include "slipguard_sched_filter.h" /* no scheduled filter: the scheduled part is left out */
#endif

static int failed_shown = 0;

#define FUZZ_V_MIN SLIPGUARD_V_MIN
#define FUZZ_DELTA_ABS_MAX SLIPGUARD_DELTA_ABS_MAX
#include "fuzz_draw.h"

#ifndef SG_FUZZ_CORPUS
/* A friction estimate: mostly inside the schedule's range, often at or beyond it, or special.
 * From its own stream (seeded like the states'), so the states and requests drawn for a seed
 * are the same with and without the scheduled build (count_step's corpus relies on it). */
static unsigned long long mu_rng_state = 0x2545F4914F6CDD1DULL;
static double uniform_mu(double lo, double hi) {
  unsigned long long saved = rng_state;
  double v;
  rng_state = mu_rng_state;
  v = uniform(lo, hi);
  mu_rng_state = rng_state;
  rng_state = saved;
  return v;
}
static double draw_mu(void) {
  const double pick_u = uniform_mu(0.0, 100.0), sign = uniform_mu(0.0, 1.0) < 0.5 ? 1.0 : -1.0;
  const int pick = (int)pick_u;
  if (pick < 60) return uniform_mu(SLIPGUARD_SCHED_SCHED_MU_LO, SLIPGUARD_SCHED_SCHED_MU_HI);
  switch (pick % 12) {
    case 0: return (double)NAN;
    case 1: return sign * (double)INFINITY;
    case 2: return sign * 0.0;
    case 3: return sign * DBL_MIN / 4.0;
    case 4: return sign * 1e300;
    case 5: return SLIPGUARD_SCHED_SCHED_MU_LO;
    case 6: return SLIPGUARD_SCHED_SCHED_MU_HI;
    case 7: return nextafter(SLIPGUARD_SCHED_SCHED_MU_LO, 0.0);
    case 8: return nextafter(SLIPGUARD_SCHED_SCHED_MU_HI, 2.0);
    case 9: return uniform_mu(-1.0, SLIPGUARD_SCHED_SCHED_MU_LO);
    case 10: return uniform_mu(SLIPGUARD_SCHED_SCHED_MU_HI, 5.0);
    default: return -(double)NAN;
  }
}
#endif

#define SG(name) slipguard_##name
#define SG_REAL slipguard_real
#define slipguard_ERR_STATE_NONFINITE_V SLIPGUARD_ERR_STATE_NONFINITE
#define slipguard_ERR_SPEED_LOW_V SLIPGUARD_ERR_SPEED_LOW
#define slipguard_ERR_SIDESLIP_RANGE_V SLIPGUARD_ERR_SIDESLIP_RANGE
#define slipguard_ERR_STATE_RANGE_V SLIPGUARD_ERR_STATE_RANGE
#define slipguard_ERR_REQUEST_NONFINITE_V SLIPGUARD_ERR_REQUEST_NONFINITE
#define slipguard_ERR_REQUEST_RANGE_V SLIPGUARD_ERR_REQUEST_RANGE
#define slipguard_OK_V SLIPGUARD_OK
#define slipguard_V_MIN_V SLIPGUARD_V_MIN
#define slipguard_V_MAX_V SLIPGUARD_V_MAX
#define slipguard_R_MAX_V SLIPGUARD_R_MAX
#define slipguard_BETA_LIMIT_V SLIPGUARD_BETA_LIMIT
#define slipguard_DELTA_ABS_MAX_V SLIPGUARD_DELTA_ABS_MAX
#define slipguard_TAU_MIN_V SLIPGUARD_TAU_MIN
#define slipguard_TAU_MAX_V SLIPGUARD_TAU_MAX
#define slipguard_DELTA_RATE_MAX_V SLIPGUARD_DELTA_RATE_MAX
#define slipguard_TAU_RATE_MAX_V SLIPGUARD_TAU_RATE_MAX
#include "fuzz_body.h"
#undef SG
#undef SG_REAL

#define SG(name) slipguard_f32_##name
#define SG_REAL slipguard_f32_real
#define slipguard_f32_ERR_STATE_NONFINITE_V SLIPGUARD_F32_ERR_STATE_NONFINITE
#define slipguard_f32_ERR_SPEED_LOW_V SLIPGUARD_F32_ERR_SPEED_LOW
#define slipguard_f32_ERR_SIDESLIP_RANGE_V SLIPGUARD_F32_ERR_SIDESLIP_RANGE
#define slipguard_f32_ERR_STATE_RANGE_V SLIPGUARD_F32_ERR_STATE_RANGE
#define slipguard_f32_ERR_REQUEST_NONFINITE_V SLIPGUARD_F32_ERR_REQUEST_NONFINITE
#define slipguard_f32_ERR_REQUEST_RANGE_V SLIPGUARD_F32_ERR_REQUEST_RANGE
#define slipguard_f32_OK_V SLIPGUARD_F32_OK
#define slipguard_f32_V_MIN_V SLIPGUARD_F32_V_MIN
#define slipguard_f32_V_MAX_V SLIPGUARD_F32_V_MAX
#define slipguard_f32_R_MAX_V SLIPGUARD_F32_R_MAX
#define slipguard_f32_BETA_LIMIT_V SLIPGUARD_F32_BETA_LIMIT
#define slipguard_f32_DELTA_ABS_MAX_V SLIPGUARD_F32_DELTA_ABS_MAX
#define slipguard_f32_TAU_MIN_V SLIPGUARD_F32_TAU_MIN
#define slipguard_f32_TAU_MAX_V SLIPGUARD_F32_TAU_MAX
#define slipguard_f32_DELTA_RATE_MAX_V SLIPGUARD_F32_DELTA_RATE_MAX
#define slipguard_f32_TAU_RATE_MAX_V SLIPGUARD_F32_TAU_RATE_MAX
#include "fuzz_body.h"
#undef SG
#undef SG_REAL

#ifndef SG_FUZZ_CORPUS
#define SG(name) slipguard_sched_##name
#define SG_REAL slipguard_sched_real
#define SG_SCHED
#define slipguard_sched_ERR_STATE_NONFINITE_V SLIPGUARD_SCHED_ERR_STATE_NONFINITE
#define slipguard_sched_ERR_SPEED_LOW_V SLIPGUARD_SCHED_ERR_SPEED_LOW
#define slipguard_sched_ERR_SIDESLIP_RANGE_V SLIPGUARD_SCHED_ERR_SIDESLIP_RANGE
#define slipguard_sched_ERR_STATE_RANGE_V SLIPGUARD_SCHED_ERR_STATE_RANGE
#define slipguard_sched_ERR_REQUEST_NONFINITE_V SLIPGUARD_SCHED_ERR_REQUEST_NONFINITE
#define slipguard_sched_ERR_REQUEST_RANGE_V SLIPGUARD_SCHED_ERR_REQUEST_RANGE
#define slipguard_sched_ERR_SCHEDULE_RANGE_V SLIPGUARD_SCHED_ERR_SCHEDULE_RANGE
#define slipguard_sched_OK_V SLIPGUARD_SCHED_OK
#define slipguard_sched_V_MIN_V SLIPGUARD_SCHED_V_MIN
#define slipguard_sched_V_MAX_V SLIPGUARD_SCHED_V_MAX
#define slipguard_sched_R_MAX_V SLIPGUARD_SCHED_R_MAX
#define slipguard_sched_BETA_LIMIT_V SLIPGUARD_SCHED_BETA_LIMIT
#define slipguard_sched_DELTA_ABS_MAX_V SLIPGUARD_SCHED_DELTA_ABS_MAX
#define slipguard_sched_TAU_MIN_V SLIPGUARD_SCHED_TAU_MIN
#define slipguard_sched_TAU_MAX_V SLIPGUARD_SCHED_TAU_MAX
#define slipguard_sched_DELTA_RATE_MAX_V SLIPGUARD_SCHED_DELTA_RATE_MAX
#define slipguard_sched_TAU_RATE_MAX_V SLIPGUARD_SCHED_TAU_RATE_MAX
#define slipguard_sched_SCHED_MU_LO_V SLIPGUARD_SCHED_SCHED_MU_LO
#define slipguard_sched_SCHED_MU_HI_V SLIPGUARD_SCHED_SCHED_MU_HI
#define slipguard_sched_SCHED_V_LO_V SLIPGUARD_SCHED_SCHED_V_LO
#define slipguard_sched_SCHED_V_HI_V SLIPGUARD_SCHED_SCHED_V_HI
#include "fuzz_body.h"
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
    failed += slipguard_fuzz_one(x, u, counts_d);
    failed += slipguard_f32_fuzz_one(x, u, counts_f);
#ifndef SG_FUZZ_CORPUS
    failed += slipguard_sched_fuzz_one(x, u, draw_mu(), counts_s);
#endif
  }
  printf("statuses (double build):");
  for (s = 0; s < 9; ++s) printf(" %s=%ld", slipguard_status_name(s), counts_d[s]);
  printf("\nstatuses (float build): ");
  for (s = 0; s < 9; ++s) printf(" %s=%ld", slipguard_f32_status_name(s), counts_f[s]);
#ifndef SG_FUZZ_CORPUS
  printf("\nstatuses (scheduled):   ");
  for (s = 0; s < 10; ++s) printf(" %s=%ld", slipguard_sched_status_name(s), counts_s[s]);
#endif
  printf("\nactive / clipped: double %ld / %ld, float %ld / %ld, scheduled %ld / %ld", counts_d[14],
         counts_d[15], counts_f[14], counts_f[15], counts_s[14], counts_s[15]);
  printf("\nfuzz: %ld inputs x 3 builds, %ld failed\n", n, failed);
  return failed != 0;
}
