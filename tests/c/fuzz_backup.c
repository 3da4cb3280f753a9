/* The fuzz harness of the backup build (make ctest runs it with FUZZ_N / 100 inputs: one step
 * costs ~0.25 M instructions, ~100x the other builds): fuzz.c's input generator (fuzz_draw.h,
 * the same draws) and the shared checker fuzz_body.h,
 * which classifies each answer from the documented status rules. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "slipguard_backup_filter.h"

static int failed_shown = 0;

#define FUZZ_V_MIN SLIPGUARD_BACKUP_V_MIN
#define FUZZ_DELTA_ABS_MAX SLIPGUARD_BACKUP_DELTA_ABS_MAX
#include "fuzz_draw.h"


#define SG(name) slipguard_backup_##name
#define SG_REAL slipguard_backup_real
#define slipguard_backup_ERR_STATE_NONFINITE_V SLIPGUARD_BACKUP_ERR_STATE_NONFINITE
#define slipguard_backup_ERR_SPEED_LOW_V SLIPGUARD_BACKUP_ERR_SPEED_LOW
#define slipguard_backup_ERR_SIDESLIP_RANGE_V SLIPGUARD_BACKUP_ERR_SIDESLIP_RANGE
#define slipguard_backup_ERR_STATE_RANGE_V SLIPGUARD_BACKUP_ERR_STATE_RANGE
#define slipguard_backup_ERR_REQUEST_NONFINITE_V SLIPGUARD_BACKUP_ERR_REQUEST_NONFINITE
#define slipguard_backup_ERR_REQUEST_RANGE_V SLIPGUARD_BACKUP_ERR_REQUEST_RANGE
#define slipguard_backup_OK_V SLIPGUARD_BACKUP_OK
#define slipguard_backup_V_MIN_V SLIPGUARD_BACKUP_V_MIN
#define slipguard_backup_V_MAX_V SLIPGUARD_BACKUP_V_MAX
#define slipguard_backup_R_MAX_V SLIPGUARD_BACKUP_R_MAX
#define slipguard_backup_BETA_LIMIT_V SLIPGUARD_BACKUP_BETA_LIMIT
#define slipguard_backup_DELTA_ABS_MAX_V SLIPGUARD_BACKUP_DELTA_ABS_MAX
#define slipguard_backup_TAU_MIN_V SLIPGUARD_BACKUP_TAU_MIN
#define slipguard_backup_TAU_MAX_V SLIPGUARD_BACKUP_TAU_MAX
#define slipguard_backup_DELTA_RATE_MAX_V SLIPGUARD_BACKUP_DELTA_RATE_MAX
#define slipguard_backup_TAU_RATE_MAX_V SLIPGUARD_BACKUP_TAU_RATE_MAX
#include "fuzz_body.h"

int main(int argc, char **argv) {
  long n, i, failed = 0, counts[16] = {0};
  int k, s;
  if (argc != 3) {
    printf("usage: fuzz_backup N SEED\n");
    return 2;
  }
  n = atol(argv[1]);
  rng_state ^= (unsigned long long)atol(argv[2]) * 0x9E3779B97F4A7C15ULL;
  for (i = 0; i < n; ++i) {
    double x[5], u[2];
    for (k = 0; k < 5; ++k) x[k] = draw(k);
    for (k = 0; k < 2; ++k) u[k] = draw(5 + k);
    failed += slipguard_backup_fuzz_one(x, u, counts);
  }
  printf("statuses (backup build):");
  for (s = 0; s < 9; ++s) printf(" %s=%ld", slipguard_backup_status_name(s), counts[s]);
  printf("\nactive / clipped: %ld / %ld", counts[14], counts[15]);
  printf("\nfuzz: %ld inputs x backup build, %ld failed\n", n, failed);
  return failed != 0;
}
