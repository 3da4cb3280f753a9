/* Calls one filter's step once per row of a binary file of doubles (x[5], u_des[2], mu), for
 * valgrind's callgrind to count instructions per call (--dump-after=<prefix>filter_step), and
 * prints each call's status, one line per row, so the counts can be told apart by input class.
 * Built with -DSG_HEADER='"<prefix>filter.h"' -DSG_PREFIX=<prefix> (and -DSG_SCHEDULED for a
 * scheduled filter, called at the row's mu; the other builds ignore it). With -DSG_FA (the
 * friction-aware filter, linked with the builds it names) or -DSG_EST (the estimator alone) the
 * build is stateful: its state is initialised once, at the first row's mu, and <prefix>step is
 * called once per row with the tick increasing by one from 1.
 *
 * Built with -DSG_FUZZ_CORPUS instead (with -Itests/c, linked with fuzz.c's builds,
 * slipguard_bounded_filter.c and slipguard_bounded_f32_filter.c), it counts nothing: "count_step N SEED FILE" writes to FILE the first
 * N inputs (x[5], u_des[2]: rows of 7 doubles) that "fuzz N SEED" (tests/c/fuzz.c, run by
 * make ctest) checks, in its order, drawn by fuzz.c's own draw() in the order its main() draws
 * them, so the counts cover exactly the states and requests the fuzz harness checks
 * (tests/test_bench.py checks that they give the statuses fuzz prints). fuzz.c draws the
 * scheduled filter's mu from a stream of its own, which the corpus leaves out. */
#include <stdio.h>
#include <stdlib.h>

#ifdef SG_FUZZ_CORPUS
#define main slipguard_fuzz_main /* fuzz.c's own main is not run, only its draw() */
#include "fuzz.c"
#undef main

int main(int argc, char **argv) {
  FILE *fh;
  long n, i;
  int k;
  if (argc != 4 || !(fh = fopen(argv[3], "wb"))) return 2;
  n = atol(argv[1]);
  rng_state ^= (unsigned long long)atol(argv[2]) * 0x9E3779B97F4A7C15ULL; /* as fuzz.c's main */
  for (i = 0; i < n; ++i) {
    double row[7];
    for (k = 0; k < 5; ++k) row[k] = draw(k);
    for (k = 0; k < 2; ++k) row[5 + k] = draw(5 + k);
    if (fwrite(row, sizeof(double), 7, fh) != 7) return 2;
  }
  return fclose(fh) != 0;
}
#else

#include SG_HEADER

#define SG_CAT2(a, b) a##b
#define SG_CAT(a, b) SG_CAT2(a, b)
#define SG(name) SG_CAT(SG_PREFIX, name)
#ifdef SG_SCHEDULED
#define SG_MU_ARG , (SG(real))row[7]
#else
#define SG_MU_ARG
#endif

int main(int argc, char **argv) {
  FILE *fh;
  double row[8];
#if defined(SG_FA) || defined(SG_EST)
  SG(state) state;
  long tick = 0;
#endif
  if (argc != 2 || !(fh = fopen(argv[1], "rb"))) return 2;
  while (fread(row, sizeof(double), 8, fh) == 8) {
    SG(real) x[5], u[2], out[2];
#ifdef SG_EST
    SG(out) info;
#else
    SG(info) info;
#endif
    int i, status;
    for (i = 0; i < 5; ++i) x[i] = (SG(real))row[i];
    for (i = 0; i < 2; ++i) u[i] = (SG(real))row[5 + i];
#if defined(SG_FA) || defined(SG_EST)
    if (tick == 0) SG(init)(&state, (SG(real))row[7]);
    ++tick;
#endif
#if defined(SG_FA)
    status = SG(step)(&state, x, u, tick, out, &info);
#elif defined(SG_EST)
    (void)u;
    (void)out;
    status = SG(step)(&state, x, tick, &info);
#else
    status = SG(filter_step)(x, u SG_MU_ARG, out, &info);
#endif
    printf("%d\n", status);
  }
  fclose(fh);
  return 0;
}
#endif
