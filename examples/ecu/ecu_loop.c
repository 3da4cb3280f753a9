/* A 200 Hz control loop around the generated filter, as an ECU task would run it.
 *
 * Reads a CSV of measured states and driver requests, one row per 5 ms tick:
 *   t [s], r [rad/s], beta [rad], V [m/s], delta [rad], tau [N m],
 *   delta_dot_des [rad/s], tau_dot_des [N m/s]
 * and writes one row of filtered commands per tick:
 *   t, delta_dot, tau_dot, delta_cmd [rad], tau_cmd [N m], status, h, active
 * The commands are the filtered rates integrated over one period (delta_cmd = delta +
 * delta_dot dt), the paper's finite differences. On a non-zero status the host decides; here
 * a state the filter cannot judge (status 2..5, 8) holds the current angle and torque.
 *
 * A row that is not eight numbers separated by commas (a field missing, extra or empty, text
 * where a number belongs, a line too long) is not a tick: it is reported on stderr with its
 * line number and skipped, and the program ends with exit status 1 and the count of such rows.
 * The first line may be a header (it is recognised by not starting with a number).
 *
 * Built with -DECU_FRICTION_AWARE (ecu_loop_fa, make run-fa) it runs the friction-aware
 * filter instead: one caller-owned state (the friction estimate and the blend's hold), set up
 * once with slipguard_fa_init and stepped once per tick, the tick counting the filtered rows
 * from 1 (as `slipguard replay --filter friction-aware` does). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef ECU_FRICTION_AWARE
#include "slipguard_fa_filter.h"
/* the friction-aware step's API under the names of the fixed build's below */
#define SLIPGUARD_NX SLIPGUARD_SCHED_NX
#define SLIPGUARD_NU SLIPGUARD_SCHED_NU
#define SLIPGUARD_OK SLIPGUARD_SCHED_OK
#define SLIPGUARD_ERR_REQUEST_NONFINITE SLIPGUARD_SCHED_ERR_REQUEST_NONFINITE
#define SLIPGUARD_ERR_REQUEST_RANGE SLIPGUARD_SCHED_ERR_REQUEST_RANGE
#define SLIPGUARD_ERR_SCHEDULE_RANGE SLIPGUARD_SCHED_ERR_SCHEDULE_RANGE
#define SLIPGUARD_DT SLIPGUARD_FA_DT
typedef slipguard_fa_info ecu_info;
#else
#include "slipguard_filter.h"
typedef slipguard_info ecu_info;
#endif


#define NFIELDS 8

/* Parse one CSV row of NFIELDS numbers into v; 1 on success, 0 if the row is malformed. */
static int parse_row(const char *line, double v[NFIELDS]) {
  const char *p = line;
  int k;
  for (k = 0; k < NFIELDS; ++k) {
    char *end;
    v[k] = strtod(p, &end);
    if (end == p) return 0; /* empty field or not a number */
    p = end;
    if (k < NFIELDS - 1) {
      if (*p != ',') return 0;
      ++p;
    }
  }
  while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
  return *p == '\n' || *p == '\0'; /* nothing after the last field */
}

int main(int argc, char **argv) {
  FILE *in, *out;
  char line[512];
  long ticks = 0, bad = 0, malformed = 0, lineno = 0;
#ifdef ECU_FRICTION_AWARE
  slipguard_fa_state state;
  (void)slipguard_fa_init(&state, SLIPGUARD_FA_MU0); /* from the vehicle file's mu */
#endif
  if (argc != 3) {
    fprintf(stderr, "usage: ecu_loop drive.csv commands.csv\n");
    return 2;
  }
  in = fopen(argv[1], "r");
  out = fopen(argv[2], "w");
  if (!in || !out) {
    fprintf(stderr, "ecu_loop: cannot open files\n");
    return 2;
  }
  fprintf(out, "t,delta_dot,tau_dot,delta_cmd,tau_cmd,status,h,active\n");
  while (fgets(line, sizeof line, in)) {
    double t, x[SLIPGUARD_NX], u_des[SLIPGUARD_NU], u[SLIPGUARD_NU], delta_cmd, tau_cmd;
    double v[NFIELDS];
    ecu_info info;
    int status, k;
    const size_t len = strlen(line);
    ++lineno;
    if (len > 0 && line[len - 1] != '\n' && !feof(in)) { /* longer than the buffer */
      int c;
      while ((c = fgetc(in)) != EOF && c != '\n') {
      }
      fprintf(stderr, "ecu_loop: %s:%ld: malformed row (longer than %d characters), skipped\n",
              argv[1], lineno, (int)sizeof line - 2);
      ++malformed;
      continue;
    }
    if (!parse_row(line, v)) {
      char *endp;
      size_t shown = strcspn(line, "\r\n");
      (void)strtod(line, &endp);
      if (lineno == 1 && endp == line) continue; /* the header */
      fprintf(stderr, "ecu_loop: %s:%ld: malformed row (want %d numbers separated by commas), "
              "skipped: \"%.*s%s\"\n", argv[1], lineno, NFIELDS, shown > 60 ? 60 : (int)shown,
              line, shown > 60 ? "..." : "");
      ++malformed;
      continue;
    }
    t = v[0];
    for (k = 0; k < SLIPGUARD_NX; ++k) x[k] = v[1 + k];
    for (k = 0; k < SLIPGUARD_NU; ++k) u_des[k] = v[1 + SLIPGUARD_NX + k];
#ifdef ECU_FRICTION_AWARE
    status = slipguard_fa_step(&state, x, u_des, ticks + 1, u, &info);
#else
    status = slipguard_filter_step(x, u_des, u, &info);
#endif
    if (status == SLIPGUARD_OK || status == SLIPGUARD_ERR_REQUEST_NONFINITE ||
        status == SLIPGUARD_ERR_REQUEST_RANGE || status == SLIPGUARD_ERR_SCHEDULE_RANGE) {
      delta_cmd = x[3] + u[0] * SLIPGUARD_DT; /* filtered: safe to command; DT from the header */
      tau_cmd = x[4] + u[1] * SLIPGUARD_DT;
    } else {
      delta_cmd = x[3]; /* no basis to judge: hold, and let the host's degraded mode act */
      tau_cmd = x[4];
      ++bad;
    }
    fprintf(out, "%.17g,%.17g,%.17g,%.17g,%.17g,%d,%.17g,%d\n", t, u[0], u[1], delta_cmd,
            tau_cmd, status, info.h, info.active);
    ++ticks;
  }
  fclose(in);
  fclose(out);
  printf("ecu_loop: %ld ticks, %ld with a state the filter could not judge, %ld malformed "
         "rows skipped\n", ticks, bad, malformed);
  if (malformed > 0) {
    fprintf(stderr, "ecu_loop: %ld malformed rows in %s (skipped, not filtered)\n", malformed,
            argv[1]);
    return 1;
  }
  return 0;
}
