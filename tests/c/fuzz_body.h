/* One filter's fuzz check, included once per build by fuzz.c and fuzz_backup.c with SG(name)
 * pasting the prefix and SG_REAL its real type; SG_SCHED defined for a scheduled build (extra mu
 * argument, checked against SG(SCHED_*_V)); SG_BACKUP for a look-ahead build (active may
 * also be SG(ACTIVE_RECOVERY_V): the output is the recovery policy); SG_NUMERIC_OK for a build
 * allowed ERR_NUMERIC (terms non-finite: the request passed through, as documented) where the
 * rules expect a filtered status, each such answer counted in slot 12 and its pass-through
 * checked. The classifier below is
 * written from the documented status rules (docs/filter.md, "Bad input"; the header's comments on the
 * info struct and ACTIVE_RECOVERY), not from the filter's code. */
#ifdef SG_SCHED
#define SG_MU_PARAM , double mud
#define SG_MU_ARG , mu
#else
#define SG_MU_PARAM
#define SG_MU_ARG
#endif

static int SG(expected_status)(const SG_REAL x[5], const SG_REAL u[2]) {
  int i;
  for (i = 0; i < 5; ++i)
    if (!isfinite(x[i])) return SG(ERR_STATE_NONFINITE_V);
  if (x[2] < SG(V_MIN_V)) return SG(ERR_SPEED_LOW_V);
  if (x[1] >= SG(BETA_LIMIT_V) || x[1] <= -SG(BETA_LIMIT_V)) return SG(ERR_SIDESLIP_RANGE_V);
  if (x[2] > SG(V_MAX_V) || x[0] > SG(R_MAX_V) || x[0] < -SG(R_MAX_V) ||
      x[3] > SG(DELTA_ABS_MAX_V) || x[3] < -SG(DELTA_ABS_MAX_V) || x[4] < SG(TAU_MIN_V) ||
      x[4] > SG(TAU_MAX_V))
    return SG(ERR_STATE_RANGE_V);
  if (!isfinite(u[0]) || !isfinite(u[1])) return SG(ERR_REQUEST_NONFINITE_V);
  if (u[0] > SG(DELTA_RATE_MAX_V) || u[0] < -SG(DELTA_RATE_MAX_V) || u[1] > SG(TAU_RATE_MAX_V) ||
      u[1] < -SG(TAU_RATE_MAX_V))
    return SG(ERR_REQUEST_RANGE_V);
  return SG(OK_V);
}

/* The request as documented after repair: a non-finite entry 0, one beyond its limit clamped. */
static void SG(expected_request)(const SG_REAL u[2], SG_REAL fixed[2]) {
  const SG_REAL limit[2] = {SG(DELTA_RATE_MAX_V), SG(TAU_RATE_MAX_V)};
  int i;
  for (i = 0; i < 2; ++i) {
    if (!isfinite(u[i])) fixed[i] = 0;
    else if (u[i] > limit[i]) fixed[i] = limit[i];
    else if (u[i] < -limit[i]) fixed[i] = -limit[i];
    else fixed[i] = u[i];
  }
}

#ifdef SG_SCHED
/* The schedule check alone: mu non-finite or outside [mu_lo, mu_hi], or V outside [v_lo, v_hi]. */
static int SG(expected_schedule)(const SG_REAL x[5], SG_REAL mu) {
  if (!isfinite(mu) || mu < SG(SCHED_MU_LO_V) || mu > SG(SCHED_MU_HI_V) ||
      x[2] < SG(SCHED_V_LO_V) || x[2] > SG(SCHED_V_HI_V))
    return SG(ERR_SCHEDULE_RANGE_V);
  return SG(OK_V);
}
#endif

static void SG(show)(const char *what, int status, const SG_REAL x[5], const SG_REAL u[2]) {
  if (failed_shown < 10) {
    ++failed_shown;
    printf("%s: status %d x = [%a %a %a %a %a] u = [%a %a]\n", what, status, (double)x[0],
           (double)x[1], (double)x[2], (double)x[3], (double)x[4], (double)u[0], (double)u[1]);
  }
}

/* Returns the number of failed checks for this input (0 or more) and counts its status. */
static long SG(fuzz_one)(const double xd[5], const double ud[2] SG_MU_PARAM, long counts[16]) { /* counts[0..11]: statuses */
  SG_REAL x[5], u[2], out[2], fixed[2];
  SG(info) info;
  long failed = 0;
  int i, status, expected, passed_through;
#ifdef SG_SCHED
  const SG_REAL mu = (SG_REAL)mud;
  int expected_schedule;
#endif
  for (i = 0; i < 5; ++i) x[i] = (SG_REAL)xd[i];
  for (i = 0; i < 2; ++i) u[i] = (SG_REAL)ud[i];
  expected = SG(expected_status)(x, u);
  SG(expected_request)(u, fixed);
#ifdef SG_SCHED
  expected_schedule = SG(expected_schedule)(x, mu);
  if (expected == SG(OK_V)) expected = expected_schedule; /* only when nothing else failed */
#endif
  status = SG(filter_step)(x, u SG_MU_ARG, out, &info);
  if (status >= 0 && status < 12) ++counts[status];
  counts[14] += info.active == 1; /* slots 14, 15: how often each flag was exercised */
  counts[15] += info.clipped == 1;
#ifdef SG_NUMERIC_OK
  if (status == SG(ERR_NUMERIC_V) && (expected == SG(OK_V) ||
                                      expected == SG(ERR_REQUEST_NONFINITE_V) ||
                                      expected == SG(ERR_REQUEST_RANGE_V)
#ifdef SG_SCHED
                                      || expected == SG(ERR_SCHEDULE_RANGE_V)
#endif
                                      )) {
    expected = status; /* the pass-through is checked below (passed_through) */
    ++counts[12];
  }
#endif
  if (status != expected || info.status != status) {
    if (failed_shown < 10) printf("expected status %d\n", expected);
    SG(show)("wrong status", status, x, u);
    ++failed;
  }
#ifdef SG_SCHED
  if (info.schedule_status != expected_schedule) {
    if (failed_shown < 10) printf("mu = %a: schedule_status %d, expected %d\n", (double)mu,
                                  info.schedule_status, expected_schedule);
    SG(show)("wrong schedule_status", status, x, u);
    ++failed;
  }
#endif
  if (!isfinite(out[0]) || !isfinite(out[1]) || !isfinite(info.h) || !isfinite(info.lfh) ||
      !isfinite(info.lf2h) || !isfinite(info.lglfh[0]) || !isfinite(info.lglfh[1]) ||
      !isfinite(info.slack)) {
    SG(show)("non-finite output", status, x, u);
    ++failed;
  }
  /* flags: 0 or 1; clipped only with the barrier inactive and a changed request; inactive and
   * not clipped means the (repaired) request came out unchanged, with no slack */
  passed_through = status != SG(OK_V) && status != SG(ERR_REQUEST_NONFINITE_V) &&
                   status != SG(ERR_REQUEST_RANGE_V)
#ifdef SG_SCHED
                   && status != SG(ERR_SCHEDULE_RANGE_V)
#endif
      ;
#ifdef SG_BACKUP
  /* the look-ahead method's blend law: blend = clip((BLEND_START - h_b) / BLEND_WIDTH, 0, 1) (the
   * same expression, so the same bits), recovery exactly at blend 1 and wherever h_b is below
   * BLEND_END, active 1 strictly inside, 0 at blend 0; never clipped with blend > 0. Counted in
   * slot 13 (recovery). */
  counts[13] += info.active == SG(ACTIVE_RECOVERY_V);
  if (!passed_through) {
    SG_REAL want = (SG(BLEND_START_V) - info.h) / SG(BLEND_WIDTH_V);
    want = want < (SG_REAL)0 ? (SG_REAL)0 : (want > (SG_REAL)1 ? (SG_REAL)1 : want);
    if (info.blend != want ||
        (info.h < SG(BLEND_END_V) && info.active != SG(ACTIVE_RECOVERY_V)) ||
        ((info.active == SG(ACTIVE_RECOVERY_V)) != (info.blend == (SG_REAL)1)) ||
        ((info.active == 0) != (info.blend == (SG_REAL)0)) ||
        (info.clipped && info.blend != (SG_REAL)0)) {
      SG(show)("blend law broken", status, x, u);
      ++failed;
    }
  } else if (info.blend != (SG_REAL)0) {
    SG(show)("blend on a passed-through step", status, x, u);
    ++failed;
  }
#define SG_ACTIVE_VALUE(a) ((a) == 0 || (a) == 1 || (a) == SG(ACTIVE_RECOVERY_V))
#else
#define SG_ACTIVE_VALUE(a) ((a) == 0 || (a) == 1)
#endif
  if (!SG_ACTIVE_VALUE(info.active) || (info.clipped != 0 && info.clipped != 1) ||
      (info.clipped && info.active) ||
      (info.clipped && out[0] == fixed[0] && out[1] == fixed[1]) ||
      (!info.clipped && !info.active && (out[0] != fixed[0] || out[1] != fixed[1])) ||
      (!info.active && info.slack != 0) ||
      (passed_through && (info.clipped || info.active))) {
    SG(show)("inconsistent active/clipped/output", status, x, u);
    ++failed;
  }
  return failed;
}
#undef SG_MU_PARAM
#undef SG_MU_ARG
#undef SG_ACTIVE_VALUE
