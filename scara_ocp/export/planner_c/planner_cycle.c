/* ------------------------------------------------------------------ whole cycles
 *
 * Part of @prefix@_planner.c (scara_ocp/export/planner_c/planner_cycle.c, written in when
 * the planner is exported with --stops). The steps are those of the Python library for a
 * StopSequence:
 *   1. check the stops (as scara_ocp.Stop and StopSequence do);
 *   2. every leg's via points on one elbow branch (StopSequence.waypoints: a leg starts in
 *      the configuration the previous one arrived in, with its yaw; periodic: the last
 *      configuration must be the first);
 *   3. each leg's poly4567 baseline with its own payload (baselines/legs.plan_legs);
 *   4. each leg's bounds and parameters, affine in its task's features, the rows the
 *      coupling replaces freed (cycle.stack_legs), and the coupling rows' bounds;
 *   5. IPOPT on the stacked NLP (@prefix@_cycle_nlp.c), then the smoothing stage over the
 *      cycle (@prefix@_cycle_smooth_nlp.c) from the stage-1 optimum, each leg's end yaws
 *      those of stage 1 (solve.py's _smooth, cycle.smoothing_end_yaws).
 */

#include "@prefix@_cycle_nlp.h"
#include "@prefix@_cycle_smooth_nlp.h"

int @prefix@_plan_cycle_solver_return_status(int memory);
int @prefix@_plan_cycle_smooth_solver_return_status(int memory);
void @prefix@_plan_cycle_solver_set_warm(int memory, int warm);
void @prefix@_plan_cycle_smooth_solver_set_warm(int memory, int warm);

static const struct solver CYCLE_STAGE_ONE = {
  @prefix@_plan_cycle_solver, @prefix@_plan_cycle_solver_checkout,
  @prefix@_plan_cycle_solver_release, @prefix@_plan_cycle_solver_return_status,
  @prefix@_plan_cycle_solver_set_warm};
static const struct solver CYCLE_SMOOTHING = {
  @prefix@_plan_cycle_smooth_solver, @prefix@_plan_cycle_smooth_solver_checkout,
  @prefix@_plan_cycle_smooth_solver_release, @prefix@_plan_cycle_smooth_solver_return_status,
  @prefix@_plan_cycle_smooth_solver_set_warm};

#define NL LEG_INTERVALS

/* The stacked NLP's numbers: every leg's in turn, then the coupling rows. */
struct cycle_problem {
  double time_scale[CYCLE_LEGS];
  double lbx[CYCLE_VARIABLES], ubx[CYCLE_VARIABLES], w0[CYCLE_VARIABLES];
  double lbg[CYCLE_ROWS_MAX], ubg[CYCLE_ROWS_MAX], p[CYCLE_LEGS * N_PARAMETERS];
  double waypoints[3 * CYCLE_LEGS + 1][NJ];
};

#ifdef __GNUC__
__attribute__((format(printf, 3, 4)))
#endif
static void say_cycle(@prefix@_cycle_result *out, int status, const char *format, ...)
{
  va_list values;
  out->status = status;
  va_start(values, format);
  vsnprintf(out->message, sizeof out->message, format, values);
  va_end(values);
}

/* Stop and StopSequence's checks, in their order; 0, or -1 with out's status set. */
static int check_cycle(const double stops[][3], const double *stop_yaws, const double dwell_s[],
                       const double payload_kg[], int n_stops, double lift, int periodic,
                       struct work *work, @prefix@_cycle_result *out)
{
  char a[32], b[32], c[32], d[32], e[32], f[32];
  int k, m;
  if (stops == NULL || dwell_s == NULL || payload_kg == NULL) {
    say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "stops, dwell_s, payload_kg: expected three arrays of n_stops entries, got NULL");
    return -1;
  }
  if (n_stops != CYCLE_STOPS) {
    say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "n_stops: expected %d (the planner was exported with --stops %d), got %d",
              CYCLE_STOPS, CYCLE_STOPS, n_stops);
    return -1;
  }
#if KEEP_OUT_ZONES > 0
  /* StopSequence checks its zones first */
  if (points_clear(work, stops, n_stops, NULL, out->message, sizeof out->message) != 0) {
    out->status = @PREFIX@_PLAN_INVALID_INPUT;
    return -1;
  }
#else
  (void) work;
#endif
  for (k = 0; k < n_stops; ++k) {
    for (m = 0; m < 3; ++m) {
      if (!isfinite(stops[k][m])) {
        say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "stops[%d]: expected 3 finite coordinates (m), got (%s, %s, %s)", k,
                  shortest(stops[k][0], a), shortest(stops[k][1], b), shortest(stops[k][2], c));
        return -1;
      }
    }
    if (stop_yaws != NULL && isinf(stop_yaws[k])) {  /* NaN: free */
      say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "stop_yaws[%d]: expected an angle (rad) or NaN (free), got %s", k,
                shortest(stop_yaws[k], a));
      return -1;
    }
    if (!(isfinite(dwell_s[k]) && dwell_s[k] >= 0.0)) {
      say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "dwell_s[%d]: expected a time >= 0 s, got %s", k, shortest(dwell_s[k], a));
      return -1;
    }
    if (!(isfinite(payload_kg[k]) && payload_kg[k] >= 0.0)) {
      say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "payload_kg[%d]: expected a mass >= 0 kg, got %s", k, shortest(payload_kg[k], a));
      return -1;
    }
  }
  if (periodic != 0 && periodic != 1) {
    say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "periodic: expected 0 or 1, got %d", periodic);
    return -1;
  }
  if (periodic) {
    if (stop_yaws != NULL && !(isnan(stop_yaws[0]) ? isnan(stop_yaws[n_stops - 1])
                                                   : stop_yaws[n_stops - 1] == stop_yaws[0])) {
      say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "periodic: expected the last stop's yaw to equal the first's, got %s and %s",
                shortest(stop_yaws[n_stops - 1], a), shortest(stop_yaws[0], b));
      return -1;
    }
    for (m = 0; m < 3; ++m) {
      if (!(fabs(stops[n_stops - 1][m] - stops[0][m]) <= PERIODIC_ATOL + PERIODIC_RTOL * fabs(stops[0][m]))) {
        say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "periodic: expected the last stop to equal the first, got (%s, %s, %s) and (%s, %s, %s)",
                  shortest(stops[n_stops - 1][0], a), shortest(stops[n_stops - 1][1], b), shortest(stops[n_stops - 1][2], c),
                  shortest(stops[0][0], d), shortest(stops[0][1], e), shortest(stops[0][2], f));
        return -1;
      }
    }
  }
  if (!(isfinite(lift) && lift > 0.0)) {
    say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "lift: expected a positive height (m), got %s", shortest(lift, a));
    return -1;
  }
  for (k = 0; k + 1 < n_stops; ++k) {
    if (fabs(stops[k][0] - stops[k + 1][0]) <= 1e-6 + 1e-5 * fabs(stops[k + 1][0])
        && fabs(stops[k][1] - stops[k + 1][1]) <= 1e-6 + 1e-5 * fabs(stops[k + 1][1])) {
      say_cycle(out, @PREFIX@_PLAN_INVALID_INPUT, "stops[%d], stops[%d]: expected different horizontal positions, got (%s, %s) and (%s, %s)",
                k, k + 1, shortest(stops[k][0], a), shortest(stops[k][1], b),
                shortest(stops[k + 1][0], c), shortest(stops[k + 1][1], d));
      return -1;
    }
  }
  for (k = 0; k < n_stops; ++k) {
    if (stops[k][2] < FLOOR_Z) {
      say_cycle(out, @PREFIX@_PLAN_UNREACHABLE, "stops[%d]: z = %s m is below the floor (z = %s m)", k,
                shortest(stops[k][2], a), shortest(FLOOR_Z, b));
      return -1;
    }
  }
  return 0;
}

/* The four via points of leg k (stop k to stop k + 1). */
static void leg_points(const double stops[][3], int k, double lift, double points[4][3])
{
  int m;
  for (m = 0; m < 3; ++m) {
    points[0][m] = points[1][m] = stops[k][m];
    points[2][m] = points[3][m] = stops[k + 1][m];
  }
  points[1][2] = points[2][2] = fmax(stops[k][2], stops[k + 1][2]) + lift;
}

/* A periodic cycle that arrives back at stops[0] in another configuration (a code of
 * cycle_waypoints_on_branch, past every via point's). */
#define NOT_PERIODIC (1 + CYCLE_STOPS + 4 * CYCLE_LEGS)

/* StopSequence._waypoints on one branch: 0, or 1 + the stop out of reach (at most
 * CYCLE_STOPS), or 1 + CYCLE_STOPS + 4 leg + the via point of a leg out of reach, or
 * NOT_PERIODIC. As in the library, a periodic cycle's return is checked on each branch
 * (the other branch may still close it). */
static int cycle_waypoints_on_branch(const double stops[][3], const double *stop_yaws, double lift,
                                     int branch, int periodic, double waypoints[][NJ])
{
  double q[NJ], points[4][3], leg[4][NJ];
  int k, j, failed;
  for (k = 0; k < CYCLE_STOPS; ++k) {
    int given = stop_yaws != NULL && !isnan(stop_yaws[k]);
    if (inverse_kinematics(stops[k], given, given ? stop_yaws[k] : 0.0, branch, q) != 0) return 1 + k;
  }
  for (k = 0; k < CYCLE_LEGS; ++k) {
    leg_points(stops, k, lift, points);
    failed = waypoints_on_branch((const double (*)[3]) points, branch, k > 0 ? waypoints[3 * k] : NULL,
                                 stop_yaws != NULL ? stop_yaws + k : NULL, leg);
    if (failed != 0) return 1 + CYCLE_STOPS + 4 * k + (failed - 1);
    memcpy(waypoints[3 * k], leg, sizeof leg);
  }
  if (periodic) {
    double *last = waypoints[3 * CYCLE_LEGS], *first = waypoints[0];
    for (j = 0; j < NJ; ++j)
      if (!(fabs(last[j] - first[j]) <= PERIODIC_ATOL + PERIODIC_RTOL * fabs(first[j])))
        return NOT_PERIODIC;
    memcpy(last, first, sizeof waypoints[0]);
  }
  return 0;
}

/* Steps 2-3: the waypoints and each leg's baseline durations; 0, or -1 with out set. */
static int cycle_baseline(const double stops[][3], const double *stop_yaws, const double payload_kg[],
                          double lift, int periodic, struct cycle_problem *problem,
                          double segments[][3], struct work *work, @prefix@_cycle_result *out)
{
  char zone_message[200] = "";
  int found = -1, branch, k;
  for (branch = 1; branch >= -1 && found != 0; branch -= 2) {
    int failed = cycle_waypoints_on_branch(stops, stop_yaws, lift, branch, periodic, problem->waypoints);
#if KEEP_OUT_ZONES > 0
    for (k = 0; failed == 0 && k < CYCLE_STOPS; ++k) {
      char attempt[200], label[32];
      snprintf(label, sizeof label, "stops[%d]", k);
      if (body_clear(work, problem->waypoints[3 * k], label, attempt, sizeof attempt) != 0) {
        failed = -1;  /* a zone holds the body at a stop on this branch */
        if (found == -1) memcpy(zone_message, attempt, sizeof attempt);
      }
    }
#endif
    if (failed == 0) found = 0;
    else if (found == -1) found = failed == -1 ? -2 : failed;  /* report the +1 branch's failure, as the library */
  }
  if (found == -2) {
    say_cycle(out, @PREFIX@_PLAN_UNREACHABLE, "%s", zone_message);
    return -1;
  }
  if (found == NOT_PERIODIC) {
    say_cycle(out, @PREFIX@_PLAN_UNREACHABLE, "periodic: the cycle arrives back at stops[0] in another configuration");
    return -1;
  }
  if (found != 0) {
    char where[48];
    int stop = found - 1, point = 0;
    if (stop >= CYCLE_STOPS) {
      point = (stop - CYCLE_STOPS) % 4;
      stop = (stop - CYCLE_STOPS) / 4 + (point >= 2);
    }
    snprintf(where, sizeof where, point == 1 || point == 2 ? "above stops[%d] (lift)" : "stops[%d]", stop);
    say_cycle(out, @PREFIX@_PLAN_UNREACHABLE, "%s: out of reach, or needs a joint beyond its range, on either elbow branch%s", where,
              stop_yaws != NULL && !isnan(stop_yaws[stop]) ? " with the given yaw" : "");
    return -1;
  }
  for (k = 0; k < CYCLE_LEGS; ++k) {
    @prefix@_plan_result *scratch = malloc(sizeof *scratch);
    int failed;
    if (scratch == NULL) {
      say_cycle(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory");
      return -1;
    }
    scratch->message[0] = '\0';
    failed = segment_durations((const double (*)[NJ]) (problem->waypoints + 3 * k), payload_kg[k], work, segments[k], scratch);
    if (failed != 0)
      say_cycle(out, scratch->status, "leg %d (stops[%d] to stops[%d]): %s", k, k, k + 1, scratch->message);
    free(scratch);
    if (failed != 0) return -1;
  }
  return 0;
}

static const struct override_table LEG_GIVEN_YAW[2] = {
  {LEG_GIVEN_PICK_YAW, LEG_GIVEN_PICK_YAW_COUNT, LEG_GIVEN_PICK_YAW_TERMS, LEG_GIVEN_PICK_YAW_TERM_COUNT},
  {LEG_GIVEN_PLACE_YAW, LEG_GIVEN_PLACE_YAW_COUNT, LEG_GIVEN_PLACE_YAW_TERMS, LEG_GIVEN_PLACE_YAW_TERM_COUNT}};

/* Step 4 for leg k of one stage: its numbers from its task's features, the rows the
 * coupling replaces freed; stage 1's given stop yaws (stop_yaws NULL, or NaN where free)
 * fix its yaw states and free the yaw rows the coupling makes redundant. */
static void leg_numbers(int smoothing, int k, int periodic, const double *features,
                        const double *stop_yaws, struct cycle_problem *problem)
{
  double *lbx = problem->lbx + k * LEG_VARIABLES, *ubx = problem->ubx + k * LEG_VARIABLES;
  double *p = problem->p + k * N_PARAMETERS;
  int rows = smoothing ? CYCLE_SMOOTH_LEG_ROWS : CYCLE_LEG_ROWS, m;
  double *lbg = problem->lbg + k * rows, *ubg = problem->ubg + k * rows;
  if (!smoothing) {
    affine(LEG_LBX_CONSTANT, LEG_LBX_TERMS, LEG_LBX_TERM_COUNT, LEG_VARIABLES, features, lbx);
    affine(LEG_UBX_CONSTANT, LEG_UBX_TERMS, LEG_UBX_TERM_COUNT, LEG_VARIABLES, features, ubx);
    affine(LEG_LBG_CONSTANT, LEG_LBG_TERMS, LEG_LBG_TERM_COUNT, CYCLE_LEG_BASE_ROWS, features, lbg);
    affine(LEG_UBG_CONSTANT, LEG_UBG_TERMS, LEG_UBG_TERM_COUNT, CYCLE_LEG_BASE_ROWS, features, ubg);
    keep_out_bounds(CYCLE_LEG_BASE_ROWS, rows, lbg, ubg);
    affine(LEG_P_CONSTANT, LEG_P_TERMS, LEG_P_TERM_COUNT, N_PARAMETERS, features, p);
    for (m = 0; m < CYCLE_FREED_COUNT; ++m) {
      if (CYCLE_FREED[m][0] == k && (!CYCLE_FREED[m][2] || periodic)) {
        lbg[CYCLE_FREED[m][1]] = -INFINITY;
        ubg[CYCLE_FREED[m][1]] = INFINITY;
      }
    }
    if (stop_yaws != NULL) {
      double *const vectors[5] = {lbx, ubx, lbg, ubg, p};
      for (m = 0; m < 2; ++m)
        if (!isnan(stop_yaws[k + m])) apply_override(&LEG_GIVEN_YAW[m], features, vectors);
      for (m = 0; m < CYCLE_YAW_FREED_COUNT; ++m) {
        if (CYCLE_YAW_FREED[m][0] == k && !isnan(stop_yaws[CYCLE_YAW_FREED[m][2]])
            && (!CYCLE_YAW_FREED[m][3] || periodic)) {
          lbg[CYCLE_YAW_FREED[m][1]] = -INFINITY;
          ubg[CYCLE_YAW_FREED[m][1]] = INFINITY;
        }
      }
    }
  } else {
    affine(LEG_SMOOTH_LBX_CONSTANT, LEG_SMOOTH_LBX_TERMS, LEG_SMOOTH_LBX_TERM_COUNT, LEG_VARIABLES, features, lbx);
    affine(LEG_SMOOTH_UBX_CONSTANT, LEG_SMOOTH_UBX_TERMS, LEG_SMOOTH_UBX_TERM_COUNT, LEG_VARIABLES, features, ubx);
    affine(LEG_SMOOTH_LBG_CONSTANT, LEG_SMOOTH_LBG_TERMS, LEG_SMOOTH_LBG_TERM_COUNT, CYCLE_SMOOTH_LEG_BASE_ROWS, features, lbg);
    affine(LEG_SMOOTH_UBG_CONSTANT, LEG_SMOOTH_UBG_TERMS, LEG_SMOOTH_UBG_TERM_COUNT, CYCLE_SMOOTH_LEG_BASE_ROWS, features, ubg);
    keep_out_bounds(CYCLE_SMOOTH_LEG_BASE_ROWS, rows, lbg, ubg);
    affine(LEG_SMOOTH_P_CONSTANT, LEG_SMOOTH_P_TERMS, LEG_SMOOTH_P_TERM_COUNT, N_PARAMETERS, features, p);
    for (m = 0; m < CYCLE_SMOOTH_FREED_COUNT; ++m) {
      if (CYCLE_SMOOTH_FREED[m][0] == k && (!CYCLE_SMOOTH_FREED[m][2] || periodic)) {
        lbg[CYCLE_SMOOTH_FREED[m][1]] = -INFINITY;
        ubg[CYCLE_SMOOTH_FREED[m][1]] = INFINITY;
      }
    }
  }
}

/* The coupling rows' bounds after the legs' rows; the periodic ones free in an open cycle. */
static int coupling_numbers(int smoothing, int periodic, struct cycle_problem *problem)
{
  int legs_rows = CYCLE_LEGS * (smoothing ? CYCLE_SMOOTH_LEG_ROWS : CYCLE_LEG_ROWS);
  int count = smoothing ? CYCLE_SMOOTH_COUPLING_ROWS : CYCLE_COUPLING_ROWS;
  int first = smoothing ? CYCLE_SMOOTH_PERIODIC_FIRST : CYCLE_PERIODIC_FIRST;
  int periodic_rows = smoothing ? CYCLE_SMOOTH_PERIODIC_COUNT : CYCLE_PERIODIC_COUNT, m;
  for (m = 0; m < count; ++m) {
    problem->lbg[legs_rows + m] = smoothing ? CYCLE_SMOOTH_COUPLING_LBG[m] : CYCLE_COUPLING_LBG[m];
    problem->ubg[legs_rows + m] = smoothing ? CYCLE_SMOOTH_COUPLING_UBG[m] : CYCLE_COUPLING_UBG[m];
    if (!periodic && m >= first && m < first + periodic_rows) {
      problem->lbg[legs_rows + m] = -INFINITY;
      problem->ubg[legs_rows + m] = INFINITY;
    }
  }
  return legs_rows + count;
}

static void leg_features(const double stops[][3], int k, double lift, double payload,
                         double time_scale, const double *yaws, double *features)
{
  task_features(stops[k], stops[k + 1], lift, payload, time_scale, yaws, features);
}

static void leg_view(struct cycle_problem *problem, int k, struct stage_view *view)
{
  view->intervals = NL;
  view->time_scale = problem->time_scale[k];
  view->p = problem->p + k * N_PARAMETERS;
  view->lbx = problem->lbx + k * LEG_VARIABLES;
  view->ubx = problem->ubx + k * LEG_VARIABLES;
  view->w0 = problem->w0 + k * LEG_VARIABLES;
}

#if KEEP_OUT_ZONES > 0
/* motion_clear for a cycle: every leg on the resampling of the whole cycle (its dwells
 * are rests at the legs' end nodes, which the rows hold). 0, or -1 with the line of the
 * least clear leg that enters a zone in message. */
static int cycle_motion_clear(struct work *work, const @prefix@_cycle_result *out, char *message,
                              size_t size)
{
  struct least_clearance least = {INFINITY, 0.0, 0, 0, 0};
  char line[200];
  int k, leg = 0;
  for (k = 0; k < CYCLE_LEGS; ++k) {
    double before = least.clearance;
    resampled_clearance(work, out->t[k], (const double (*)[NJ]) out->q[k],
                        (const double (*)[NJ]) out->qd[k], (const double (*)[NJ]) out->qdd[k],
                        (const double (*)[NJ]) out->jerk[k], NL, out->duration_s, &least);
    if (least.clearance < before) leg = k;
  }
  if (least.clearance >= 0.0) return 0;
  crossing_message(&least, out->t[leg], line, sizeof line);
  snprintf(message, size, "leg %d %s", leg, line);
  return -1;
}
#endif

/* Each leg's nodes of a solution into out, t in cycle time; the durations and arrivals. */
static void cycle_unpack(const double *x, const struct cycle_problem *problem,
                         const double payload_kg[], const double dwell_s[], struct work *work,
                         @prefix@_cycle_result *out)
{
  double clock = 0.0;
  int k, m;
  for (k = 0; k < CYCLE_LEGS; ++k) {
    struct nodes nodes;
    nodes.phase_durations = out->phase_durations_s[k];
    nodes.t = out->t[k];
    nodes.q = out->q[k]; nodes.qd = out->qd[k]; nodes.qdd = out->qdd[k];
    nodes.tau = out->tau[k]; nodes.jerk = out->jerk[k];
    unpack_nodes(x + k * LEG_VARIABLES, LEG_PHASES, problem->time_scale[k],
                 problem->p + k * N_PARAMETERS, payload_kg[k], work, &nodes);
    out->leg_durations_s[k] = out->t[k][NL];
    out->arrival_times_s[k] = clock;
    clock += dwell_s[k];
    for (m = 0; m <= NL; ++m) out->t[k][m] += clock;
    clock += out->leg_durations_s[k];
  }
  out->arrival_times_s[CYCLE_LEGS] = clock;
  out->duration_s = clock + dwell_s[CYCLE_LEGS];
}

static int plan_cycle(const double stops[][3], const double *stop_yaws, const double dwell_s[],
                      const double payload_kg[], int n_stops, double lift, int periodic, int smooth,
                      @prefix@_cycle_result *out)
{
  static const work_size CYCLE_SIZES[2] = {@prefix@_plan_cycle_solver_work, @prefix@_plan_cycle_smooth_solver_work};
  struct cycle_problem *problem;
  struct work work = {0, 0, 0, 0};
  struct outcome outcome;
  struct nlp_numbers numbers;
  struct stage_view view;
  double *x = NULL, *g = NULL, segments[CYCLE_LEGS][3], features[N_SMOOTHING_FEATURES];
  double t[NL + 1], q[NL + 1][NJ], qd[NL + 1][NJ], qdd[NL + 1][NJ], starts[4], yaws[2], targets[2];
  int k, m, stage;
#if KEEP_OUT_ZONES > 0
  @prefix@_cycle_result *fastest;  /* stage 1's cycle, kept while stage 2's motion is checked */
  char crossing[200];
#endif
  if (out == NULL) return @PREFIX@_PLAN_INVALID_INPUT;
  memset(out, 0, sizeof *out);
#if KEEP_OUT_ZONES > 0
  fastest = malloc(sizeof *fastest);
  if (fastest == NULL) {
    say_cycle(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory");
    return out->status;
  }
#endif
  problem = malloc(sizeof *problem);
  x = malloc(sizeof(double) * CYCLE_VARIABLES);
  g = malloc(sizeof(double) * CYCLE_ROWS_MAX);
  if (problem == NULL || x == NULL || g == NULL || work_alloc(&work, CYCLE_SIZES, 2) != 0) {
    say_cycle(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory");
    goto done;
  }
  if (check_cycle(stops, stop_yaws, dwell_s, payload_kg, n_stops, lift, periodic, &work, out) != 0) goto done;
  memcpy(out->dwells_s, dwell_s, sizeof out->dwells_s);
  if (cycle_baseline(stops, stop_yaws, payload_kg, lift, periodic, problem, segments, &work, out) != 0) goto done;
  /* Stage 1: each leg's baseline on its grid (cycle.build_cycle's guess). */
  out->guess_duration_s = 0.0;
  for (k = 0; k < CYCLE_STOPS; ++k) out->guess_duration_s += dwell_s[k];
  for (k = 0; k < CYCLE_LEGS; ++k) {
    const double (*legs)[NJ] = (const double (*)[NJ]) (problem->waypoints + 3 * k);
    problem->time_scale[k] = segments[k][0] + segments[k][1] + segments[k][2];
    out->guess_duration_s += problem->time_scale[k];
    /* A given stop yaw is the leg's end yaw target from its first configuration (cycle.build_cycle). */
    targets[0] = targets[1] = NAN;
    if (stop_yaws != NULL) end_yaw_targets(stop_yaws + k, legs[0], targets);
    for (m = 0; m < 2; ++m) yaws[m] = isnan(targets[m]) ? 0.0 : targets[m];
    leg_features(stops, k, lift, payload_kg[k], problem->time_scale[k], yaws, features);
    leg_numbers(0, k, periodic, features, stop_yaws, problem);
    node_times_on(LEG_PHASES, segments[k], t);
    starts[0] = 0.0;
    for (m = 0; m < 3; ++m) starts[m + 1] = starts[m] + segments[k][m];
    for (m = 0; m <= NL; ++m) {
      int segment = 0;
      while (segment < 2 && starts[segment + 1] <= t[m]) ++segment;
      polynomial(legs[segment], legs[segment + 1], segments[k][segment], t[m] - starts[segment],
                 q[m], qd[m], qdd[m]);
    }
    yaws[0] = isnan(targets[0]) ? tool_yaw(q[0]) : targets[0];
    yaws[1] = isnan(targets[1]) ? tool_yaw(q[NL]) : targets[1];
    leg_view(problem, k, &view);
    pack_nodes(&view, t, (const double (*)[NJ]) q, (const double (*)[NJ]) qd,
               (const double (*)[NJ]) qdd, segments[k], yaws, payload_kg[k], &work);
  }
  numbers.w0 = problem->w0; numbers.p = problem->p;
  numbers.lbx = problem->lbx; numbers.ubx = problem->ubx;
  numbers.lbg = problem->lbg; numbers.ubg = problem->ubg;
  numbers.multipliers = NULL;
  for (stage = 0; stage < 2; ++stage) {
    numbers.rows = coupling_numbers(stage, periodic, problem);
    solve_numbers(stage == 0 ? &CYCLE_STAGE_ONE : &CYCLE_SMOOTHING, &numbers, &work, x, g, &outcome);
    out->solve_time_s += outcome.seconds;
    if (stage == 0) {
      out->solver_return_status = outcome.ipopt;
      out->max_constraint_violation = outcome.violation;
      out->cost = outcome.cost;
      if (!outcome.evaluated) {
        say_cycle(out, outcome.status, "%s", outcome.message);
        goto done;
      }
      cycle_unpack(x, problem, payload_kg, dwell_s, &work, out);
      out->minimum_time_s = out->duration_s;
      if (outcome.status != @PREFIX@_PLAN_OK) {
        say_cycle(out, outcome.status, "%s", outcome.message);
        goto done;
      }
#if KEEP_OUT_ZONES > 0
      if (cycle_motion_clear(&work, out, crossing, sizeof crossing) != 0) {
        /* As the library: a motion through a zone is not a plan (the rows hold at the nodes). */
        say_cycle(out, @PREFIX@_PLAN_CROSSES_ZONE, "the motion's %s", crossing);
        goto done;
      }
#endif
      say_cycle(out, @PREFIX@_PLAN_OK, "IPOPT converged over %d legs: minimum cycle time %.6g s", CYCLE_LEGS, out->minimum_time_s);
      if (!smooth) goto done;
      /* The smoothing stage's legs from stage 1's: their durations the time scales, their
       * end yaws fixed, the guess the stage-1 motion on the same grids. */
      for (k = 0; k < CYCLE_LEGS; ++k) {
        double h;
        memcpy(q, out->q[k], sizeof q);
        memcpy(qd, out->qd[k], sizeof qd);
        memcpy(qdd, out->qdd[k], sizeof qdd);
        node_times_on(LEG_PHASES, out->phase_durations_s[k], t);
        h = t[NL] - t[NL - 1];
        last_cubic_end(out->q[k][NL - 1], out->qd[k][NL - 1], out->qdd[k][NL - 1], out->jerk[k][NL - 1],
                       h, q[NL], qd[NL], qdd[NL]);
        problem->time_scale[k] = out->leg_durations_s[k];
        yaws[0] = tool_yaw(q[0]);
        yaws[1] = tool_yaw(q[NL]);
        leg_features(stops, k, lift, payload_kg[k], problem->time_scale[k], yaws, features);
        leg_numbers(1, k, periodic, features, NULL, problem);
        leg_view(problem, k, &view);
        pack_nodes(&view, t, (const double (*)[NJ]) q, (const double (*)[NJ]) qd,
                   (const double (*)[NJ]) qdd, out->phase_durations_s[k], yaws, payload_kg[k], &work);
      }
    } else {
      out->smoothing_status = outcome.status;
      out->smoothing_return_status = outcome.ipopt;
      if (outcome.status != @PREFIX@_PLAN_OK) {
        /* As the library: the fastest cycle is kept, and the message says why. */
        say_cycle(out, @PREFIX@_PLAN_OK, "minimum cycle time %.6g s; the smoothing stage failed (%s: %s), kept the fastest",
                  out->minimum_time_s, @prefix@_plan_status_name(outcome.status), outcome.message);
        goto done;
      }
#if KEEP_OUT_ZONES > 0
      memcpy(fastest, out, sizeof *fastest);
#endif
      cycle_unpack(x, problem, payload_kg, dwell_s, &work, out);
#if KEEP_OUT_ZONES > 0
      if (cycle_motion_clear(&work, out, crossing, sizeof crossing) != 0) {
        /* As a failed smoothing stage: the fastest cycle is kept, and the message says why. */
        memcpy(out, fastest, sizeof *out);
        out->smoothing_status = @PREFIX@_PLAN_CROSSES_ZONE;
        say_cycle(out, @PREFIX@_PLAN_OK, "minimum cycle time %.6g s; the smoothed motion's %.120s, kept the fastest",
                  out->minimum_time_s, crossing);
        goto done;
      }
#endif
      out->smoothed = 1;
      out->max_constraint_violation = outcome.violation;
      out->smoothing_cost = outcome.cost;
      say_cycle(out, @PREFIX@_PLAN_OK, "minimum cycle time %.6g s; smoothed within %.3g %% of the motion to %.6g s",
                out->minimum_time_s, 100.0 * TIME_SLACK, out->duration_s);
    }
  }
done:
  work_free(&work);
  free(problem);
  free(x);
  free(g);
#if KEEP_OUT_ZONES > 0
  free(fastest);
#endif
  return out->status;
}

#undef NL

int @prefix@_plan_cycle(const double stops[][3], const double dwell_s[], const double payload_kg[],
                        int n_stops, double lift, int periodic, @prefix@_cycle_result *result)
{
  return plan_cycle(stops, NULL, dwell_s, payload_kg, n_stops, lift, periodic, 1, result);
}

int @prefix@_plan_cycle_minimum_time(const double stops[][3], const double dwell_s[],
                                     const double payload_kg[], int n_stops, double lift,
                                     int periodic, @prefix@_cycle_result *result)
{
  return plan_cycle(stops, NULL, dwell_s, payload_kg, n_stops, lift, periodic, 0, result);
}

int @prefix@_plan_cycle_with_yaws(const double stops[][3], const double stop_yaws[],
                                  const double dwell_s[], const double payload_kg[], int n_stops,
                                  double lift, int periodic, @prefix@_cycle_result *result)
{
  return plan_cycle(stops, stop_yaws, dwell_s, payload_kg, n_stops, lift, periodic, 1, result);
}

int @prefix@_plan_cycle_with_yaws_minimum_time(const double stops[][3], const double stop_yaws[],
                                               const double dwell_s[], const double payload_kg[],
                                               int n_stops, double lift, int periodic,
                                               @prefix@_cycle_result *result)
{
  return plan_cycle(stops, stop_yaws, dwell_s, payload_kg, n_stops, lift, periodic, 0, result);
}
