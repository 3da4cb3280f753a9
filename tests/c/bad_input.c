/* C-only check of every bad-input class of slipguard_filter_step: status, finite outputs and
 * the documented fallback. Built and run by tests/test_c_harness.py (and make ctest). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "slipguard_filter.h"

static int failures = 0;

#define CHECK(cond, what)                                              \
  do {                                                                 \
    if (!(cond)) {                                                     \
      printf("FAIL %s:%d %s\n", __FILE__, __LINE__, what);             \
      ++failures;                                                      \
    }                                                                  \
  } while (0)

static int finite_out(const slipguard_real u[2], const slipguard_info *info) {
  return isfinite(u[0]) && isfinite(u[1]) && isfinite(info->h) && isfinite(info->lfh) &&
         isfinite(info->lf2h) && isfinite(info->lglfh[0]) && isfinite(info->lglfh[1]) &&
         isfinite(info->slack);
}

/* A bad state: the status says which, the outputs are finite and the request passes through. */
static void bad_state(const char *what, slipguard_real r, slipguard_real beta, slipguard_real V,
                      slipguard_real delta, slipguard_real tau, int expected) {
  const slipguard_real x[5] = {r, beta, V, delta, tau};
  const slipguard_real u_des[2] = {0.25, 300.0};
  slipguard_real u[2] = {-1.0, -1.0};
  slipguard_info info;
  slipguard_real t[SLIPGUARD_NTERMS], f[SLIPGUARD_NX];
  int status = slipguard_filter_step(x, u_des, u, &info);
  if (status != expected) printf("  %s: status %d (%s), expected %d\n", what, status,
                                 slipguard_status_name(status), expected);
  CHECK(status == expected, what);
  CHECK(info.status == expected, what);
  CHECK(finite_out(u, &info), what);
  CHECK(u[0] == u_des[0] && u[1] == u_des[1], what);
  CHECK(slipguard_terms(x, t) == expected, what);
  CHECK(slipguard_dynamics(x, f) == expected, what);
  CHECK(t[0] == 0.0 && f[0] == 0.0, what);
}

/* A bad request on a good state: repaired (0 for non-finite, clamped beyond range), filtered. */
static void bad_request(const char *what, slipguard_real d0, slipguard_real d1, int expected,
                        slipguard_real repaired0, slipguard_real repaired1) {
  const slipguard_real x[5] = {0.05, -0.02, 7.0, 0.01, 100.0};
  const slipguard_real u_des[2] = {d0, d1};
  const slipguard_real u_fixed[2] = {repaired0, repaired1};
  slipguard_real u[2], u_ref[2];
  slipguard_info info, info_ref;
  int status = slipguard_filter_step(x, u_des, u, &info);
  CHECK(status == expected, what);
  CHECK(finite_out(u, &info), what);
  CHECK(slipguard_filter_step(x, u_fixed, u_ref, &info_ref) == SLIPGUARD_OK, what);
  CHECK(memcmp(u, u_ref, sizeof u) == 0, what); /* same as filtering the repaired request */
}

int main(void) {
  const slipguard_real nan_ = (slipguard_real)NAN, inf_ = (slipguard_real)INFINITY;
  const slipguard_real x_ok[5] = {0.1, -0.05, 7.0, 0.02, 200.0};
  const slipguard_real u_ok[2] = {0.5, 1000.0};
  slipguard_real u[2], X[10], U[4], UO[4];
  slipguard_info info, infos[2];

  bad_state("NaN r", nan_, 0, 7, 0, 0, SLIPGUARD_ERR_STATE_NONFINITE);
  bad_state("NaN beta", 0, nan_, 7, 0, 0, SLIPGUARD_ERR_STATE_NONFINITE);
  bad_state("Inf V", 0, 0, inf_, 0, 0, SLIPGUARD_ERR_STATE_NONFINITE);
  bad_state("-Inf delta", 0, 0, 7, -inf_, 0, SLIPGUARD_ERR_STATE_NONFINITE);
  bad_state("NaN tau", 0, 0, 7, 0, nan_, SLIPGUARD_ERR_STATE_NONFINITE);
  bad_state("V = 0", 0, 0, 0, 0, 0, SLIPGUARD_ERR_SPEED_LOW);
  bad_state("V below v_min", 0, 0, 0.5, 0, 0, SLIPGUARD_ERR_SPEED_LOW);
  bad_state("V negative", 0, 0, -7, 0, 0, SLIPGUARD_ERR_SPEED_LOW);
  bad_state("beta = pi/2", 0, 1.5707963267948966, 7, 0, 0, SLIPGUARD_ERR_SIDESLIP_RANGE);
  bad_state("beta = -2", 0, -2, 7, 0, 0, SLIPGUARD_ERR_SIDESLIP_RANGE);
  bad_state("V above v_max", 0, 0, 100, 0, 0, SLIPGUARD_ERR_STATE_RANGE);
  bad_state("r above r_max", 10, 0, 7, 0, 0, SLIPGUARD_ERR_STATE_RANGE);
  bad_state("delta beyond range", 0, 0, 7, 1.0, 0, SLIPGUARD_ERR_STATE_RANGE);
  bad_state("tau above range", 0, 0, 7, 0, 5000, SLIPGUARD_ERR_STATE_RANGE);
  bad_state("tau below range", 0, 0, 7, 0, -5000, SLIPGUARD_ERR_STATE_RANGE);

  bad_request("NaN steer rate", nan_, 10, SLIPGUARD_ERR_REQUEST_NONFINITE, 0, 10);
  bad_request("Inf torque rate", 0.1, inf_, SLIPGUARD_ERR_REQUEST_NONFINITE, 0.1, 0);
  bad_request("huge steer rate", 1e300, 0, SLIPGUARD_ERR_REQUEST_RANGE, SLIPGUARD_DELTA_RATE_MAX, 0);
  bad_request("huge negative torque rate", 0, -1e300, SLIPGUARD_ERR_REQUEST_RANGE, 0, -SLIPGUARD_TAU_RATE_MAX);
  bad_request("NaN and huge", nan_, 1e300, SLIPGUARD_ERR_REQUEST_NONFINITE, 0, SLIPGUARD_TAU_RATE_MAX);

  /* NULL pointers: a status, no crash; u_out zeroed where it exists. */
  CHECK(slipguard_filter_step(0, u_ok, u, &info) == SLIPGUARD_ERR_NULL, "NULL x");
  CHECK(u[0] == 0.0 && u[1] == 0.0, "NULL x zeroes u_out");
  CHECK(slipguard_filter_step(x_ok, 0, u, &info) == SLIPGUARD_ERR_NULL, "NULL u_des");
  CHECK(slipguard_filter_step(x_ok, u_ok, 0, &info) == SLIPGUARD_ERR_NULL, "NULL u_out");
  CHECK(slipguard_filter_step(x_ok, u_ok, u, 0) == SLIPGUARD_OK, "NULL info is allowed");
  CHECK(slipguard_terms(0, X) == SLIPGUARD_ERR_NULL, "NULL terms x");
  CHECK(slipguard_dynamics(x_ok, 0) == SLIPGUARD_ERR_NULL, "NULL dynamics f");
  CHECK(slipguard_filter_step_batch(-1, X, U, UO, infos) == -1, "negative batch length");
  CHECK(slipguard_filter_step_batch(2, 0, U, UO, infos) == -1, "NULL batch x");

  /* clipped: the steering stop changes a request while the barrier is inactive, and says so. */
  {
    const slipguard_real x_stop[5] = {0.1, -0.05, 7.0, 0.7, 200.0}; /* (0.71 - 0.7)/dt = 2 */
    const slipguard_real u_far[2] = {5.0, 1000.0}, u_near[2] = {1.0, 1000.0};
    CHECK(slipguard_filter_step(x_stop, u_far, u, &info) == SLIPGUARD_OK, "clip status");
    CHECK(info.clipped == 1 && info.active == 0 && u[0] < u_far[0] && u[1] == u_far[1],
          "box clip reported");
    CHECK(slipguard_filter_step(x_stop, u_near, u, &info) == SLIPGUARD_OK, "no clip status");
    CHECK(info.clipped == 0 && u[0] == u_near[0] && u[1] == u_near[1], "no clip, no flag");
    CHECK(slipguard_filter_step(0, u_far, u, &info) == SLIPGUARD_ERR_NULL && info.clipped == 0,
          "NULL clears clipped");
  }

  /* A batch with one bad row: counted, each row with its own status. */
  memcpy(X, x_ok, sizeof x_ok);
  memcpy(X + 5, x_ok, sizeof x_ok);
  X[7] = 0.2; /* V below v_min in row 1 */
  memcpy(U, u_ok, sizeof u_ok);
  memcpy(U + 2, u_ok, sizeof u_ok);
  CHECK(slipguard_filter_step_batch(2, X, U, UO, infos) == 1, "batch counts bad rows");
  CHECK(infos[0].status == SLIPGUARD_OK && infos[1].status == SLIPGUARD_ERR_SPEED_LOW,
        "batch statuses");
  CHECK(strcmp(slipguard_status_name(SLIPGUARD_ERR_SPEED_LOW), "ERR_SPEED_LOW") == 0, "names");
  CHECK(strcmp(slipguard_status_name(99), "unknown") == 0, "unknown status name");

  printf("%s: %d failed\n", failures ? "FAIL" : "ok", failures);
  return failures != 0;
}
