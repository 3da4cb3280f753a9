/* Fuzz the friction estimator (double and float builds) and the friction-aware filter of one
 * family over random sequences: the default vehicle file's (slipguard_est_, slipguard_f32_est_,
 * slipguard_fa_ on the look-ahead method's scheduled build slipguard_sched_), or, built with
 * -DFUZZ_BOUNDED, the one-step filter's (slipguard_bounded_est_, ..._f32_est_, ..._fa_ on
 * slipguard_bounded_sched_), or, with -DFUZZ_CAR_BMW / -DFUZZ_CAR_ESCORT, a published car's
 * (vehicles/cars/: bmw320i_ or escort_ est_, fa_ on sched_; no float build). A car wandering
 * through its range (drifts, grip, the torque limit), jumps beyond it, NaN, +-Inf, huge and
 * subnormal entries, and random ticks (the next one, short and long gaps, repeats, going back,
 * the extremes of long), with re-inits at random mu0. After every step: the status is the documented one (tests/c/fuzz_est_body.h), a skipped
 * call left the state untouched, the state is finite, mu_hat in [MU_MIN, MU_MAX], P symmetric to
 * rounding and positive definite (a Cholesky factorisation succeeds), every output finite; the
 * friction-aware step equals the scheduled filter called at its mu_used (the look-ahead
 * families: filter_step_floor at the hold's floor, recomputed here from the documented rule,
 * and never a smaller blend than filter_step's), mu_used in [MU_FLOOR, SCHED_MU_HI], its info
 * finite (active 0, 1, or the backup's ACTIVE_RECOVERY).
 * Usage: fuzz_est N SEED [N_FA]: N steps of the estimators; the friction-aware filter on the
 * first N_FA of them (default N; the look-ahead family's step costs ~100x the one-step filter's:
 * make ctest gives it N / 10).
 * Run under ASan+UBSan by the tests. */
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(FUZZ_CAR_BMW)
#include "bmw320i_est_filter.h"
#include "bmw320i_fa_filter.h"
#include "bmw320i_sched_filter.h"
#define FAMILY "bmw320i_"
#define ED(name) bmw320i_est_##name
#define ED_M(name) BMW320I_EST_##name
#define FA(name) bmw320i_fa_##name
#define FA_M(name) BMW320I_FA_##name
#define SC(name) bmw320i_sched_##name
#define SC_M(name) BMW320I_SCHED_##name
#define ACTIVE_MAX BMW320I_SCHED_ACTIVE_RECOVERY
#define FUZZ_NO_F32 /* the cars have no float build */
#elif defined(FUZZ_CAR_ESCORT)
#include "escort_est_filter.h"
#include "escort_fa_filter.h"
#include "escort_sched_filter.h"
#define FAMILY "escort_"
#define ED(name) escort_est_##name
#define ED_M(name) ESCORT_EST_##name
#define FA(name) escort_fa_##name
#define FA_M(name) ESCORT_FA_##name
#define SC(name) escort_sched_##name
#define SC_M(name) ESCORT_SCHED_##name
#define ACTIVE_MAX ESCORT_SCHED_ACTIVE_RECOVERY
#define FUZZ_NO_F32 /* the cars have no float build */
#elif defined(FUZZ_BOUNDED)
#include "slipguard_bounded_est_filter.h"
#include "slipguard_bounded_f32_est_filter.h"
#include "slipguard_bounded_fa_filter.h"
#include "slipguard_bounded_sched_filter.h"
#define FAMILY "slipguard_bounded_"
#define ED(name) slipguard_bounded_est_##name
#define ED_M(name) SLIPGUARD_BOUNDED_EST_##name
#define EF(name) slipguard_bounded_f32_est_##name
#define EF_M(name) SLIPGUARD_BOUNDED_F32_EST_##name
#define FA(name) slipguard_bounded_fa_##name
#define FA_M(name) SLIPGUARD_BOUNDED_FA_##name
#define SC(name) slipguard_bounded_sched_##name
#define SC_M(name) SLIPGUARD_BOUNDED_SCHED_##name
#define ACTIVE_MAX 1
#else
#include "slipguard_est_filter.h"
#include "slipguard_f32_est_filter.h"
#include "slipguard_fa_filter.h"
#include "slipguard_sched_filter.h"
#define FAMILY "slipguard_"
#define ED(name) slipguard_est_##name
#define ED_M(name) SLIPGUARD_EST_##name
#define EF(name) slipguard_f32_est_##name
#define EF_M(name) SLIPGUARD_F32_EST_##name
#define FA(name) slipguard_fa_##name
#define FA_M(name) SLIPGUARD_FA_##name
#define SC(name) slipguard_sched_##name
#define SC_M(name) SLIPGUARD_SCHED_##name
#define ACTIVE_MAX SLIPGUARD_SCHED_ACTIVE_RECOVERY
#endif

static int failed_shown = 0;

/* the generator of tests/c/fuzz.c (fuzz_draw.h), its own stream */
#define FUZZ_RNG_INIT 0x9E3779B97F4A7C15ULL
#include "fuzz_draw.h"

#define ES(name) ED(name)
#define ES_M(name) ED_M(name)
#define ES_REAL double
#define ES_NAME "est (double)"
#include "fuzz_est_body.h"
#undef ES
#undef ES_M
#undef ES_REAL
#undef ES_NAME
#ifndef FUZZ_NO_F32
#define ES(name) EF(name)
#define ES_M(name) EF_M(name)
#define ES_REAL float
#define ES_NAME "est (float)"
#include "fuzz_est_body.h"
#endif

/* the car: a random walk over (and sometimes past) the range, with a drift's large r, beta */
static const double lo[5] = {-3.0, -1.3, 1.0, -0.75, -2000.0};
static const double hi[5] = {3.0, 1.3, 20.0, 0.75, 2000.0};
static const double walk[5] = {0.05, 0.02, 0.1, 0.01, 50.0};

static double special(int k) {
  const double sign = (next_u64() & 1) ? 1.0 : -1.0;
  switch (next_u64() % 9) {
    case 0: return (double)NAN;
    case 1: return sign * (double)INFINITY;
    case 2: return sign * 1e300;
    case 3: return sign * DBL_MIN / 4.0;
    case 4: return sign * (double)FLT_MAX;
    case 5: return k == 2 ? nextafter(ED_M(V_MIN), 0.0) : sign * 0.0;
    case 6: return k == 1 ? sign * ED_M(BETA_LIMIT) : sign * hi[k] * 1.5;
    case 7: return k == 3 ? sign * ED_M(DELTA_ABS_MAX) : sign * uniform(0.0, 2.0 * hi[k]);
    default: return uniform(lo[k], hi[k]);
  }
}

static long next_tick(long last) {
  const unsigned long long pick = next_u64() % 1000;
  if (pick < 900) return last < LONG_MAX ? last + 1 : LONG_MIN;
  if (pick < 950) return last <= LONG_MAX - 30 ? last + 2 + (long)(next_u64() % 25) : 0;
  if (pick < 965) return last;
  if (pick < 980) return last >= LONG_MIN + 10 ? last - 1 - (long)(next_u64() % 5) : 0;
  if (pick < 990) return (next_u64() & 1) ? LONG_MAX : LONG_MIN;
  return (long)(next_u64() >> 1) * ((next_u64() & 1) ? 1 : -1);
}

static double draw_mu0(void) {
  switch (next_u64() % 6) {
    case 0: return (double)NAN;
    case 1: return uniform(-1.0, 3.0);
    default: return uniform(0.2, 1.0);
  }
}

#ifndef FUZZ_BOUNDED
/* The look-ahead families hold the blend (docs/design.md, "Intervention law"). The harness's
 * own copy of the documented rule, kept beside the filter's state: the floor on this call's
 * blend is the last filtered call's blend less HOLD_STEP per period (HOLD_QUIET_STEP if the
 * barrier was inactive at that call), at most HOLD_BAND above that call's own blend, 0 after init, after an unfiltered call, on a tick that
 * does not advance, and once HOLD_QUIET periods have passed since the barrier was last active;
 * so the friction-aware step must equal the scheduled filter's filter_step_floor at that floor. */
static struct { int started; long tick, active_tick; double blend, raw; } hold;

static void hold_reset(void) { hold.started = 0; }

static double hold_floor(long tick) {
  double lower;
  if (!hold.started || tick <= hold.tick) return 0.0;
  /* tick - active_tick >= HOLD_QUIET, without overflowing a long */
  if ((unsigned long)tick - (unsigned long)hold.active_tick >= (unsigned long)FA_M(HOLD_QUIET))
    return 0.0;
  lower = hold.blend - (double)((unsigned long)tick - (unsigned long)hold.tick) *
                           (hold.tick == hold.active_tick ? FA_M(HOLD_STEP) : FA_M(HOLD_QUIET_STEP));
  if (lower > hold.raw + FA_M(HOLD_BAND)) lower = hold.raw + FA_M(HOLD_BAND);
  return lower > 0.0 ? lower : 0.0;
}

static void hold_after(long tick, int status, double h, double blend) {
  if (status != SC_M(OK) && status != SC_M(ERR_REQUEST_NONFINITE) &&
      status != SC_M(ERR_REQUEST_RANGE) && status != SC_M(ERR_SCHEDULE_RANGE)) {
    hold.started = 0;
    return;
  }
  if (!hold.started || h < SC_M(BLEND_START)) hold.active_tick = tick;
  hold.started = 1;
  hold.tick = tick;
  hold.blend = blend;
  hold.raw = (SC_M(BLEND_START) - h) / SC_M(BLEND_WIDTH); /* the state's own blend */
  hold.raw = hold.raw < 0.0 ? 0.0 : (hold.raw > 1.0 ? 1.0 : hold.raw);
}
#else
static void hold_reset(void) {}
#endif

static long fa_check(FA(state) *s, const double x[5], const double u_des[2], long tick,
                     long counts[16]) {
  double u_out[2], u_ref[2];
  FA(info) info;
  SC(info) ref;
  int status, ref_status;
  long failed = 0;
#ifndef FUZZ_BOUNDED
  const double lower = hold_floor(tick);
  SC(info) raw;
  double u_raw[2];
#endif
  status = FA(step)(s, x, u_des, tick, u_out, &info);
  if (status >= 0 && status < 16) ++counts[status];
#ifndef FUZZ_BOUNDED
  ref_status = SC(filter_step_floor)(x, u_des, info.mu_used, lower, u_ref, &ref);
  hold_after(tick, ref_status, ref.h, ref.blend);
  /* never less blend than the state asks, and the hold's floor honoured */
  (void)SC(filter_step)(x, u_des, info.mu_used, u_raw, &raw);
  if (memcmp(&info.blend, &ref.blend, sizeof ref.blend) != 0 || info.blend < raw.blend ||
      (ref_status == SC_M(OK) && info.blend < lower) || info.blend < 0.0 || info.blend > 1.0)
    failed += 1;
  counts[13] += lower > raw.blend; /* the hold decided */
#else
  ref_status = SC(filter_step)(x, u_des, info.mu_used, u_ref, &ref);
#endif
  if (status != info.status || status != ref_status) failed += 1;
  if (memcmp(u_out, u_ref, sizeof u_out) != 0 || memcmp(&info.h, &ref.h, sizeof ref.h) != 0 ||
      memcmp(&info.slack, &ref.slack, sizeof ref.slack) != 0 ||
      info.schedule_status != ref.schedule_status)
    failed += 1; /* the scheduled filter at mu_used, nothing else */
  if (!isfinite(u_out[0]) || !isfinite(u_out[1]) || !isfinite(info.h) || !isfinite(info.lfh) ||
      !isfinite(info.lf2h) || !isfinite(info.lglfh[0]) || !isfinite(info.lglfh[1]) ||
      !isfinite(info.slack) || !isfinite(info.mu_hat) || !isfinite(info.mu_sigma) ||
      !isfinite(info.sensitivity))
    failed += 1;
  if (!(info.mu_used >= FA_M(MU_FLOOR) && info.mu_used <= SC_M(SCHED_MU_HI)))
    failed += 1;
  if (info.est_status < 0 || info.est_status > 7) failed += 1;
  if (info.active < 0 || info.active > ACTIVE_MAX || info.clipped < 0 || info.clipped > 1 ||
      (info.clipped && info.active))
    failed += 1;
  counts[14] += info.active == 1;
  counts[15] += info.active > 1; /* the backup's recovery */
  if (failed && failed_shown < 10) {
    ++failed_shown;
    printf("fa: %ld failed checks, status %d (scheduled at mu_used: %d), est_status %d\n", failed,
           status, ref_status, info.est_status);
  }
  return failed;
}

int main(int argc, char **argv) {
  long n, n_fa, i, failed = 0, cd[16] = {0}, cf[16] = {0}, cfa[16] = {0}, inits = 0;
  long tick_d = 0, tick_a = 0;
#ifndef FUZZ_NO_F32
  long tick_f = 0;
#endif
  double car[5] = {0.5, -0.4, 8.0, 0.1, 300.0};
  ED(state) sd;
#ifndef FUZZ_NO_F32
  EF(state) sf;
#endif
  FA(state) sa;
  int k, s;
  if (argc != 3 && argc != 4) {
    printf("usage: fuzz_est N SEED [N_FA]\n");
    return 2;
  }
  n = atol(argv[1]);
  n_fa = argc == 4 ? atol(argv[3]) : n;
  rng_state ^= (unsigned long long)atol(argv[2]) * 0xD1B54A32D192ED03ULL;
  ED(init)(&sd, 0.6);
#ifndef FUZZ_NO_F32
  EF(init)(&sf, 0.6f);
#endif
  FA(init)(&sa, 0.6);
  for (i = 0; i < n; ++i) {
    double x[5], u_des[2];
    const unsigned long long pick = next_u64() % 1000;
    if (pick < 2) { /* re-init, sometimes with a mu0 out of range */
      const double mu0 = draw_mu0();
      ED(init)(&sd, mu0);
#ifndef FUZZ_NO_F32
      EF(init)(&sf, (float)mu0);
#endif
      FA(init)(&sa, mu0);
      hold_reset();
      ++inits;
    }
    if (pick >= 2 && pick < 10) /* a new car somewhere in the range */
      for (k = 0; k < 5; ++k) car[k] = uniform(lo[k], hi[k]);
    for (k = 0; k < 5; ++k) {
      car[k] += walk[k] * uniform(-1.0, 1.0);
      if (car[k] < lo[k]) car[k] = lo[k];
      if (car[k] > hi[k]) car[k] = hi[k];
      x[k] = car[k];
    }
    if (next_u64() % 100 < 8) x[next_u64() % 5] = special((int)(next_u64() % 5));
    u_des[0] = uniform(-10.0, 10.0);
    u_des[1] = next_u64() % 50 ? uniform(-6e4, 6e4) : (double)NAN;
    tick_d = next_tick(sd.started ? sd.last_tick : tick_d);
#ifndef FUZZ_NO_F32
    tick_f = next_tick(sf.started ? sf.last_tick : tick_f);
#endif
    tick_a = next_tick(sa.est.started ? sa.est.last_tick : tick_a);
    failed += ED(fuzz_step)(&sd, x, tick_d, cd);
#ifndef FUZZ_NO_F32
    failed += EF(fuzz_step)(&sf, x, tick_f, cf);
#endif
    if (i < n_fa) failed += fa_check(&sa, x, u_des, tick_a, cfa);
    if (next_u64() % 1000 == 0) { /* NULL pointers */
      ED(out) out;
      if (ED(step)(0, x, 1, &out) != ED_M(EST_ERR_NULL) ||
          out.status != ED_M(EST_ERR_NULL) || ED(step)(&sd, 0, 1, &out) !=
          ED_M(EST_ERR_NULL))
        failed += 1;
      ++cd[ED_M(EST_ERR_NULL)];
    }
  }
  printf("statuses (estimator, double):");
  for (s = 0; s < 8; ++s) printf(" %s=%ld", ED(status_name)(s), cd[s]);
#ifndef FUZZ_NO_F32
  printf("\nstatuses (estimator, float): ");
  for (s = 0; s < 8; ++s) printf(" %s=%ld", EF(status_name)(s), cf[s]);
#endif
  printf("\nexcited / jumped: double %ld / %ld, float %ld / %ld; re-inits %ld\n", cd[8], cd[9],
         cf[8], cf[9], inits);
  printf("statuses (friction-aware):   ");
  for (s = 0; s < 10; ++s) printf(" %s=%ld", SC(status_name)(s), cfa[s]);
  printf("\nfriction-aware active / recovery / the hold above the state's blend: %ld / %ld / "
         "%ld", cfa[14], cfa[15], cfa[13]);
#ifdef FUZZ_NO_F32
#define ESTIMATORS "1 estimator"
#else
#define ESTIMATORS "2 estimators"
#endif
  printf("\nfuzz_est (" FAMILY "): %ld steps x " ESTIMATORS " + %ld of the friction-aware "
         "filter, %ld failed\n", n, n_fa < n ? n_fa : n, failed);
  return failed != 0;
}
