/* Run one generated filter on rows of inputs and print every output exactly, so that two
 * builds of the same C (x86-64 and 32-bit ARM under qemu-arm: make qemu) can be compared.
 *
 *   vectors [-skip N] [-mu MU] [-f32in] BUILD FILE   inputs from a CSV file
 *   vectors [-f32in] BUILD -gen N                    N inputs it makes itself (deterministic)
 *   vectors [-f32in] BUILD -gen-valid N              N valid states, as the float test's
 *
 * BUILD: filter (slipguard_, the default vehicle file's: the look-ahead method), f32
 * (slipguard_f32_, its float twin), sched (slipguard_sched_, its rollout at the row's mu),
 * bounded, bounded_f32, bounded_sched (slipguard_bounded_*: the one-step ECBF filter's), paper
 * (slipguard_paper_). A row of FILE gives x[5], u_des[2] (and mu for the sched builds) in its first
 * columns after -skip N leading ones (drive.csv: -skip 1, its time); lines starting with '#'
 * and a line that does not start with a number (a header) are skipped; mu is -mu MU (default
 * 0.3, the car's) when the row has no column for it. -f32in rounds every input to float first
 * (the double build on the float build's inputs). The float build always gets float inputs.
 *
 * -gen N: states in range, in the drift region, at the actuator box, beyond the judged range
 * and bad (NaN, +-Inf, -0, subnormal, huge), from a 64-bit xorshift whose integers map to
 * doubles exactly, so both machines see the same inputs bit for bit. -gen-valid N: the
 * distribution of tests/test_single_precision.py (tests/conftest.py random_states: a quarter
 * mild, a quarter with the torque within 5 % of the rear friction limit, torque then clipped
 * to [0, 858] N m; requests +-8 rad/s, +-4e4 N m/s), the one docs/verification.md's float-vs-double
 * bound is stated on.
 *
 * Output, one line per row: u_out0,u_out1,h,lfh,lf2h,lglfh0,lglfh1,slack,active,clipped,
 * status[,schedule_status] with %.17g (a float is printed as the double it converts to). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "slipguard_filter.h"
#include "slipguard_f32_filter.h"
#include "slipguard_sched_filter.h"
#include "slipguard_bounded_filter.h"
#include "slipguard_bounded_f32_filter.h"
#include "slipguard_bounded_sched_filter.h"
#include "slipguard_paper_filter.h"

#define LINE 8192
#define NIN 8

static int f32in = 0;

static double in_real(double v) { return f32in ? (double)(float)v : v; }

#define FIXED_RUNNER(NAME, P, REAL)                                                    \
  static void run_##NAME(const double *in) {                                          \
    REAL x[5], u[2], o[2];                                                             \
    P##info info;                                                                      \
    int i, ret;                                                                        \
    for (i = 0; i < 5; ++i) x[i] = (REAL)in_real(in[i]);                               \
    for (i = 0; i < 2; ++i) u[i] = (REAL)in_real(in[5 + i]);                           \
    ret = P##filter_step(x, u, o, &info);                                              \
    printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%d,%d\n", (double)o[0], \
           (double)o[1], (double)info.h, (double)info.lfh, (double)info.lf2h,          \
           (double)info.lglfh[0], (double)info.lglfh[1], (double)info.slack,           \
           info.active, info.clipped, ret);                                            \
  }
FIXED_RUNNER(filter, slipguard_, slipguard_real)
FIXED_RUNNER(f32, slipguard_f32_, slipguard_f32_real)
FIXED_RUNNER(bounded, slipguard_bounded_, slipguard_bounded_real)
FIXED_RUNNER(bounded_f32, slipguard_bounded_f32_, slipguard_bounded_f32_real)
FIXED_RUNNER(paper, slipguard_paper_, slipguard_paper_real)

#define SCHED_RUNNER(NAME, P)                                                           \
  static void run_##NAME(const double *in) {                                           \
    double x[5], u[2], o[2];                                                            \
    P##info info;                                                                       \
    int i, ret;                                                                         \
    for (i = 0; i < 5; ++i) x[i] = in_real(in[i]);                                      \
    for (i = 0; i < 2; ++i) u[i] = in_real(in[5 + i]);                                  \
    ret = P##filter_step(x, u, in_real(in[7]), o, &info);                               \
    printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%d,%d,%d\n", o[0], o[1], \
           info.h, info.lfh, info.lf2h, info.lglfh[0], info.lglfh[1], info.slack,       \
           info.active, info.clipped, ret, info.schedule_status);                       \
  }
SCHED_RUNNER(sched, slipguard_sched_)
SCHED_RUNNER(bounded_sched, slipguard_bounded_sched_)

/* ---- deterministic inputs ------------------------------------------------------------- */

static unsigned long long rng_state = 0x9E3779B97F4A7C15ULL;

static double uniform(double lo, double hi) { /* exact: 53 bits times 2^-53 */
  rng_state ^= rng_state << 13;
  rng_state ^= rng_state >> 7;
  rng_state ^= rng_state << 17;
  return lo + (hi - lo) * ((double)(rng_state >> 11) * (1.0 / 9007199254740992.0));
}

static int pick(int n) {
  int k = (int)uniform(0.0, (double)n);
  return k < n ? k : n - 1;
}

static void gen_row(long i, double *in) {
  static const double bad[] = {0.0, -0.0, 1e300, -1e300, 4.9406564584124654e-324,
                               -2.2250738585072014e-308, 1e-30, 3.4028234663852886e38};
  const int kind = (int)(i % 10);
  in[0] = uniform(-1.5, 1.5);
  in[1] = uniform(-1.2, 1.2);
  in[2] = uniform(2.0, 20.0);
  in[3] = uniform(-0.7, 0.7);
  in[4] = uniform(0.0, 1000.0);
  in[5] = uniform(-8.0, 8.0);
  in[6] = uniform(-4e4, 4e4);
  in[7] = uniform(0.2, 1.0);
  if (kind == 6) { /* the drift region the paper's scenarios visit */
    in[0] = uniform(0.2, 1.0);
    in[1] = uniform(-0.9, -0.2);
    in[2] = uniform(5.0, 10.0);
    in[3] = uniform(-0.3, 0.1);
    in[4] = uniform(300.0, 856.0);
    in[7] = uniform(0.25, 0.35);
  } else if (kind == 7) { /* at the actuator box: clipped requests */
    const double side = uniform(-1.0, 1.0) < 0.0 ? -1.0 : 1.0; /* one call per statement: */
    in[3] = side * uniform(0.69, 0.71);                          /* the same order everywhere */
    in[4] = uniform(800.0, 860.0);
    in[5] = uniform(-10.0, 10.0);
    in[6] = uniform(-5e4, 5e4);
  } else if (kind == 8) { /* beyond the judged range, or the schedule's */
    const int k = pick(NIN);
    in[k] *= uniform(1.5, 60.0);
    if (k == 2 || k == 7) in[k] = uniform(0.0, 1.0) < 0.5 ? uniform(0.0, 1.5) : in[k];
  } else if (kind == 9) { /* bad numbers */
    double v;
    const int b = pick(11);
    if (b < 8) v = bad[b];
    else {
      const double zero = uniform(0.0, 0.0); /* 0, not a constant: no -Wdiv-by-zero */
      v = b == 8 ? 1.0 / zero : b == 9 ? -1.0 / zero : zero / zero; /* +Inf, -Inf, NaN */
    }
    in[pick(NIN)] = v;
  }
}

static void gen_valid_row(long i, long n, double *in) {
  const double tau_limit = 857.7, delta_max = 0.71; /* marty: mu m g lf / L rw; steering stop */
  const long q = n / 4;
  in[0] = uniform(-1.5, 1.5);
  in[1] = uniform(-1.2, 1.2);
  in[2] = uniform(2.0, 20.0);
  in[3] = uniform(-delta_max, delta_max);
  in[4] = uniform(-1500.0, 1500.0);
  if (i < q) { /* mild: both tires gripping more often */
    in[0] = uniform(-0.2, 0.2);
    in[1] = uniform(-0.05, 0.05);
    in[3] = uniform(-0.05, 0.05);
  } else if (i < 2 * q) {
    const double side = uniform(-1.0, 1.0) < 0.0 ? -1.0 : 1.0;
    in[4] = tau_limit * side * uniform(0.95, 1.05);
  }
  in[4] = in[4] < 0.0 ? 0.0 : in[4] > 858.0 ? 858.0 : in[4];
  in[5] = uniform(-8.0, 8.0);
  in[6] = uniform(-4e4, 4e4);
  in[7] = 0.3;
}

/* ---- main ----------------------------------------------------------------------------- */

static int number(const char *s, char **end, double *v) {
  *v = strtod(s, end);
  return *end != s;
}

int main(int argc, char **argv) {
  void (*run)(const double *) = NULL;
  int a = 1, skip = 0, n_in;
  double mu = 0.3;
  while (a < argc && argv[a][0] == '-') {
    if (strcmp(argv[a], "-skip") == 0 && a + 1 < argc) skip = atoi(argv[a + 1]), a += 2;
    else if (strcmp(argv[a], "-mu") == 0 && a + 1 < argc) mu = atof(argv[a + 1]), a += 2;
    else if (strcmp(argv[a], "-f32in") == 0) f32in = 1, a += 1;
    else break;
  }
  if (argc - a != 2 && !(argc - a == 3 && (strcmp(argv[a + 1], "-gen") == 0 ||
                                            strcmp(argv[a + 1], "-gen-valid") == 0))) {
    fprintf(stderr, "usage: vectors [-skip N] [-mu MU] [-f32in] filter|f32|sched|bounded|"
                    "bounded_f32|bounded_sched|paper FILE|-gen N|-gen-valid N\n");
    return 2;
  }
  if (strcmp(argv[a], "filter") == 0) run = run_filter;
  else if (strcmp(argv[a], "f32") == 0) run = run_f32;
  else if (strcmp(argv[a], "paper") == 0) run = run_paper;
  else if (strcmp(argv[a], "sched") == 0) run = run_sched;
  else if (strcmp(argv[a], "bounded") == 0) run = run_bounded;
  else if (strcmp(argv[a], "bounded_f32") == 0) run = run_bounded_f32;
  else if (strcmp(argv[a], "bounded_sched") == 0) run = run_bounded_sched;
  if (run == NULL) {
    fprintf(stderr, "vectors: unknown build '%s'\n", argv[a]);
    return 2;
  }
  n_in = run == run_sched || run == run_bounded_sched ? 8 : 7;
  if (argc - a == 3) {
    const long n = atol(argv[a + 2]);
    const int valid = strcmp(argv[a + 1], "-gen-valid") == 0;
    long i;
    for (i = 0; i < n; ++i) {
      double in[NIN];
      if (valid) gen_valid_row(i, n, in);
      else gen_row(i, in);
      run(in);
    }
  } else {
    static char line[LINE];
    long lineno = 0;
    FILE *fh = fopen(argv[a + 1], "r");
    if (fh == NULL) {
      fprintf(stderr, "vectors: cannot open %s\n", argv[a + 1]);
      return 2;
    }
    while (fgets(line, sizeof line, fh)) {
      double in[NIN + 1], v;
      char *p = line, *end;
      int k;
      ++lineno;
      if (line[0] == '#' || !number(line, &end, &v)) continue; /* comment or header */
      in[7] = mu;
      for (k = 0; k < skip + n_in; ++k) {
        if (!number(p, &end, &v)) {
          if (k == skip + 7 && n_in == 8) break; /* no mu column: -mu */
          fprintf(stderr, "vectors: %s:%ld: field %d is not a number\n", argv[a + 1],
                  lineno, k + 1);
          return 2;
        }
        if (k >= skip) in[k - skip] = v;
        p = *end == ',' ? end + 1 : end;
      }
      run(in);
    }
    fclose(fh);
  }
  return 0;
}
