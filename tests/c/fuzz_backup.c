/* The fuzz harness of the backup build (make ctest runs it with FUZZ_N / 100 inputs: one step
 * costs ~0.25 M instructions, ~100x the other builds): fuzz.c's input generator (the same
 * draws, copied: fuzz.c is one program with its own main) and the shared checker fuzz_body.h,
 * which classifies each answer from the documented status rules. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "slipguard_backup_filter.h"

static int failed_shown = 0;

/* xorshift64*: a small deterministic generator, so a failure is reproducible from its seed. */
static unsigned long long rng_state = 88172645463325252ULL;
static unsigned long long next_u64(void) {
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return rng_state * 2685821657736338717ULL;
}
static double uniform(double lo, double hi) {
  return lo + (hi - lo) * ((double)(next_u64() >> 11) / 9007199254740992.0);
}

/* One value for slot k (0..4 state, 5..6 request): mostly plausible, often special. */
static double draw(int k) {
  static const double typical_lo[7] = {-2.0, -1.4, 1.0, -0.75, -1000.0, -8.0, -3e4};
  static const double typical_hi[7] = {2.0, 1.4, 25.0, 0.75, 1500.0, 8.0, 3e4};
  static const double beyond[7] = {6.0, 3.0, 60.0, 1.5, 4000.0, 50.0, 1e6};
  unsigned long long pick = next_u64() % 100;
  double sign = (next_u64() & 1) ? 1.0 : -1.0;
  if (pick < 60) return uniform(typical_lo[k], typical_hi[k]);
  switch (pick % 14) {
    case 0: return (double)NAN;
    case 1: return sign * (double)INFINITY;
    case 2: return sign * 0.0;
    case 3: return sign * DBL_MIN / 4.0;        /* double subnormal */
    case 4: return sign * (double)FLT_MIN / 8.0; /* float subnormal */
    case 5: return sign * 1e300;
    case 6: return sign * (double)FLT_MAX;
    case 7: return sign * uniform(0.0, beyond[k]);
    case 8: return k == 2 ? SLIPGUARD_BACKUP_V_MIN : sign * uniform(0.0, typical_hi[k]);
    case 9: return k == 2 ? nextafter(SLIPGUARD_BACKUP_V_MIN, 0.0) : sign * uniform(0.0, beyond[k]);
    case 10: return k == 1 ? sign * 1.5707963267948966 : uniform(typical_lo[k], typical_hi[k]);
    case 11: return k == 1 ? sign * nextafter(1.5707963267948966, 0.0) : -0.0;
    case 12: return k == 3 ? sign * SLIPGUARD_BACKUP_DELTA_ABS_MAX : uniform(typical_lo[k], typical_hi[k]);
    default: return k == 4 ? sign * uniform(850.0, 870.0) : uniform(typical_lo[k], typical_hi[k]);
  }
}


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
