/* The fuzz harnesses' shared input generator (tests/c/fuzz.c, fuzz_backup.c, fuzz_est.c, and
 * count_step.c through fuzz.c): a deterministic xorshift64* stream, so a failure is
 * reproducible from its seed, and draw(k), one value for slot k (0..4 state, 5..6 request).
 * Before including: FUZZ_RNG_INIT (optional) the stream's initial state; for draw(),
 * FUZZ_V_MIN and FUZZ_DELTA_ABS_MAX, the build's limits that its special values sit on; for
 * draw_mu() (a scheduled build's friction estimate, from a stream of its own), FUZZ_MU_LO and
 * FUZZ_MU_HI, the schedule's fitted frictions. */
#ifndef FUZZ_DRAW_H
#define FUZZ_DRAW_H

#include <float.h>
#include <math.h>

#ifndef FUZZ_RNG_INIT
#define FUZZ_RNG_INIT 88172645463325252ULL
#endif

/* xorshift64*: a small deterministic generator, so a failure is reproducible from its seed. */
static unsigned long long rng_state = FUZZ_RNG_INIT;
static unsigned long long next_u64(void) {
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return rng_state * 2685821657736338717ULL;
}
static double uniform(double lo, double hi) {
  return lo + (hi - lo) * ((double)(next_u64() >> 11) / 9007199254740992.0);
}

#ifdef FUZZ_V_MIN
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
    case 8: return k == 2 ? FUZZ_V_MIN : sign * uniform(0.0, typical_hi[k]);
    case 9: return k == 2 ? nextafter(FUZZ_V_MIN, 0.0) : sign * uniform(0.0, beyond[k]);
    case 10: return k == 1 ? sign * 1.5707963267948966 : uniform(typical_lo[k], typical_hi[k]);
    case 11: return k == 1 ? sign * nextafter(1.5707963267948966, 0.0) : -0.0;
    case 12: return k == 3 ? sign * FUZZ_DELTA_ABS_MAX : uniform(typical_lo[k], typical_hi[k]);
    default: return k == 4 ? sign * uniform(850.0, 870.0) : uniform(typical_lo[k], typical_hi[k]);
  }
}
#endif /* FUZZ_V_MIN */

#ifdef FUZZ_MU_LO
/* A friction estimate: mostly inside the schedule's range, often at or beyond it, or special.
 * From its own stream (seeded like the states'), so the states and requests drawn for a seed
 * are the same with and without a scheduled build (count_step's corpus relies on it). */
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
  if (pick < 60) return uniform_mu(FUZZ_MU_LO, FUZZ_MU_HI);
  switch (pick % 12) {
    case 0: return (double)NAN;
    case 1: return sign * (double)INFINITY;
    case 2: return sign * 0.0;
    case 3: return sign * DBL_MIN / 4.0;
    case 4: return sign * 1e300;
    case 5: return FUZZ_MU_LO;
    case 6: return FUZZ_MU_HI;
    case 7: return nextafter(FUZZ_MU_LO, 0.0);
    case 8: return nextafter(FUZZ_MU_HI, 2.0);
    case 9: return uniform_mu(-1.0, FUZZ_MU_LO);
    case 10: return uniform_mu(FUZZ_MU_HI, 5.0);
    default: return -(double)NAN;
  }
}
#endif /* FUZZ_MU_LO */

#endif /* FUZZ_DRAW_H */
