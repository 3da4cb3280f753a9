/* One filter's fuzz check, included once per build by fuzz.c with SG(name) pasting the prefix
 * and SG_REAL its real type. The classifier below is written from the documented status rules
 * (README, "Bad input"), not from the filter's code. */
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

/* Returns the number of failed checks for this input (0 or more) and counts its status. */
static long SG(fuzz_one)(const double xd[5], const double ud[2], long counts[16]) {
  SG_REAL x[5], u[2], out[2];
  SG(info) info;
  long failed = 0;
  int i, status, expected;
  for (i = 0; i < 5; ++i) x[i] = (SG_REAL)xd[i];
  for (i = 0; i < 2; ++i) u[i] = (SG_REAL)ud[i];
  expected = SG(expected_status)(x, u);
  status = SG(filter_step)(x, u, out, &info);
  if (status >= 0 && status < 16) ++counts[status];
  if (status != expected || info.status != status) {
    if (failed_shown < 10) {
      ++failed_shown;
      printf("status %d, expected %d: x = [%a %a %a %a %a] u = [%a %a]\n", status, expected,
             (double)x[0], (double)x[1], (double)x[2], (double)x[3], (double)x[4], (double)u[0],
             (double)u[1]);
    }
    ++failed;
  }
  if (!isfinite(out[0]) || !isfinite(out[1]) || !isfinite(info.h) || !isfinite(info.lfh) ||
      !isfinite(info.lf2h) || !isfinite(info.lglfh[0]) || !isfinite(info.lglfh[1]) ||
      !isfinite(info.slack)) {
    if (failed_shown < 10) {
      ++failed_shown;
      printf("non-finite output: status %d x = [%a %a %a %a %a]\n", status, (double)x[0],
             (double)x[1], (double)x[2], (double)x[3], (double)x[4]);
    }
    ++failed;
  }
  return failed;
}
