/* Times one filter's step in a C loop over states read from a binary file.
 * Usage: bench_step FILE N_ROUNDS. FILE holds n rows of 7 doubles (x[5], u_des[2]).
 * Prints one line per round: the mean ns per call over all n states of that round.
 * Built with -DSG_HEADER='"<prefix>filter.h"' -DSG_PREFIX=<prefix> (default slipguard_), and
 * -DSG_SCHEDULED for a scheduled filter (called at mu = 0.3). */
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
#define SG_MU_ARG , 0.3
#else
#define SG_MU_ARG
#endif

static double now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

int main(int argc, char **argv) {
  FILE *fh;
  long n, i, round, rounds;
  double *rows, sink = 0.0;
  if (argc != 3) return 2;
  fh = fopen(argv[1], "rb");
  if (!fh) return 2;
  fseek(fh, 0, SEEK_END);
  n = ftell(fh) / (long)(7 * sizeof(double));
  fseek(fh, 0, SEEK_SET);
  rows = malloc((size_t)n * 7 * sizeof(double)); /* the harness may allocate; the filter not */
  if (!rows || fread(rows, sizeof(double), (size_t)n * 7, fh) != (size_t)n * 7) return 2;
  fclose(fh);
  rounds = atol(argv[2]);
  for (round = 0; round < rounds; ++round) {
    double t0 = now_ns(), t1;
    for (i = 0; i < n; ++i) {
      double u[2];
      SG(info) info;
      SG(filter_step)(rows + 7 * i, rows + 7 * i + 5 SG_MU_ARG, u, &info);
      sink += u[0];
    }
    t1 = now_ns();
    printf("%.3f\n", (t1 - t0) / (double)n);
  }
  free(rows);
  return sink == 12345.678 ? 1 : 0; /* keep the loop from being optimised away */
}
