/* Golden vectors (tests/golden/<name>.csv, written by tests/golden/vectors.py from the Python
 * API): run the C step of each committed build and of the simulated car on the file's inputs
 * and compare with its outputs. Usage: golden FILE [RTOL [H_BELOW [V_BELOW]]] (the file's first
 * line names the build by its prefix: the default vehicle file's look-ahead builds slipguard_, slipguard_f32_,
 * slipguard_sched_, slipguard_est_, slipguard_f32_est_, slipguard_fa_; the one-step filter's
 * the same under slipguard_bounded_; slipguard_paper_; plant, two_track: the simulated cars;
 * the published cars' bmw320i_ and escort_ builds: fixed, sched_, est_, fa_).
 *
 * Tolerance, the same as tests/test_golden.py (see tests/golden/vectors.py): a real output
 * matches when |got - want| <= rtol |want| + rtol SCALE, SCALE the column's natural unit given
 * in its name (real:NAME@SCALE: 1 rad/s, 1e4 N m/s, 1e-4 per N m/s, ...), rtol from the file's
 * first line: 1e-12 for the double builds and the car, 1e-5 for the float builds. NaN matches
 * NaN, an infinity the same infinity. Integer outputs (active: 0, 1 or the backup's
 * ACTIVE_RECOVERY 2; clipped, status, schedule_status, ...) must be equal, and each step's
 * return value must equal info.status. The summary line also gives the worst
 * |got - want| / (|want| + SCALE) over the finite values (0 when bit for bit): how much of the
 * tolerance a build used. With H_BELOW, rows whose h (column real:h) is below it are compared on
 * the commands (real:u_out*) and the integers only: for a look-ahead build run against another
 * platform's libm, whose rollout diverges far outside the set and carries a last bit there to
 * large differences in h_b and its derivatives (examples/ecu/armcheck.py, the same rule). With
 * V_BELOW too, rows whose input x_V is below it likewise: a rollout from a speed that slow is
 * outside RK4's stability for the rollout's steering modes, and its derivatives are
 * ill-conditioned (docs/limitations.md).
 * Built with the strict flags and -O2 -ffp-contract=off (as the extension): on this machine
 * the answers are the files' bit for bit; the tolerance is for a refactor that moves a bit. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "slipguard_filter.h"
#include "slipguard_f32_filter.h"
#include "slipguard_sched_filter.h"
#include "slipguard_est_filter.h"
#include "slipguard_f32_est_filter.h"
#include "slipguard_fa_filter.h"
#include "slipguard_bounded_filter.h"
#include "slipguard_bounded_f32_filter.h"
#include "slipguard_bounded_sched_filter.h"
#include "slipguard_bounded_est_filter.h"
#include "slipguard_bounded_f32_est_filter.h"
#include "slipguard_bounded_fa_filter.h"
#include "slipguard_paper_filter.h"
#include "slipguard_plant.h"
#include "slipguard_two_track.h"
#include "bmw320i_filter.h"
#include "bmw320i_sched_filter.h"
#include "bmw320i_est_filter.h"
#include "bmw320i_fa_filter.h"
#include "escort_filter.h"
#include "escort_sched_filter.h"
#include "escort_est_filter.h"
#include "escort_fa_filter.h"

#define MAXCOL 64
#define LINE 8192

/* One row: inputs in, real outputs r, integer outputs k; returns 0, or 1 if the step's return
 * value differs from info.status. */
#define FIXED_RUNNER(P, REAL)                                                            \
  static int run_##P(const double *in, double *r, long *k) {                            \
    REAL x[5], u[2], o[2];                                                               \
    P##info info;                                                                        \
    int i, ret;                                                                          \
    for (i = 0; i < 5; ++i) x[i] = (REAL)in[i];                                          \
    for (i = 0; i < 2; ++i) u[i] = (REAL)in[5 + i];                                      \
    ret = P##filter_step(x, u, o, &info);                                                \
    r[0] = (double)o[0];                                                                 \
    r[1] = (double)o[1];                                                                 \
    r[2] = (double)info.h;                                                               \
    r[3] = (double)info.lfh;                                                             \
    r[4] = (double)info.lf2h;                                                            \
    r[5] = (double)info.lglfh[0];                                                        \
    r[6] = (double)info.lglfh[1];                                                        \
    r[7] = (double)info.slack;                                                           \
    r[8] = (double)info.blend;                                                           \
    k[0] = info.active;                                                                  \
    k[1] = info.clipped;                                                                 \
    k[2] = info.status;                                                                  \
    return ret != info.status;                                                           \
  }
/* the look-ahead builds: h is h_b, lf2h 0, active 0, 1 or ACTIVE_RECOVERY */
FIXED_RUNNER(slipguard_, slipguard_real)
FIXED_RUNNER(slipguard_f32_, slipguard_f32_real)
FIXED_RUNNER(slipguard_bounded_, slipguard_bounded_real)
FIXED_RUNNER(slipguard_bounded_f32_, slipguard_bounded_f32_real)
FIXED_RUNNER(slipguard_paper_, slipguard_paper_real)
FIXED_RUNNER(bmw320i_, bmw320i_real)
FIXED_RUNNER(escort_, escort_real)

#define SCHED_RUNNER(P)                                                                  \
  static int run_##P(const double *in, double *r, long *k) {                            \
    P##real o[2];                                                                        \
    P##info info;                                                                        \
    int ret = P##filter_step(in, in + 5, in[7], o, &info);                               \
    r[0] = o[0];                                                                         \
    r[1] = o[1];                                                                         \
    r[2] = info.h;                                                                       \
    r[3] = info.lfh;                                                                     \
    r[4] = info.lf2h;                                                                    \
    r[5] = info.lglfh[0];                                                                \
    r[6] = info.lglfh[1];                                                                \
    r[7] = info.slack;                                                                   \
    r[8] = info.blend;                                                                   \
    k[0] = info.active;                                                                  \
    k[1] = info.clipped;                                                                 \
    k[2] = info.status;                                                                  \
    k[3] = info.schedule_status;                                                         \
    return ret != info.status;                                                           \
  }
SCHED_RUNNER(slipguard_sched_)
SCHED_RUNNER(slipguard_bounded_sched_)
SCHED_RUNNER(bmw320i_sched_)
SCHED_RUNNER(escort_sched_)

/* The stateful builds: the file is one sequence, read in order; in[0] != 0: init(in[1]) first.
 * The float estimator's inputs are float values in the file (converted exactly). */
#define EST_RUNNER(P, REAL)                                                              \
  static int run_##P(const double *in, double *r, long *k) {                            \
    static P##state s;                                                                   \
    P##out out;                                                                          \
    REAL x[5];                                                                           \
    int i, ret;                                                                          \
    for (i = 0; i < 5; ++i) x[i] = (REAL)in[2 + i];                                      \
    if (in[0] != 0.0) P##init(&s, (REAL)in[1]);                                          \
    ret = P##step(&s, x, (long)in[7], &out);                                             \
    r[0] = (double)out.mu_hat;                                                           \
    r[1] = (double)out.mu_sigma;                                                         \
    r[2] = (double)out.sensitivity;                                                      \
    r[3] = (double)s.z[0];                                                               \
    r[4] = (double)s.z[1];                                                               \
    r[5] = (double)s.z[2];                                                               \
    k[0] = out.excited;                                                                  \
    k[1] = out.jumped;                                                                   \
    k[2] = out.status;                                                                   \
    return ret != out.status;                                                            \
  }
EST_RUNNER(slipguard_est_, double)
EST_RUNNER(slipguard_f32_est_, float)
EST_RUNNER(slipguard_bounded_est_, double)
EST_RUNNER(slipguard_bounded_f32_est_, float)
EST_RUNNER(bmw320i_est_, double)
EST_RUNNER(escort_est_, double)

#define FA_RUNNER(P)                                                                     \
  static int run_##P(const double *in, double *r, long *k) {                            \
    static P##state s;                                                                   \
    P##info info;                                                                        \
    double o[2];                                                                         \
    int ret;                                                                             \
    if (in[0] != 0.0) P##init(&s, in[1]);                                                \
    ret = P##step(&s, in + 2, in + 7, (long)in[9], o, &info);                            \
    r[0] = o[0];                                                                         \
    r[1] = o[1];                                                                         \
    r[2] = info.h;                                                                       \
    r[3] = info.lfh;                                                                     \
    r[4] = info.lf2h;                                                                    \
    r[5] = info.lglfh[0];                                                                \
    r[6] = info.lglfh[1];                                                                \
    r[7] = info.slack;                                                                   \
    r[8] = info.blend;                                                                   \
    r[9] = info.mu_hat;                                                                  \
    r[10] = info.mu_sigma;                                                               \
    r[11] = info.mu_used;                                                                \
    r[12] = info.sensitivity;                                                            \
    k[0] = info.active;                                                                  \
    k[1] = info.clipped;                                                                 \
    k[2] = info.status;                                                                  \
    k[3] = info.schedule_status;                                                         \
    k[4] = info.excited;                                                                 \
    k[5] = info.jumped;                                                                  \
    k[6] = info.est_status;                                                              \
    return ret != info.status;                                                           \
  }
FA_RUNNER(slipguard_fa_)
FA_RUNNER(slipguard_bounded_fa_)
FA_RUNNER(bmw320i_fa_)
FA_RUNNER(escort_fa_)

static int run_plant(const double *in, double *r, long *k) {
  (void)k;
  slipguard_plant_step(in, in + 5, in + 7, r);
  return 0;
}

static int run_two_track(const double *in, double *r, long *k) {
  (void)k;
  slipguard_two_track_step(in, in + SLIPGUARD_TWO_TRACK_NX, in + SLIPGUARD_TWO_TRACK_NX + 2, r);
  return 0;
}

struct kind {
  const char *name;
  int n_in, n_real, n_int;
  int (*run)(const double *, double *, long *);
};
static const struct kind KINDS[] = {
    {"slipguard_", 7, 9, 3, run_slipguard_},
    {"slipguard_f32_", 7, 9, 3, run_slipguard_f32_},
    {"slipguard_sched_", 8, 9, 4, run_slipguard_sched_},
    {"slipguard_est_", 8, 6, 3, run_slipguard_est_},
    {"slipguard_f32_est_", 8, 6, 3, run_slipguard_f32_est_},
    {"slipguard_fa_", 10, 13, 7, run_slipguard_fa_},
    {"slipguard_bounded_", 7, 9, 3, run_slipguard_bounded_},
    {"slipguard_bounded_f32_", 7, 9, 3, run_slipguard_bounded_f32_},
    {"slipguard_bounded_sched_", 8, 9, 4, run_slipguard_bounded_sched_},
    {"slipguard_bounded_est_", 8, 6, 3, run_slipguard_bounded_est_},
    {"slipguard_bounded_f32_est_", 8, 6, 3, run_slipguard_bounded_f32_est_},
    {"slipguard_bounded_fa_", 10, 13, 7, run_slipguard_bounded_fa_},
    {"slipguard_paper_", 7, 9, 3, run_slipguard_paper_},
    /* the published cars (vehicles/cars/) */
    {"bmw320i_", 7, 9, 3, run_bmw320i_},
    {"bmw320i_sched_", 8, 9, 4, run_bmw320i_sched_},
    {"bmw320i_est_", 8, 6, 3, run_bmw320i_est_},
    {"bmw320i_fa_", 10, 13, 7, run_bmw320i_fa_},
    {"escort_", 7, 9, 3, run_escort_},
    {"escort_sched_", 8, 9, 4, run_escort_sched_},
    {"escort_est_", 8, 6, 3, run_escort_est_},
    {"escort_fa_", 10, 13, 7, run_escort_fa_},
    {"plant", 27, 5, 0, run_plant},
    {"two_track", SLIPGUARD_TWO_TRACK_NX + 2 + SLIPGUARD_TWO_TRACK_NP, SLIPGUARD_TWO_TRACK_NX, 0,
     run_two_track},
};

static int matches(double got, double want, double rtol, double scale) {
  if (isnan(want)) return isnan(got);
  if (isinf(want)) return isinf(got) && (got > 0) == (want > 0);
  return fabs(got - want) <= rtol * fabs(want) + rtol * scale;
}

/* Split a CSV line in place; returns the number of fields (at most MAXCOL). */
static int split(char *line, char *fields[MAXCOL]) {
  int n = 0;
  char *p = line;
  line[strcspn(line, "\r\n")] = '\0';
  while (n < MAXCOL) {
    fields[n++] = p;
    p = strchr(p, ',');
    if (p == NULL) break;
    *p++ = '\0';
  }
  return n;
}

static int number(const char *s, double *v) {
  char *end;
  *v = strtod(s, &end);
  return end != s && *end == '\0';
}

int main(int argc, char **argv) {
  static char line[LINE], header[LINE];
  char kind_name[64], *fields[MAXCOL], *names[MAXCOL];
  double rtol, scale[MAXCOL], worst = 0.0;
  const struct kind *kind = NULL;
  FILE *fh;
  long rows = 0, expected_rows = 0, bad_rows = 0, bad_values = 0, lineno = 3, identical = 0,
       n_values = 0, commands_only = 0;
  int n, i, h_col = -1, v_col = -1, floor_given = 0, slow_given = 0;
  double h_below = 0.0, v_below = 0.0;
  /* golden FILE [RTOL [H_BELOW [V_BELOW]]]: RTOL replaces the file's tolerance, for a run
   * against another platform's libm (a stateful sequence carries last-bit differences
   * forward); H_BELOW and V_BELOW above */
  if (argc < 2 || argc > 5 || (fh = fopen(argv[1], "r")) == NULL) {
    printf("usage: golden FILE [RTOL [H_BELOW [V_BELOW]]]\n");
    return 2;
  }
  if (argc == 5) {
    if (sscanf(argv[4], "%lf", &v_below) != 1 || !isfinite(v_below)) {
      printf("golden: V_BELOW must be a finite number\n");
      return 2;
    }
    slow_given = 1;
  }
  if (argc >= 4) {
    if (sscanf(argv[3], "%lf", &h_below) != 1 || !isfinite(h_below)) {
      printf("golden: H_BELOW must be a finite number\n");
      return 2;
    }
    floor_given = 1;
  }
  if (!fgets(line, sizeof line, fh) ||
      sscanf(line, "# kind=%63s rtol=%lf rows=%ld", kind_name, &rtol, &expected_rows) != 3) {
    printf("golden: %s: first line is not '# kind=... rtol=... rows=...'\n", argv[1]);
    return 2;
  }
  if (argc >= 3 && (sscanf(argv[2], "%lf", &rtol) != 1 || !(rtol > 0.0))) {
    printf("golden: RTOL must be a positive number\n");
    return 2;
  }
  for (i = 0; i < (int)(sizeof KINDS / sizeof KINDS[0]); ++i)
    if (strcmp(KINDS[i].name, kind_name) == 0) kind = &KINDS[i];
  if (kind == NULL || !fgets(line, sizeof line, fh) || !fgets(line, sizeof line, fh)) {
    printf("golden: %s: unknown kind '%s' or no header\n", argv[1], kind_name);
    return 2;
  }
  memcpy(header, line, sizeof header);
  n = split(header, names);
  if (n != kind->n_in + kind->n_real + kind->n_int) {
    printf("golden: %s: %d columns, the %s build needs %d\n", argv[1], n, kind_name,
           kind->n_in + kind->n_real + kind->n_int);
    return 2;
  }
  for (i = 0; i < kind->n_real; ++i) {
    const char *col = names[kind->n_in + i], *at = strchr(col, '@');
    if (strncmp(col, "real:", 5) != 0 || at == NULL || !number(at + 1, &scale[i])) {
      printf("golden: %s: column '%s' is not real:NAME@SCALE\n", argv[1], col);
      return 2;
    }
    if (strncmp(col, "real:h@", 7) == 0) h_col = i;
  }
  for (i = 0; i < kind->n_in; ++i)
    if (strcmp(names[i], "in:x_V") == 0) v_col = i;
  if (slow_given && v_col < 0) {
    printf("golden: %s: V_BELOW given but the file has no in:x_V column\n", argv[1]);
    return 2;
  }
  if (floor_given && h_col < 0) {
    printf("golden: %s: H_BELOW given but the file has no real:h column\n", argv[1]);
    return 2;
  }
  while (fgets(line, sizeof line, fh)) {
    double in[MAXCOL], want[MAXCOL], got[MAXCOL];
    long want_int[MAXCOL], got_int[MAXCOL];
    int row_bad = 0, diverged;
    ++lineno;
    if (split(line, fields) != n) {
      printf("golden: %s:%ld: wrong number of fields\n", argv[1], lineno);
      return 2;
    }
    for (i = 0; i < n; ++i) {
      double v;
      if (!number(fields[i], &v)) {
        printf("golden: %s:%ld: field %d is not a number\n", argv[1], lineno, i + 1);
        return 2;
      }
      if (i < kind->n_in) in[i] = v;
      else if (i < kind->n_in + kind->n_real) want[i - kind->n_in] = v;
      else want_int[i - kind->n_in - kind->n_real] = (long)v;
    }
    if (kind->run(in, got, got_int)) {
      printf("golden: %s:%ld: return value differs from info.status\n", argv[1], lineno);
      row_bad = 1;
    }
    diverged = (floor_given && want[h_col] < h_below) || (slow_given && in[v_col] < v_below);
    commands_only += diverged;
    for (i = 0; i < kind->n_real; ++i) {
      if (diverged && strncmp(names[kind->n_in + i], "real:u_out", 10) != 0) continue;
      /* reported, not required: how many came out bit for bit (memcmp: NaN == NaN, 0 != -0) */
      identical += memcmp(&got[i], &want[i], sizeof got[i]) == 0 ||
                   (isnan(got[i]) && isnan(want[i]));
      ++n_values;
      if (isfinite(got[i]) && isfinite(want[i])) {
        const double d = fabs(got[i] - want[i]) / (fabs(want[i]) + scale[i]);
        if (d > worst) worst = d;
      }
      if (!matches(got[i], want[i], rtol, scale[i])) {
        if (bad_values < 10)
          printf("golden: %s:%ld: %s = %.17g, want %.17g\n", argv[1], lineno,
                 names[kind->n_in + i], got[i], want[i]);
        ++bad_values;
        row_bad = 1;
      }
    }
    for (i = 0; i < kind->n_int; ++i) {
      if (got_int[i] != want_int[i]) {
        if (bad_values < 10)
          printf("golden: %s:%ld: %s = %ld, want %ld\n", argv[1], lineno,
                 names[kind->n_in + kind->n_real + i], got_int[i], want_int[i]);
        ++bad_values;
        row_bad = 1;
      }
    }
    bad_rows += row_bad;
    ++rows;
  }
  fclose(fh);
  if (rows != expected_rows || rows < 100) {
    printf("golden: %s: %ld rows, the file says %ld (and at least 100 are needed)\n", argv[1],
           rows, expected_rows);
    return 1;
  }
  printf("golden %s: %ld rows, %ld outside rtol %g (+ rtol x column scale), %ld values off; "
         "%ld of %ld reals bit for bit, worst |got - want| / (|want| + scale) %.3g", kind_name,
         rows, bad_rows, rtol, bad_values, identical, n_values, worst);
  if (slow_given)
    printf("; %ld rows with h < %g or V < %g compared on u_out and the integers only",
           commands_only, h_below, v_below);
  else if (floor_given)
    printf("; %ld rows with h < %g compared on u_out and the integers only", commands_only,
           h_below);
  printf("\n");
  return bad_rows != 0;
}
