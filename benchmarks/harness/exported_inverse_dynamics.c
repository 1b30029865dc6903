/* Times the exported inverse dynamics in a tight loop over precomputed states.
 *
 * Built by benchmarks/inverse_dynamics_c.py against the export's static library, with
 *   -DHEADER='"seed.h"' -DINVERSE_DYNAMICS=seed_inverse_dynamics -DN_JOINTS=4
 * Usage: exported_inverse_dynamics STATES COUNT PASSES REPEATS TAU_OUT
 *   STATES   COUNT states as doubles, each q, qd, qdd (3 * N_JOINTS values)
 *   TAU_OUT  where the COUNT efforts of one pass are written, for checking
 * Prints the best and the median time per call over REPEATS timings of PASSES passes, and
 * a checksum of every effort computed, so that no call can be optimised away. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include HEADER

static double seconds(void) {
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return (double)now.tv_sec + 1e-9 * (double)now.tv_nsec;
}

static int compare(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  long count, passes, repeats, k, p, r;
  int j;
  double *states, *taus, *times, tau[N_JOINTS], checksum = 0.0;
  FILE *file;
  if (argc != 6) {
    fprintf(stderr, "usage: %s STATES COUNT PASSES REPEATS TAU_OUT\n", argv[0]);
    return 2;
  }
  count = atol(argv[2]);
  passes = atol(argv[3]);
  repeats = atol(argv[4]);
  states = malloc(sizeof(double) * 3 * N_JOINTS * (size_t)count);
  taus = malloc(sizeof(double) * N_JOINTS * (size_t)count);
  times = malloc(sizeof(double) * (size_t)repeats);
  file = fopen(argv[1], "rb");
  if (!states || !taus || !times || !file ||
      fread(states, sizeof(double), 3 * N_JOINTS * (size_t)count, file) !=
          3 * N_JOINTS * (size_t)count) {
    fprintf(stderr, "%s: cannot read %ld states from %s\n", argv[0], count, argv[1]);
    return 1;
  }
  fclose(file);
  for (r = 0; r < repeats; ++r) {
    double start = seconds();
    for (p = 0; p < passes; ++p) {
      for (k = 0; k < count; ++k) {
        const double *state = states + 3 * N_JOINTS * k;
        INVERSE_DYNAMICS(state, state + N_JOINTS, state + 2 * N_JOINTS, tau);
        for (j = 0; j < N_JOINTS; ++j) checksum += tau[j];
      }
    }
    times[r] = (seconds() - start) / (double)(passes * count);
  }
  for (k = 0; k < count; ++k) {
    const double *state = states + 3 * N_JOINTS * k;
    INVERSE_DYNAMICS(state, state + N_JOINTS, state + 2 * N_JOINTS, taus + N_JOINTS * k);
  }
  file = fopen(argv[5], "wb");
  if (!file || fwrite(taus, sizeof(double), N_JOINTS * (size_t)count, file) !=
                   N_JOINTS * (size_t)count) {
    fprintf(stderr, "%s: cannot write %s\n", argv[0], argv[5]);
    return 1;
  }
  fclose(file);
  qsort(times, (size_t)repeats, sizeof(double), compare);
  printf("best_ns %.3f median_ns %.3f checksum %.17g\n", 1e9 * times[0],
         1e9 * times[repeats / 2], checksum);
  free(states);
  free(taus);
  free(times);
  return 0;
}
