/* Calls one filter's step once per row of a binary file of doubles (x[5], u_des[2]), for
 * valgrind's callgrind to count instructions per call (--dump-after=<prefix>filter_step).
 * Built with -DSG_HEADER='"<prefix>filter.h"' -DSG_PREFIX=<prefix> (and -DSG_SCHEDULED for a
 * scheduled filter, called at mu = 0.3). */
#include <stdio.h>
#include <stdlib.h>

#include SG_HEADER

#define SG_CAT2(a, b) a##b
#define SG_CAT(a, b) SG_CAT2(a, b)
#define SG(name) SG_CAT(SG_PREFIX, name)
#ifdef SG_SCHEDULED
#define SG_MU_ARG , (SG(real))0.3
#else
#define SG_MU_ARG
#endif

int main(int argc, char **argv) {
  FILE *fh;
  double row[7];
  long calls = 0;
  if (argc != 2 || !(fh = fopen(argv[1], "rb"))) return 2;
  while (fread(row, sizeof(double), 7, fh) == 7) {
    SG(real) x[5], u[2], out[2];
    SG(info) info;
    int i;
    for (i = 0; i < 5; ++i) x[i] = (SG(real))row[i];
    for (i = 0; i < 2; ++i) u[i] = (SG(real))row[5 + i];
    SG(filter_step)(x, u SG_MU_ARG, out, &info);
    ++calls;
  }
  fclose(fh);
  printf("%ld\n", calls);
  return 0;
}
