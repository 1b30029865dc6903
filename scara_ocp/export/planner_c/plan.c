/* plan: plan one pick and place with @prefix@_plan and print the result.
 *
 *   ./plan pick_x pick_y pick_z place_x place_y place_z lift payload [--csv] [--minimum-time]
 *          [--yaws PICK_YAW PLACE_YAW]
 *   ./plan TASK TASK ... [--minimum-time]   (each TASK those 8 numbers)
 *
 * m, m, kg. --yaws gives the tool yaw at the pick and at the place (rad; 'free' or nan
 * leaves one free) to @prefix@_plan_with_yaws; it takes one task. With --csv the
 * samples come first, one row per node, with units in the
 * header. --minimum-time stops after stage 1 (@prefix@_plan_minimum_time). The last line
 * is always "duration_s status solve_ms", duration_s nan when status is not 0 (there is
 * no plan; IPOPT's last iterate is not one). --help (or -h) prints the usage line, exit 0.
 * With --cycle FILE (a planner exported with --stops), it plans the whole cycle in FILE
 * with @prefix@_plan_cycle: a line "lift VALUE" (m), optionally "periodic 1" (an open
 * cycle without it), each at most once, and one line per stop "x y z dwell payload [yaw]"
 * (m, m, m, s, kg, and the stop's tool yaw in rad or 'free', free when left out); '#'
 * starts a comment. --csv then prints each leg's nodes with the
 * leg's index first. When the smoothing stage fails, the plan is stage 1's (status 0, as
 * in the library) and a line "plan: warning: ..." on stderr says why.
 * Several tasks (up to MAX_TASKS) are planned in turn with one plan memory,
 * @prefix@_plan_next: each from the previous one's optimum. One line per task,
 * "duration_s status solve_ms neighbour_start" (nan as above); the exit code is the first nonzero
 * status. --csv takes one task.
 * Exit code: the planner's status (@prefix@_planner.h: 0 ok, 1 invalid input, 2 unreachable,
 * ...); a command line that does not parse is invalid input, 1.
 */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "@prefix@_planner.h"

static const char *const JOINTS[@PREFIX@_N_JOINTS] = {@joint_names@};
static const char *const UNITS[4][@PREFIX@_N_JOINTS] = {
  {@position_units@}, {@velocity_units@}, {@acceleration_units@}, {@effort_units@}};

#define MAX_TASKS 64

static const char USAGE[] = "usage: plan pick_x pick_y pick_z place_x place_y place_z lift payload "
                            "[more tasks of 8 numbers] [--csv] [--minimum-time] "
                            "[--yaws PICK_YAW PLACE_YAW]   (m, m, kg; rad or 'free')"
#ifdef @PREFIX@_N_STOPS
                            "; or plan --cycle FILE [--csv] [--minimum-time]   (FILE: 'lift m', "
                            "'periodic 0|1', one 'x y z dwell payload [yaw]' line per stop)"
#endif
                            ;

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

/* The first column of a result line: the duration, s, of a plan; nan without one. */
static void print_duration(double duration_s, int status)
{
  if (status == @PREFIX@_PLAN_OK) printf("%.17g", duration_s);
  else printf("nan");
}

static void csv_header(int legs)
{
  static const char *const NAMES[4] = {"q", "qd", "qdd", "tau"};
  int m, j;
  printf("%st[s]", legs ? "leg," : "");
  for (m = 0; m < 4; ++m)
    for (j = 0; j < @PREFIX@_N_JOINTS; ++j) printf(",%s_%s[%s]", NAMES[m], JOINTS[j], UNITS[m][j]);
  printf("\n");
}

static void csv_row(const double *rows[4], double t)
{
  int m, j;
  printf("%.17g", t);
  for (m = 0; m < 4; ++m)
    for (j = 0; j < @PREFIX@_N_JOINTS; ++j) printf(",%.17g", rows[m][j]);
  printf("\n");
}

#ifdef @PREFIX@_N_STOPS
/* Read a cycle file (see the top of this file); 0, or -1 with a message naming the line. */
static int read_cycle(const char *path, double stops[][3], double yaws[], double dwell[],
                      double payload[], int *count, double *lift, int *periodic)
{
  char line[512];
  int number = 0, have_lift = 0, have_periodic = 0;
  FILE *file = fopen(path, "r");
  *count = 0;
  *periodic = 0;
  if (file == NULL) {
    fprintf(stderr, "plan: --cycle: cannot read '%s'\n", path);
    return -1;
  }
  while (fgets(line, sizeof line, file) != NULL) {
    char *text = line, *end, *hash = strchr(line, '#');
    double values[5], yaw;
    int k;
    ++number;
    if (hash != NULL) *hash = '\0';
    while (*text == ' ' || *text == '\t') ++text;
    if (*text == '\0' || *text == '\n' || *text == '\r') continue;
    strtod(text, &end);  /* a line that starts with a number (nan and inf too) is a stop */
    if (end == text && isalpha((unsigned char) *text)) {  /* a keyword: lift or periodic, once each */
      size_t length = strcspn(text, " \t\r\n");
      int is_lift = length == 4 && strncmp(text, "lift", 4) == 0;
      double value;
      if (!is_lift && !(length == 8 && strncmp(text, "periodic", 8) == 0)) {
        fprintf(stderr, "plan: %s line %d: unknown keyword '%.*s' (expected 'lift VALUE', "
                "'periodic 0|1' or 'x y z dwell payload [yaw]')\n", path, number, (int) length, text);
        fclose(file);
        return -1;
      }
      if (is_lift ? have_lift : have_periodic) {
        fprintf(stderr, "plan: %s line %d: a second '%s' line\n", path, number,
                is_lift ? "lift" : "periodic");
        fclose(file);
        return -1;
      }
      value = strtod(text + length, &end);
      while (*end == ' ' || *end == '\t' || *end == '\n' || *end == '\r') ++end;
      if (end == text + length || *end != '\0') {
        fprintf(stderr, "plan: %s line %d: expected '%s VALUE', got '%s'\n", path, number,
                is_lift ? "lift" : "periodic", strtok(text, "\r\n"));
        fclose(file);
        return -1;
      }
      if (is_lift) { *lift = value; have_lift = 1; }
      else { *periodic = (int) value == value ? (int) value : -1; have_periodic = 1; }
      continue;
    }
    for (k = 0; k < 5; ++k) {
      values[k] = strtod(text, &end);
      if (end == text) break;
      text = end;
    }
    while (*text == ' ' || *text == '\t') ++text;
    yaw = NAN;  /* an optional sixth column: the stop's yaw, rad, or 'free' */
    if (k == 5 && strncmp(text, "free", 4) == 0) text += 4;
    else if (k == 5 && *text != '\0' && *text != '\n' && *text != '\r') {
      yaw = strtod(text, &end);
      if (end == text) k = 0;
      text = end;
    }
    while (*text == ' ' || *text == '\t' || *text == '\n' || *text == '\r') ++text;
    if (k < 5 || *text != '\0') {
      fprintf(stderr, "plan: %s line %d: expected 'x y z dwell payload [yaw]' (m, m, m, s, kg, rad or 'free')\n", path, number);
      fclose(file);
      return -1;
    }
    if (*count == @PREFIX@_N_STOPS) {
      fprintf(stderr, "plan: %s line %d: expected %d stops (the planner was exported with --stops %d), got more\n",
              path, number, @PREFIX@_N_STOPS, @PREFIX@_N_STOPS);
      fclose(file);
      return -1;
    }
    for (k = 0; k < 3; ++k) stops[*count][k] = values[k];
    yaws[*count] = yaw;
    dwell[*count] = values[3];
    payload[*count] = values[4];
    ++*count;
  }
  fclose(file);
  if (!have_lift) {
    fprintf(stderr, "plan: %s: expected a line 'lift VALUE' (m)\n", path);
    return -1;
  }
  return 0;
}

static int run_cycle(const char *path, int csv, int fastest)
{
  static @prefix@_cycle_result result;
  double stops[@PREFIX@_N_STOPS][3], yaws[@PREFIX@_N_STOPS], dwell[@PREFIX@_N_STOPS], payload[@PREFIX@_N_STOPS];
  double lift = 0.0;
  int count = 0, periodic = 0, status, k, m;
  if (read_cycle(path, stops, yaws, dwell, payload, &count, &lift, &periodic) != 0) return 1;
  status = fastest ? @prefix@_plan_cycle_with_yaws_minimum_time((const double (*)[3]) stops, yaws, dwell, payload, count, lift, periodic, &result)
                   : @prefix@_plan_cycle_with_yaws((const double (*)[3]) stops, yaws, dwell, payload, count, lift, periodic, &result);
  if (status != @PREFIX@_PLAN_OK) {
    fprintf(stderr, "plan: %s: %s\n", @prefix@_plan_status_name(status), result.message);
  } else if (!fastest && !result.smoothed) {
    fprintf(stderr, "plan: warning: %s\n", result.message);
  }
  if (status == @PREFIX@_PLAN_OK && csv) {
    csv_header(1);
    for (k = 0; k < @PREFIX@_N_LEGS; ++k) {
      for (m = 0; m < @PREFIX@_LEG_SAMPLES; ++m) {
        const double *rows[4] = {result.q[k][m], result.qd[k][m], result.qdd[k][m], result.tau[k][m]};
        printf("%d,", k);
        csv_row(rows, result.t[k][m]);
      }
    }
  }
  print_duration(result.duration_s, status);
  printf(" %d %.3f\n", status, 1e3 * result.solve_time_s);
  return status;
}
#endif

/* Plan count tasks in turn with one plan memory (@prefix@_plan_next); a line each. */
static int run_tasks(const double *values, int count, int fastest)
{
  static @prefix@_plan_result result;
  @prefix@_plan_memory *memory = @prefix@_plan_memory_new();
  int k, status, first = @PREFIX@_PLAN_OK;
  if (memory == NULL) {
    fprintf(stderr, "plan: out of memory\n");
    return @PREFIX@_PLAN_OUT_OF_MEMORY;
  }
  for (k = 0; k < count; ++k) {
    const double *task = values + 8 * k;
    status = fastest ? @prefix@_plan_next_minimum_time(memory, task, task + 3, task[6], task[7], &result)
                     : @prefix@_plan_next(memory, task, task + 3, task[6], task[7], &result);
    if (status != @PREFIX@_PLAN_OK) {
      fprintf(stderr, "plan: task %d: %s: %s\n", k + 1, @prefix@_plan_status_name(status), result.message);
      if (first == @PREFIX@_PLAN_OK) first = status;
    } else if (!fastest && !result.smoothed) {
      fprintf(stderr, "plan: task %d: warning: %s\n", k + 1, result.message);
    }
    print_duration(result.duration_s, status);
    printf(" %d %.3f %d\n", status, 1e3 * result.solve_time_s, result.neighbour_start);
  }
  @prefix@_plan_memory_free(memory);
  return first;
}

int main(int argc, char **argv)
{
  const char *cycle = NULL;
  static const char *const FIELDS[8] = {"pick_x", "pick_y", "pick_z", "place_x", "place_y",
                                        "place_z", "lift", "payload"};
  static @prefix@_plan_result result;
  static const char *positional[8 * MAX_TASKS];
  static double values[8 * MAX_TASKS];
  double yaws[2] = {NAN, NAN};
  int csv = 0, fastest = 0, given = 0, with_yaws = 0, k, status;
  for (k = 1; k < argc; ++k) {
    if (strcmp(argv[k], "--help") == 0 || strcmp(argv[k], "-h") == 0) {
      printf("%s\n", USAGE);
      return 0;
    } else if (strcmp(argv[k], "--csv") == 0) {
      csv = 1;
    } else if (strcmp(argv[k], "--minimum-time") == 0) {
      fastest = 1;
    } else if (strcmp(argv[k], "--yaws") == 0) {
      static const char *const YAWS[2] = {"--yaws: pick_yaw", "--yaws: place_yaw"};
      int end;
      if (k + 2 >= argc || strncmp(argv[k + 1], "--", 2) == 0 || strncmp(argv[k + 2], "--", 2) == 0) {
        fprintf(stderr, "plan: --yaws: expected two angles (rad, or 'free') (%s)\n", USAGE);
        return 1;
      }
      if (with_yaws) {
        fprintf(stderr, "plan: --yaws given twice\n");
        return 1;
      }
      for (end = 0; end < 2; ++end) {
        ++k;
        if (strcmp(argv[k], "free") == 0) yaws[end] = NAN;
        else if (number(argv[k], YAWS[end], &yaws[end]) != 0) return 1;
      }
      with_yaws = 1;
#ifdef @PREFIX@_N_STOPS
    } else if (strcmp(argv[k], "--cycle") == 0) {
      if (k + 1 == argc) {
        fprintf(stderr, "plan: --cycle: expected a file name (%s)\n", USAGE);
        return 1;
      }
      if (cycle != NULL) {
        fprintf(stderr, "plan: --cycle given twice ('%s' and '%s')\n", cycle, argv[k + 1]);
        return 1;
      }
      cycle = argv[++k];
#endif
    } else if (strncmp(argv[k], "--", 2) == 0) {
      fprintf(stderr, "plan: unknown option '%s' (%s)\n", argv[k], USAGE);
      return 1;
    } else if (given < 8 * MAX_TASKS) {
      positional[given++] = argv[k];
    } else {
      fprintf(stderr, "plan: expected at most %d tasks of 8 numbers, got more ('%s')\n",
              MAX_TASKS, argv[k]);
      return 1;
    }
  }
  if (with_yaws && cycle != NULL) {
    fprintf(stderr, "plan: --yaws takes one task, not a cycle (give the stops' yaws in the cycle file)\n");
    return 1;
  }
  if (cycle != NULL && given > 0) {
    fprintf(stderr, "plan: --cycle takes no numbers on the command line, got '%s'\n",
            positional[0]);
    return 1;
  }
  for (k = 0; k < given; ++k) {
    char field[48];
    if (given > 8) snprintf(field, sizeof field, "task %d: %s", k / 8 + 1, FIELDS[k % 8]);
    else snprintf(field, sizeof field, "%s", FIELDS[k]);
    if (number(positional[k], field, &values[k]) != 0) return 1;
  }
#ifdef @PREFIX@_N_STOPS
  if (cycle != NULL) return run_cycle(cycle, csv, fastest);
#endif
  if (given < 8) {
    fprintf(stderr, "plan: expected 8 numbers, got %d (%s)\n", given, USAGE);
    return 1;
  }
  if (given % 8 != 0) {
    fprintf(stderr, "plan: expected 8 numbers per task, got %d tasks and %d more (%s)\n",
            given / 8, given % 8, USAGE);
    return 1;
  }
  if (given > 8) {
    if (with_yaws) {
      fprintf(stderr, "plan: --yaws takes one task, got %d (successive picks with yaws: "
              "@prefix@_plan_next_with_yaws in C)\n", given / 8);
      return 1;
    }
    if (csv) {
      fprintf(stderr, "plan: --csv takes one task, got %d\n", given / 8);
      return 1;
    }
    return run_tasks(values, given / 8, fastest);
  }
  status = fastest ? @prefix@_plan_with_yaws_minimum_time(values, values + 3, yaws, values[6], values[7], &result)
                   : @prefix@_plan_with_yaws(values, values + 3, yaws, values[6], values[7], &result);
  if (status != @PREFIX@_PLAN_OK) {
    fprintf(stderr, "plan: %s: %s\n", @prefix@_plan_status_name(status), result.message);
  } else if (!fastest && !result.smoothed) {
    fprintf(stderr, "plan: warning: %s\n", result.message);
  }
  if (status == @PREFIX@_PLAN_OK && csv) {
    csv_header(0);
    for (k = 0; k < @PREFIX@_N_SAMPLES; ++k) {
      const double *rows[4] = {result.q[k], result.qd[k], result.qdd[k], result.tau[k]};
      csv_row(rows, result.t[k]);
    }
  }
  print_duration(result.duration_s, status);
  printf(" %d %.3f\n", status, 1e3 * result.solve_time_s);
  return status;
}
