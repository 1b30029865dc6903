/* plan: plan one pick and place with @prefix@_plan and print the result.
 *
 *   ./plan pick_x pick_y pick_z place_x place_y place_z lift payload [--csv] [--minimum-time]
 *
 * m, m, kg. With --csv the samples come first, one row per node, with units in the
 * header. --minimum-time stops after stage 1 (@prefix@_plan_minimum_time). The last line
 * is always "duration_s status solve_ms". --help (or -h) prints the usage line, exit 0.
 * Exit code: the planner's status (@prefix@_planner.h: 0 ok, 1 invalid input, 2 unreachable,
 * ...); a command line that does not parse is invalid input, 1.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "@prefix@_planner.h"

static const char *const JOINTS[@PREFIX@_N_JOINTS] = {@joint_names@};
static const char *const UNITS[4][@PREFIX@_N_JOINTS] = {
  {@position_units@}, {@velocity_units@}, {@acceleration_units@}, {@effort_units@}};

static const char USAGE[] = "usage: plan pick_x pick_y pick_z place_x place_y place_z lift payload "
                            "[--csv] [--minimum-time]   (m, m, kg)";

static int number(const char *text, const char *field, double *value)
{
  char *end = NULL;
  *value = strtod(text, &end);
  if (end == text || *end != '\0') {
    fprintf(stderr, "plan: %s: expected a number, got '%s'\n", field, text);
    return -1;
  }
  return 0;
}

int main(int argc, char **argv)
{
  static const char *const FIELDS[8] = {"pick_x", "pick_y", "pick_z", "place_x", "place_y",
                                        "place_z", "lift", "payload"};
  static @prefix@_plan_result result;
  double values[8];
  int csv = 0, fastest = 0, given = 0, k, j, m, status;
  for (k = 1; k < argc; ++k) {
    if (strcmp(argv[k], "--help") == 0 || strcmp(argv[k], "-h") == 0) {
      printf("%s\n", USAGE);
      return 0;
    } else if (strcmp(argv[k], "--csv") == 0) {
      csv = 1;
    } else if (strcmp(argv[k], "--minimum-time") == 0) {
      fastest = 1;
    } else if (strncmp(argv[k], "--", 2) == 0) {
      fprintf(stderr, "plan: unknown option '%s' (%s)\n", argv[k], USAGE);
      return 1;
    } else if (given < 8) {
      if (number(argv[k], FIELDS[given], &values[given]) != 0) return 1;
      ++given;
    } else {
      fprintf(stderr, "plan: expected 8 numbers, got more ('%s')\n", argv[k]);
      return 1;
    }
  }
  if (given != 8) {
    fprintf(stderr, "plan: expected 8 numbers, got %d (%s)\n", given, USAGE);
    return 1;
  }
  status = fastest ? @prefix@_plan_minimum_time(values, values + 3, values[6], values[7], &result)
                   : @prefix@_plan(values, values + 3, values[6], values[7], &result);
  if (status != @PREFIX@_PLAN_OK) {
    fprintf(stderr, "plan: %s: %s\n", @prefix@_plan_status_name(status), result.message);
  } else if (csv) {
    static const char *const NAMES[4] = {"q", "qd", "qdd", "tau"};
    printf("t[s]");
    for (m = 0; m < 4; ++m)
      for (j = 0; j < @PREFIX@_N_JOINTS; ++j) printf(",%s_%s[%s]", NAMES[m], JOINTS[j], UNITS[m][j]);
    printf("\n");
    for (k = 0; k < @PREFIX@_N_SAMPLES; ++k) {
      const double *rows[4] = {result.q[k], result.qd[k], result.qdd[k], result.tau[k]};
      printf("%.17g", result.t[k]);
      for (m = 0; m < 4; ++m)
        for (j = 0; j < @PREFIX@_N_JOINTS; ++j) printf(",%.17g", rows[m][j]);
      printf("\n");
    }
  }
  printf("%.17g %d %.3f\n", result.duration_s, status, 1e3 * result.solve_time_s);
  return status;
}
