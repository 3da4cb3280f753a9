/* Times one filter's step in a C loop over states read from a binary file, on command, so that
 * the caller can interleave its C rounds with its other measurements.
 * Usage: bench_step FILE. FILE holds n rows of 7 doubles (x[5], u_des[2]), converted once, before
 * any timing, to the build's real type (a float build is called with floats, as its host would).
 * Then, for each line "P" read from stdin (P >= 1): one untimed pass over all n states (to warm
 * the caches), then P timed passes, and one line printed (and flushed): the mean ns per call
 * over those P * n calls, and the sum of |steering rate| the untimed pass commanded (so the
 * caller can check that the build filtered the states it was given).
 * Exits at end of input. Built with -DSG_HEADER='"<prefix>filter.h"' -DSG_PREFIX=<prefix>
 * (default slipguard_), and -DSG_SCHEDULED for a scheduled filter (called at mu = 0.3), or
 * -DSG_FA for the friction-aware filter (linked with the builds it names): its state is
 * initialised once (mu0 = 0.3) and every call, over all passes, steps it with the next tick. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#ifndef SG_HEADER
#define SG_HEADER "slipguard_filter.h"
#define SG_PREFIX slipguard_
#endif
#include SG_HEADER

#define SG_CAT2(a, b) a##b
#define SG_CAT(a, b) SG_CAT2(a, b)
#define SG(name) SG_CAT(SG_PREFIX, name)
#ifdef SG_SCHEDULED
#define SG_MU_ARG , (SG(real))0.3
#else
#define SG_MU_ARG
#endif

static double now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

typedef SG(real) sg_real;

static double sink = 0.0;

#ifdef SG_FA
static SG(state) fa_state;
static long fa_tick = 0;
#define SG_CALL(x, u_des, u, info) SG(step)(&fa_state, x, u_des, ++fa_tick, u, info)
#else
#define SG_CALL(x, u_des, u, info) SG(filter_step)(x, u_des SG_MU_ARG, u, info)
#endif

/* one pass over the n rows; returns the sum of |commanded steering rate| */
static double pass(const sg_real *rows, long n) {
  long i;
  double sum = 0.0;
  for (i = 0; i < n; ++i) {
    sg_real u[2];
    SG(info) info;
    SG_CALL(rows + 7 * i, rows + 7 * i + 5, u, &info);
    sum += (double)(u[0] < 0 ? -u[0] : u[0]);
  }
  sink += sum;
  return sum;
}

int main(int argc, char **argv) {
  FILE *fh;
  long n, passes, p;
  double *read_rows;
  sg_real *rows;
  long i;
  char line[64];
  if (argc != 2) return 2;
  fh = fopen(argv[1], "rb");
  if (!fh) return 2;
  fseek(fh, 0, SEEK_END);
  n = ftell(fh) / (long)(7 * sizeof(double));
  fseek(fh, 0, SEEK_SET);
  /* the harness may allocate; the filter not */
  read_rows = malloc((size_t)n * 7 * sizeof(double));
  rows = malloc((size_t)n * 7 * sizeof(sg_real));
  if (!read_rows || !rows || n < 1 ||
      fread(read_rows, sizeof(double), (size_t)n * 7, fh) != (size_t)n * 7)
    return 2;
  fclose(fh);
  for (i = 0; i < n * 7; ++i) rows[i] = (sg_real)read_rows[i];
  free(read_rows);
#ifdef SG_FA
  SG(init)(&fa_state, (SG(real))0.3);
#endif
  while (fgets(line, sizeof line, stdin)) {
    double t0, t1, checksum;
    passes = atol(line);
    if (passes < 1) return 2;
    checksum = pass(rows, n);
    t0 = now_ns();
    for (p = 0; p < passes; ++p) pass(rows, n);
    t1 = now_ns();
    printf("%.3f %.17g\n", (t1 - t0) / ((double)passes * (double)n), checksum);
    fflush(stdout);
  }
  free(rows);
  return sink == 12345.678 ? 1 : 0; /* keep the loop from being optimised away */
}
