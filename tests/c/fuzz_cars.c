/* The fuzz harness of the published cars' look-ahead builds (vehicles/cars/: the fixed build
 * and the scheduled one at a random mu), as fuzz_backup.c does for the default vehicle file's:
 * the same input generator (fuzz_draw.h, its special values on this car's limits) and the same
 * checker (fuzz_body.h: the documented status rules and the blend law). One car per compile:
 * -DFUZZ_CAR_ESCORT for the Ford Escort (escort_), else the BMW 320i (bmw320i_).
 * Usage: fuzz_cars N SEED. Run under ASan+UBSan by make ctest (FUZZ_N / 10 inputs). */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef FUZZ_CAR_ESCORT
#include "escort_filter.h"
#include "escort_sched_filter.h"

static int failed_shown = 0;

#define CAR_NAME "escort_"
#define FUZZ_V_MIN ESCORT_V_MIN
#define FUZZ_DELTA_ABS_MAX ESCORT_DELTA_ABS_MAX
#define FUZZ_MU_LO ESCORT_SCHED_SCHED_MU_LO
#define FUZZ_MU_HI ESCORT_SCHED_SCHED_MU_HI
#include "fuzz_draw.h"

#define SG(name) escort_##name
#define SG_REAL escort_real
#define SG_BACKUP
#define escort_ERR_STATE_NONFINITE_V ESCORT_ERR_STATE_NONFINITE
#define escort_ERR_SPEED_LOW_V ESCORT_ERR_SPEED_LOW
#define escort_ERR_SIDESLIP_RANGE_V ESCORT_ERR_SIDESLIP_RANGE
#define escort_ERR_STATE_RANGE_V ESCORT_ERR_STATE_RANGE
#define escort_ERR_REQUEST_NONFINITE_V ESCORT_ERR_REQUEST_NONFINITE
#define escort_ERR_REQUEST_RANGE_V ESCORT_ERR_REQUEST_RANGE
#define escort_OK_V ESCORT_OK
#define escort_V_MIN_V ESCORT_V_MIN
#define escort_V_MAX_V ESCORT_V_MAX
#define escort_R_MAX_V ESCORT_R_MAX
#define escort_BETA_LIMIT_V ESCORT_BETA_LIMIT
#define escort_DELTA_ABS_MAX_V ESCORT_DELTA_ABS_MAX
#define escort_TAU_MIN_V ESCORT_TAU_MIN
#define escort_TAU_MAX_V ESCORT_TAU_MAX
#define escort_DELTA_RATE_MAX_V ESCORT_DELTA_RATE_MAX
#define escort_TAU_RATE_MAX_V ESCORT_TAU_RATE_MAX
#define escort_ACTIVE_RECOVERY_V ESCORT_ACTIVE_RECOVERY
#define escort_BLEND_START_V ESCORT_BLEND_START
#define escort_BLEND_END_V ESCORT_BLEND_END
#define escort_BLEND_WIDTH_V ESCORT_BLEND_WIDTH
#include "fuzz_body.h"
#undef SG
#undef SG_REAL
#undef SG_BACKUP

#define SG(name) escort_sched_##name
#define SG_REAL escort_sched_real
#define SG_SCHED
#define SG_BACKUP
#define escort_sched_ERR_STATE_NONFINITE_V ESCORT_SCHED_ERR_STATE_NONFINITE
#define escort_sched_ERR_SPEED_LOW_V ESCORT_SCHED_ERR_SPEED_LOW
#define escort_sched_ERR_SIDESLIP_RANGE_V ESCORT_SCHED_ERR_SIDESLIP_RANGE
#define escort_sched_ERR_STATE_RANGE_V ESCORT_SCHED_ERR_STATE_RANGE
#define escort_sched_ERR_REQUEST_NONFINITE_V ESCORT_SCHED_ERR_REQUEST_NONFINITE
#define escort_sched_ERR_REQUEST_RANGE_V ESCORT_SCHED_ERR_REQUEST_RANGE
#define escort_sched_ERR_SCHEDULE_RANGE_V ESCORT_SCHED_ERR_SCHEDULE_RANGE
#define escort_sched_OK_V ESCORT_SCHED_OK
#define escort_sched_V_MIN_V ESCORT_SCHED_V_MIN
#define escort_sched_V_MAX_V ESCORT_SCHED_V_MAX
#define escort_sched_R_MAX_V ESCORT_SCHED_R_MAX
#define escort_sched_BETA_LIMIT_V ESCORT_SCHED_BETA_LIMIT
#define escort_sched_DELTA_ABS_MAX_V ESCORT_SCHED_DELTA_ABS_MAX
#define escort_sched_TAU_MIN_V ESCORT_SCHED_TAU_MIN
#define escort_sched_TAU_MAX_V ESCORT_SCHED_TAU_MAX
#define escort_sched_DELTA_RATE_MAX_V ESCORT_SCHED_DELTA_RATE_MAX
#define escort_sched_TAU_RATE_MAX_V ESCORT_SCHED_TAU_RATE_MAX
#define escort_sched_SCHED_MU_LO_V ESCORT_SCHED_SCHED_MU_LO
#define escort_sched_SCHED_MU_HI_V ESCORT_SCHED_SCHED_MU_HI
#define escort_sched_SCHED_V_LO_V ESCORT_SCHED_SCHED_V_LO
#define escort_sched_SCHED_V_HI_V ESCORT_SCHED_SCHED_V_HI
#define escort_sched_ACTIVE_RECOVERY_V ESCORT_SCHED_ACTIVE_RECOVERY
#define escort_sched_BLEND_START_V ESCORT_SCHED_BLEND_START
#define escort_sched_BLEND_END_V ESCORT_SCHED_BLEND_END
#define escort_sched_BLEND_WIDTH_V ESCORT_SCHED_BLEND_WIDTH
#include "fuzz_body.h"
#undef SG
#undef SG_REAL
#undef SG_SCHED
#undef SG_BACKUP

#define CAR_FIXED_ONE escort_fuzz_one
#define CAR_SCHED_ONE escort_sched_fuzz_one
#define CAR_FIXED_STATUS escort_status_name
#define CAR_SCHED_STATUS escort_sched_status_name
#else
#include "bmw320i_filter.h"
#include "bmw320i_sched_filter.h"

static int failed_shown = 0;

#define CAR_NAME "bmw320i_"
#define FUZZ_V_MIN BMW320I_V_MIN
#define FUZZ_DELTA_ABS_MAX BMW320I_DELTA_ABS_MAX
#define FUZZ_MU_LO BMW320I_SCHED_SCHED_MU_LO
#define FUZZ_MU_HI BMW320I_SCHED_SCHED_MU_HI
#include "fuzz_draw.h"

#define SG(name) bmw320i_##name
#define SG_REAL bmw320i_real
#define SG_BACKUP
#define bmw320i_ERR_STATE_NONFINITE_V BMW320I_ERR_STATE_NONFINITE
#define bmw320i_ERR_SPEED_LOW_V BMW320I_ERR_SPEED_LOW
#define bmw320i_ERR_SIDESLIP_RANGE_V BMW320I_ERR_SIDESLIP_RANGE
#define bmw320i_ERR_STATE_RANGE_V BMW320I_ERR_STATE_RANGE
#define bmw320i_ERR_REQUEST_NONFINITE_V BMW320I_ERR_REQUEST_NONFINITE
#define bmw320i_ERR_REQUEST_RANGE_V BMW320I_ERR_REQUEST_RANGE
#define bmw320i_OK_V BMW320I_OK
#define bmw320i_V_MIN_V BMW320I_V_MIN
#define bmw320i_V_MAX_V BMW320I_V_MAX
#define bmw320i_R_MAX_V BMW320I_R_MAX
#define bmw320i_BETA_LIMIT_V BMW320I_BETA_LIMIT
#define bmw320i_DELTA_ABS_MAX_V BMW320I_DELTA_ABS_MAX
#define bmw320i_TAU_MIN_V BMW320I_TAU_MIN
#define bmw320i_TAU_MAX_V BMW320I_TAU_MAX
#define bmw320i_DELTA_RATE_MAX_V BMW320I_DELTA_RATE_MAX
#define bmw320i_TAU_RATE_MAX_V BMW320I_TAU_RATE_MAX
#define bmw320i_ACTIVE_RECOVERY_V BMW320I_ACTIVE_RECOVERY
#define bmw320i_BLEND_START_V BMW320I_BLEND_START
#define bmw320i_BLEND_END_V BMW320I_BLEND_END
#define bmw320i_BLEND_WIDTH_V BMW320I_BLEND_WIDTH
#include "fuzz_body.h"
#undef SG
#undef SG_REAL
#undef SG_BACKUP

#define SG(name) bmw320i_sched_##name
#define SG_REAL bmw320i_sched_real
#define SG_SCHED
#define SG_BACKUP
#define bmw320i_sched_ERR_STATE_NONFINITE_V BMW320I_SCHED_ERR_STATE_NONFINITE
#define bmw320i_sched_ERR_SPEED_LOW_V BMW320I_SCHED_ERR_SPEED_LOW
#define bmw320i_sched_ERR_SIDESLIP_RANGE_V BMW320I_SCHED_ERR_SIDESLIP_RANGE
#define bmw320i_sched_ERR_STATE_RANGE_V BMW320I_SCHED_ERR_STATE_RANGE
#define bmw320i_sched_ERR_REQUEST_NONFINITE_V BMW320I_SCHED_ERR_REQUEST_NONFINITE
#define bmw320i_sched_ERR_REQUEST_RANGE_V BMW320I_SCHED_ERR_REQUEST_RANGE
#define bmw320i_sched_ERR_SCHEDULE_RANGE_V BMW320I_SCHED_ERR_SCHEDULE_RANGE
#define bmw320i_sched_OK_V BMW320I_SCHED_OK
#define bmw320i_sched_V_MIN_V BMW320I_SCHED_V_MIN
#define bmw320i_sched_V_MAX_V BMW320I_SCHED_V_MAX
#define bmw320i_sched_R_MAX_V BMW320I_SCHED_R_MAX
#define bmw320i_sched_BETA_LIMIT_V BMW320I_SCHED_BETA_LIMIT
#define bmw320i_sched_DELTA_ABS_MAX_V BMW320I_SCHED_DELTA_ABS_MAX
#define bmw320i_sched_TAU_MIN_V BMW320I_SCHED_TAU_MIN
#define bmw320i_sched_TAU_MAX_V BMW320I_SCHED_TAU_MAX
#define bmw320i_sched_DELTA_RATE_MAX_V BMW320I_SCHED_DELTA_RATE_MAX
#define bmw320i_sched_TAU_RATE_MAX_V BMW320I_SCHED_TAU_RATE_MAX
#define bmw320i_sched_SCHED_MU_LO_V BMW320I_SCHED_SCHED_MU_LO
#define bmw320i_sched_SCHED_MU_HI_V BMW320I_SCHED_SCHED_MU_HI
#define bmw320i_sched_SCHED_V_LO_V BMW320I_SCHED_SCHED_V_LO
#define bmw320i_sched_SCHED_V_HI_V BMW320I_SCHED_SCHED_V_HI
#define bmw320i_sched_ACTIVE_RECOVERY_V BMW320I_SCHED_ACTIVE_RECOVERY
#define bmw320i_sched_BLEND_START_V BMW320I_SCHED_BLEND_START
#define bmw320i_sched_BLEND_END_V BMW320I_SCHED_BLEND_END
#define bmw320i_sched_BLEND_WIDTH_V BMW320I_SCHED_BLEND_WIDTH
#include "fuzz_body.h"
#undef SG
#undef SG_REAL
#undef SG_SCHED
#undef SG_BACKUP

#define CAR_FIXED_ONE bmw320i_fuzz_one
#define CAR_SCHED_ONE bmw320i_sched_fuzz_one
#define CAR_FIXED_STATUS bmw320i_status_name
#define CAR_SCHED_STATUS bmw320i_sched_status_name
#endif

int main(int argc, char **argv) {
  long n, i, failed = 0, counts_d[16] = {0}, counts_s[16] = {0};
  int k, s;
  if (argc != 3) {
    printf("usage: fuzz_cars N SEED\n");
    return 2;
  }
  n = atol(argv[1]);
  rng_state ^= (unsigned long long)atol(argv[2]) * 0x9E3779B97F4A7C15ULL;
  mu_rng_state ^= (unsigned long long)atol(argv[2]) * 0x9E3779B97F4A7C15ULL;
  for (i = 0; i < n; ++i) {
    double x[5], u[2];
    for (k = 0; k < 5; ++k) x[k] = draw(k);
    for (k = 0; k < 2; ++k) u[k] = draw(5 + k);
    failed += CAR_FIXED_ONE(x, u, counts_d);
    failed += CAR_SCHED_ONE(x, u, draw_mu(), counts_s);
  }
  printf("statuses (%s, fixed):    ", CAR_NAME);
  for (s = 0; s < 9; ++s) printf(" %s=%ld", CAR_FIXED_STATUS(s), counts_d[s]);
  printf("\nstatuses (%s, scheduled):", CAR_NAME);
  for (s = 0; s < 10; ++s) printf(" %s=%ld", CAR_SCHED_STATUS(s), counts_s[s]);
  printf("\nactive / recovery / clipped: fixed %ld / %ld / %ld, scheduled %ld / %ld / %ld",
         counts_d[14], counts_d[13], counts_d[15], counts_s[14], counts_s[13], counts_s[15]);
  printf("\nfuzz_cars: %ld inputs x 2 builds (%s, %ssched_), %ld failed\n", n, CAR_NAME,
         CAR_NAME, failed);
  return failed != 0;
}
