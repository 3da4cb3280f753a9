/* The checks of one friction-estimator build (tests/c/fuzz_est.c includes this once per build,
 * with ES(name) naming that build's function or macro and ES_REAL its real type). */
static int ES(same_state)(const ES(state) *a, const ES(state) *b) {
  int i;
  for (i = 0; i < 4; ++i) if (memcmp(&a->z[i], &b->z[i], sizeof a->z[i]) != 0) return 0;
  for (i = 0; i < 16; ++i) if (memcmp(&a->P[i], &b->P[i], sizeof a->P[i]) != 0) return 0;
  return memcmp(&a->jump, &b->jump, sizeof a->jump) == 0 &&
         memcmp(&a->mu0, &b->mu0, sizeof a->mu0) == 0 &&
         memcmp(&a->sens, &b->sens, sizeof a->sens) == 0 && a->last_tick == b->last_tick &&
         a->started == b->started && a->excited == b->excited;
}

/* Cholesky of the 4x4 P in the build's precision: 1 when positive definite. */
static int ES(spd)(const ES_REAL P[16]) {
  ES_REAL a[16];
  int i, j, k;
  for (i = 0; i < 16; ++i) a[i] = P[i];
  for (j = 0; j < 4; ++j) {
    ES_REAL d = a[j * 4 + j];
    for (k = 0; k < j; ++k) d -= a[j * 4 + k] * a[j * 4 + k];
    if (!(d > 0) || !isfinite(d)) return 0;
    d = (ES_REAL)sqrt((double)d);
    a[j * 4 + j] = d;
    for (i = j + 1; i < 4; ++i) {
      ES_REAL s = a[i * 4 + j];
      for (k = 0; k < j; ++k) s -= a[i * 4 + k] * a[j * 4 + k];
      a[i * 4 + j] = s / d;
    }
  }
  return 1;
}

/* The documented status of this call (before any NUMERIC fallback). */
static int ES(expected)(const ES(state) *s, const ES_REAL x[5], long tick) {
  int i;
  for (i = 0; i < 5; ++i) if (!isfinite(x[i])) return ES_M(EST_MEAS_NONFINITE);
  if (x[2] < ES_M(V_MIN) || x[2] > ES_M(V_MAX) || x[1] >= ES_M(BETA_LIMIT) ||
      x[1] <= -ES_M(BETA_LIMIT) || x[0] > ES_M(R_MAX) || x[0] < -ES_M(R_MAX) ||
      x[3] > ES_M(DELTA_ABS_MAX) || x[3] < -ES_M(DELTA_ABS_MAX) || x[4] < ES_M(TAU_MIN) ||
      x[4] > ES_M(TAU_MAX))
    return ES_M(EST_MEAS_RANGE);
  if (!s->started) return ES_M(EST_STARTED);
  if (tick <= s->last_tick ||
      (s->last_tick <= LONG_MAX - ES_M(MAX_GAP) && tick > s->last_tick + ES_M(MAX_GAP)))
    return ES_M(EST_TICK_RESET);
  return tick == s->last_tick + 1 ? ES_M(EST_OK) : ES_M(EST_TICK_GAP);
}

/* One step of state s on x (double, narrowed for a float build) at tick; the number of failed
 * checks. counts[0..7]: statuses; counts[8]: excited; counts[9]: jumped. */
static long ES(fuzz_step)(ES(state) *s, const double xd[5], long tick, long counts[16]) {
  ES_REAL x[5];
  ES(state) before;
  ES(out) out;
  int i, j, status, want;
  long failed = 0;
  for (i = 0; i < 5; ++i) x[i] = (ES_REAL)xd[i];
  before = *s;
  want = ES(expected)(s, x, tick);
  status = ES(step)(s, x, tick, &out);
  if (status >= 0 && status < 8) ++counts[status];
  counts[8] += out.excited == 1;
  counts[9] += out.jumped == 1;
  if (status != out.status) failed += 1;
  if (!(status == want || (status == ES_M(EST_NUMERIC) &&
                           (want == ES_M(EST_OK) || want == ES_M(EST_TICK_GAP)))))
    failed += 1;
  if ((status == ES_M(EST_MEAS_NONFINITE) || status == ES_M(EST_MEAS_RANGE) ||
       status == ES_M(EST_NUMERIC)) && !ES(same_state)(&before, s))
    failed += 1; /* skipped: untouched */
  if ((status == ES_M(EST_OK) || status == ES_M(EST_TICK_GAP) || status == ES_M(EST_STARTED) ||
       status == ES_M(EST_TICK_RESET)) && s->last_tick != tick)
    failed += 1;
  for (i = 0; i < 4; ++i) if (!isfinite(s->z[i])) failed += 1;
  if (!(s->z[3] >= ES_M(MU_MIN) && s->z[3] <= ES_M(MU_MAX))) failed += 1;
  for (i = 0; i < 16; ++i) if (!isfinite(s->P[i])) failed += 1;
  if (s->started) {
    for (i = 0; i < 4; ++i)
      for (j = i + 1; j < 4; ++j) {
        const double a = (double)s->P[i * 4 + j], b = (double)s->P[j * 4 + i];
        const double scale = sqrt((double)s->P[i * 5] * (double)s->P[j * 5]);
        if (!(fabs(a - b) <= 1e-12 * scale)) failed += 1; /* symmetric to rounding */
      }
    if (!ES(spd)(s->P)) failed += 1;
  }
  if (!isfinite(out.mu_hat) || !(out.mu_sigma > 0) || !isfinite(out.mu_sigma) ||
      !isfinite(out.sensitivity) || !(out.sensitivity >= 0) || (out.excited != 0 &&
      out.excited != 1) || (out.jumped != 0 && out.jumped != 1))
    failed += 1;
  if (failed && failed_shown < 10) {
    ++failed_shown;
    printf(ES_NAME ": %ld failed checks, status %d (expected %d), tick %ld (last %ld) x = [%a %a "
           "%a %a %a]\n", failed, status, want, tick, before.last_tick, (double)x[0],
           (double)x[1], (double)x[2], (double)x[3], (double)x[4]);
  }
  return failed;
}
