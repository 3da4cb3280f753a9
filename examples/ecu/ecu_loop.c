/* A 200 Hz control loop around the generated filter, as an ECU task would run it.
 *
 * Reads a CSV of measured states and driver requests, one row per 5 ms tick:
 *   t [s], r [rad/s], beta [rad], V [m/s], delta [rad], tau [N m],
 *   delta_dot_des [rad/s], tau_dot_des [N m/s]
 * and writes one row of filtered commands per tick:
 *   t, delta_dot, tau_dot, delta_cmd [rad], tau_cmd [N m], status, h, active
 * The commands are the filtered rates integrated over one period (delta_cmd = delta +
 * delta_dot dt), the paper's finite differences. On a non-zero status the host decides; here
 * a state the filter cannot judge (status 2..5, 8) holds the current angle and torque. */
#include <stdio.h>

#include "slipguard_filter.h"

#define DT 0.005 /* s: 200 Hz, the rate the filter was generated for */

int main(int argc, char **argv) {
  FILE *in, *out;
  char line[512];
  long ticks = 0, bad = 0;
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
    slipguard_info info;
    int status;
    if (sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &x[0], &x[1], &x[2], &x[3], &x[4],
               &u_des[0], &u_des[1]) != 8) {
      continue; /* the header, or a malformed row */
    }
    status = slipguard_filter_step(x, u_des, u, &info);
    if (status == SLIPGUARD_OK || status == SLIPGUARD_ERR_REQUEST_NONFINITE ||
        status == SLIPGUARD_ERR_REQUEST_RANGE) {
      delta_cmd = x[3] + u[0] * DT; /* filtered: safe to command */
      tau_cmd = x[4] + u[1] * DT;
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
  printf("ecu_loop: %ld ticks, %ld with a state the filter could not judge\n", ticks, bad);
  return 0;
}
