/* @prefix@_planner.c: the time-optimal pick-and-place planner of @robot@, without Python.
 *
 * Written by scara_ocp's export-planner (scara_ocp/export/planner_c/planner.c).
 * The steps are those of the Python library, in this order:
 *   1. check the task (as scara_ocp.PickAndPlace does);
 *   2. the four via points' joint configurations by the planar-SCARA closed-form IK
 *      (scara_ocp.model.ik), on the elbow branch +1, else -1 ("auto"), a redundant rail
 *      searched along its travel as the library does;
 *   3. the poly4567 baseline through them: each segment's shortest duration under the
 *      velocity, acceleration, jerk and effort limits (scara_ocp.planning.baselines);
 *   4. the NLP's bounds and parameters, affine in the task's features (the maps were
 *      read off the library's own transcription at export time, @prefix@_planner_data.h);
 *   5. the initial guess sampled from the baseline on the NLP's grid, and IPOPT on the
 *      CasADi-generated NLP (@prefix@_nlp.c): stage 1 of time_optimal, the minimum time T*;
 *   6. unless only T* is asked for, the smoothing stage (solve.py's _smooth): the
 *      smoothest motion with T <= (1 + TIME_SLACK) T*, the end yaws fixed, from the
 *      stage-1 optimum (@prefix@_smooth_nlp.c); if it fails, the stage-1 motion is kept;
 *   7. the nodes' t, q, qd, qdd, the intervals' jerk and the efforts from the solution;
 *      with keep-out zones, each stage's motion resampled between the nodes against them
 *      (planner_zones.c): stage 1's through a zone fails the plan, stage 2's is not kept.
 * @prefix@_plan_next does the same from a plan memory: each stage first from the
 * previous plan's solution moved onto the new task (planner_next.c), then, if that does
 * not converge, as above.
 * With drives, step 3 is plan_poly4567's with friction: the limits tightened by the drives,
 * the effort bound by bisection, the envelope and thermal stretches on a 1 kHz resampling.
 * Steps 2, 3 and 4 come from planner_ik.c, planner_guess.c and planner_numbers.c, written
 * in below by the export.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <coin-or/IpStdCInterface.h>

#include "@prefix@_planner.h"
#include "@prefix@_nlp.h"
#include "@prefix@_smooth_nlp.h"
#include "@prefix@_planner_data.h"

/* Appended to @prefix@_nlp.c and @prefix@_smooth_nlp.c by the export: IPOPT's
 * ApplicationReturnStatus of the last solve in a memory slot (CasADi's generated solver
 * keeps it there, unexported). */
int @prefix@_plan_solver_return_status(int memory);
int @prefix@_plan_smooth_solver_return_status(int memory);
/* Appended there too: whether the next solve in a memory slot starts from given
 * multipliers, with IPOPT's warm-start options (compiled.WARM_START_OPTIONS). */
void @prefix@_plan_solver_set_warm(int memory, int warm);
void @prefix@_plan_smooth_solver_set_warm(int memory, int warm);

#define NJ @PREFIX@_N_JOINTS
#define NI @PREFIX@_N_INTERVALS
#define TWO_PI 6.283185307179586476925
#define PI 3.141592653589793238463

/* ------------------------------------------------------------------ small helpers */

#ifdef __GNUC__
__attribute__((format(printf, 3, 4)))
#endif
static void say(@prefix@_plan_result *out, int status, const char *format, ...)
{
  va_list values;
  out->status = status;
  va_start(values, format);
  vsnprintf(out->message, sizeof out->message, format, values);
  va_end(values);
}

/* A number as Python's repr shows it, near enough: the fewest digits that read back to
 * it (0.45, not 0.45000000000000001), and nan, inf, -inf; so the messages echo the value
 * given as the library's do. */
static const char *shortest(double value, char text[32])
{
  int digits;
  for (digits = 1; digits <= 17; ++digits) {
    snprintf(text, 32, "%.*g", digits, value);
    if (!isfinite(value) || strtod(text, NULL) == value) break;
  }
  return text;
}

static double wrap_half_open_above(double angle)  /* into (-pi, pi], as numpy's _wrap */
{
  double m = fmod(PI - angle, TWO_PI);
  if (m < 0.0) m += TWO_PI;
  return PI - m;
}

static double wrap_half_open_below(double angle)  /* into [-pi, pi), as path_constraints.wrap */
{
  return angle - TWO_PI * floor((angle + PI) / TWO_PI);
}

static double clip(double value, double lower, double upper)
{
  return value < lower ? lower : (value > upper ? upper : value);
}

static double tool_yaw(const double q[NJ])  /* unwrapped: linear in q on a planar SCARA */
{
  double rate = 0.0;
  int j;
  for (j = 0; j < NJ; ++j) rate += IK_ANGLE_SIGN[2][j] * q[j];
  return IK_ANGLE_OFFSET[2] + rate;
}

@inverse_kinematics@

@initial_guess@

@nlp_numbers@

@keep_out@

/* ------------------------------------------------------------------ the API */

static int check_task(const double pick[3], const double place[3], double lift, double payload,
                      const double *yaws, struct work *work, @prefix@_plan_result *out)
{
  int k;
  if (pick == NULL || place == NULL) {
    say(out, @PREFIX@_PLAN_INVALID_INPUT, "pick, place: expected two arrays of 3 coordinates (m), got NULL");
    return -1;
  }
#if KEEP_OUT_ZONES > 0
  {  /* PickAndPlace checks its zones first */
    static const char *const LABELS[2] = {"pick", "place"};
    const double points[2][3] = {{pick[0], pick[1], pick[2]}, {place[0], place[1], place[2]}};
    if (points_clear(work, points, 2, LABELS, out->message, sizeof out->message) != 0) {
      out->status = @PREFIX@_PLAN_INVALID_INPUT;
      return -1;
    }
  }
#else
  (void) work;
#endif
  for (k = 0; k < 3; ++k) {
    char x[32], y[32], z[32];
    if (!isfinite(pick[k])) {
      say(out, @PREFIX@_PLAN_INVALID_INPUT, "pick: expected 3 finite coordinates (m), got (%s, %s, %s)",
          shortest(pick[0], x), shortest(pick[1], y), shortest(pick[2], z));
      return -1;
    }
    if (!isfinite(place[k])) {
      say(out, @PREFIX@_PLAN_INVALID_INPUT, "place: expected 3 finite coordinates (m), got (%s, %s, %s)",
          shortest(place[0], x), shortest(place[1], y), shortest(place[2], z));
      return -1;
    }
  }
  if (!(isfinite(lift) && lift > 0.0)) {
    char text[32];
    say(out, @PREFIX@_PLAN_INVALID_INPUT, "lift: expected a finite positive height (m), got %s", shortest(lift, text));
    return -1;
  }
  if (!(isfinite(payload) && payload >= 0.0)) {
    char text[32];
    say(out, @PREFIX@_PLAN_INVALID_INPUT, "payload: expected a finite mass >= 0 kg, got %s", shortest(payload, text));
    return -1;
  }
  for (k = 0; yaws != NULL && k < 2; ++k) {
    char text[32];
    if (isinf(yaws[k])) {  /* NaN: free */
      say(out, @PREFIX@_PLAN_INVALID_INPUT, "%s: expected an angle (rad) or NaN (free), got %s",
          k == 0 ? "pick_yaw" : "place_yaw", shortest(yaws[k], text));
      return -1;
    }
  }
  if (fabs(pick[0] - place[0]) <= 1e-6 + 1e-5 * fabs(place[0])
      && fabs(pick[1] - place[1]) <= 1e-6 + 1e-5 * fabs(place[1])) {
    char a[32], b[32], c[32], d[32];
    say(out, @PREFIX@_PLAN_INVALID_INPUT, "pick, place: expected different horizontal positions, got (%s, %s) and (%s, %s)",
        shortest(pick[0], a), shortest(pick[1], b), shortest(place[0], c), shortest(place[1], d));
    return -1;
  }
  for (k = 0; k < 2; ++k) {
    const double *point = k == 0 ? pick : place;
    char z[32], lowest[32];
    if (point[2] < FLOOR_Z) {
      say(out, @PREFIX@_PLAN_UNREACHABLE, "%s: z = %s m is below the floor (z = %s m)", k == 0 ? "pick" : "place",
          shortest(point[2], z), shortest(FLOOR_Z, lowest));
      return -1;
    }
  }
  return 0;
}

typedef int (*work_size)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

/* The work arrays of the generated functions: those of the planner and `extra` more. */
static int work_alloc(struct work *work, const work_size *extra, int extra_count)
{
  static const work_size SIZES[] = {
    @prefix@_plan_solver_work, @prefix@_plan_smooth_solver_work,
    @prefix@_plan_inverse_dynamics_work, @prefix@_plan_friction_work,
    @prefix@_plan_yaw_steps_work, @prefix@_plan_thermal_step_work,
    @prefix@_plan_newton_step_work
#if KEEP_OUT_ZONES > 0
    , @prefix@_plan_zone_distances_work, @prefix@_plan_link_vertices_work
#endif
  };
  const int count = (int) (sizeof SIZES / sizeof SIZES[0]);
  casadi_int sz_arg = 0, sz_res = 0, sz_iw = 1, sz_w = 1, a, r, i, ww;
  int k;
  for (k = 0; k < count + extra_count; ++k) {
    (k < count ? SIZES[k] : extra[k - count])(&a, &r, &i, &ww);
    if (a > sz_arg) sz_arg = a;
    if (r > sz_res) sz_res = r;
    if (i > sz_iw) sz_iw = i;
    if (ww > sz_w) sz_w = ww;
  }
  work->arg = malloc(sizeof(double *) * (size_t) sz_arg);
  work->res = malloc(sizeof(double *) * (size_t) sz_res);
  work->iw = malloc(sizeof(casadi_int) * (size_t) sz_iw);
  work->w = malloc(sizeof(double) * (size_t) sz_w);
  return work->arg && work->res && work->iw && work->w ? 0 : -1;
}

static void work_free(struct work *work)
{
  free((void *) work->arg);
  free(work->res);
  free(work->iw);
  free(work->w);
}

/* path_constraints.end_yaw_targets: the unwrapped end yaws to fix, rad, from the given
 * ones (NaN: free, left NaN) and the start configuration's unwrapped yaw. */
static void end_yaw_targets(const double yaws[2], const double start[NJ], double targets[2])
{
  double origin = tool_yaw(start);
  targets[0] = isnan(yaws[0]) ? NAN : origin + wrap_half_open_below(yaws[0] - origin);
  if (!isnan(targets[0])) origin = targets[0];
  targets[1] = isnan(yaws[1]) ? NAN : origin + wrap_half_open_below(yaws[1] - origin);
}

/* Stage 1's numbers for a task in a time scale (s), its given end yaws
 * problem->yaw_targets (NaN where free). */
static void stage_one_task_numbers(const double pick[3], const double place[3], double lift,
                                   double payload, double time_scale, struct problem *problem)
{
  double features[N_SMOOTHING_FEATURES], yaws[2];
  int k;
  for (k = 0; k < 2; ++k) yaws[k] = isnan(problem->yaw_targets[k]) ? 0.0 : problem->yaw_targets[k];
  task_features(pick, place, lift, payload, time_scale, yaws, features);
  stage_one_numbers(features, problem);
  for (k = 0; k < 2; ++k)
    if (!isnan(problem->yaw_targets[k])) given_yaw_numbers(k, features, problem);
}

/* Steps 1-5 without the solve: stage 1's numbers and its initial guess; yaws (NULL: both
 * free) the given end yaws, rad, NaN where free. */
static int set_up(const double pick[3], const double place[3], double lift, double payload,
                  const double *yaws, struct problem *problem, struct work *work,
                  @prefix@_plan_result *out)
{
  double points[4][3], waypoints[4][NJ], segments[3];
  double t[NI + 1], q[NI + 1][NJ], qd[NI + 1][NJ], qdd[NI + 1][NJ], starts[4];
  double targets[2] = {NAN, NAN}, end_yaws[2];
  char zone_message[200] = "";
  int k, branch, found = -1, failures[2] = {0, 0};
  if (check_task(pick, place, lift, payload, yaws, work, out) != 0) return -1;
  for (k = 0; k < 3; ++k) {
    points[0][k] = pick[k];
    points[1][k] = pick[k];
    points[2][k] = place[k];
    points[3][k] = place[k];
  }
  points[1][2] = points[2][2] = fmax(pick[2], place[2]) + lift;
  for (branch = 1; branch >= -1 && found != 0; branch -= 2) {
    int failed = waypoints_on_branch((const double (*)[3]) points, branch, NULL, yaws, waypoints);
    failures[branch > 0 ? 0 : 1] = failed;
#if KEEP_OUT_ZONES > 0
    char attempt[200];
    if (failed == 0 && (body_clear(work, waypoints[0], "pick", attempt, sizeof attempt) != 0
                        || body_clear(work, waypoints[3], "place", attempt, sizeof attempt) != 0)) {
      failed = -1;  /* a zone holds the body at a stop on this branch */
      if (found == -1) memcpy(zone_message, attempt, sizeof attempt);
    }
#endif
    if (failed == 0) found = 0;
    else if (found == -1) found = failed == -1 ? -2 : failed;  /* report the +1 branch's failure, as the library */
  }
  if (found == -2) {
    say(out, @PREFIX@_PLAN_UNREACHABLE, "%s", zone_message);
    return -1;
  }
  if (found != 0) {
    static const char *const LABELS[4] = {"pick", "lift: above the pick", "lift: above the place", "place"};
    const int other = failures[1];  /* the -1 branch's failure; found is the +1 branch's */
    const double *given = yaws == NULL ? NULL : &yaws[found <= 2 ? 0 : 1];
    const char *with = given != NULL && !isnan(*given) ? " with the given yaw" : "";
    if (other == found || other <= 0) {
      snprintf(out->message, sizeof out->message,
               "%s at (%.4g, %.4g, %.4g) m: out of reach, or needs a joint beyond its range, on either elbow branch%s",
               LABELS[found - 1], points[found - 1][0], points[found - 1][1], points[found - 1][2], with);
    } else {  /* as the library: each branch's own obstacle */
      const double *also = yaws == NULL ? NULL : &yaws[other <= 2 ? 0 : 1];
      snprintf(out->message, sizeof out->message,
               "%s at (%.4g, %.4g, %.4g) m on elbow branch +1%s, %s at (%.4g, %.4g, %.4g) m on branch -1%s: "
               "out of reach, or a joint beyond its range",
               LABELS[found - 1], points[found - 1][0], points[found - 1][1], points[found - 1][2], with,
               LABELS[other - 1], points[other - 1][0], points[other - 1][1], points[other - 1][2],
               also != NULL && !isnan(*also) ? " with the given yaw" : "");
    }
    out->status = @PREFIX@_PLAN_UNREACHABLE;
    return -1;
  }
  if (segment_durations((const double (*)[NJ]) waypoints, payload, work, segments, out) != 0) return -1;
  problem->time_scale = segments[0] + segments[1] + segments[2];
  out->guess_duration_s = problem->time_scale;
  if (yaws != NULL) end_yaw_targets(yaws, waypoints[0], targets);
  memcpy(problem->yaw_targets, targets, sizeof targets);
  stage_one_task_numbers(pick, place, lift, payload, problem->time_scale, problem);
  /* The baseline on the NLP's grid (Transcription.initial_guess, plan_poly4567). */
  node_times(segments, t);
  starts[0] = 0.0;
  for (k = 0; k < 3; ++k) starts[k + 1] = starts[k] + segments[k];
  for (k = 0; k <= NI; ++k) {
    int segment = 0;
    while (segment < 2 && starts[segment + 1] <= t[k]) ++segment;
    polynomial(waypoints[segment], waypoints[segment + 1], segments[segment],
               t[k] - starts[segment], q[k], qd[k], qdd[k]);
  }
  end_yaws[0] = isnan(targets[0]) ? tool_yaw(q[0]) : targets[0];
  end_yaws[1] = isnan(targets[1]) ? tool_yaw(q[NI]) : targets[1];
  pack(problem, t, (const double (*)[NJ]) q, (const double (*)[NJ]) qd,
       (const double (*)[NJ]) qdd, segments, end_yaws, payload, work);
  return 0;
}

int @prefix@_initial_guess(const double pick[3], const double place[3], double lift,
                           double payload, double w[@PREFIX@_N_VARIABLES], double *time_scale,
                           @prefix@_plan_result *out)
{
  struct problem *problem;
  struct work work = {0, 0, 0, 0};
  int status;
  if (out == NULL) return @PREFIX@_PLAN_INVALID_INPUT;
  memset(out, 0, sizeof *out);
  problem = malloc(sizeof *problem);
  if (w == NULL || time_scale == NULL) {
    say(out, @PREFIX@_PLAN_INVALID_INPUT, "w, time_scale: expected two arrays to fill, got NULL");
  } else if (problem == NULL || work_alloc(&work, NULL, 0) != 0) {
    say(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory");
  } else if (set_up(pick, place, lift, payload, NULL, problem, &work, out) == 0) {
    memcpy(w, problem->w0, sizeof problem->w0);
    *time_scale = problem->time_scale;
    say(out, @PREFIX@_PLAN_OK, "initial guess from the poly4567 baseline");
  }
  status = out->status;
  work_free(&work);
  free(problem);
  return status;
}

static double seconds_now(void)
{
  struct timespec now;
  timespec_get(&now, TIME_UTC);
  return (double) now.tv_sec + 1e-9 * (double) now.tv_nsec;
}

/* A generated solver: the function, its memory, IPOPT's status of a memory slot and the
 * switch to its warm-start options. */
struct solver {
  int (*solve)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
  int (*checkout)(void);
  void (*release)(int);
  int (*return_status)(int);
  void (*set_warm)(int, int);
};

static const struct solver STAGE_ONE = {
  @prefix@_plan_solver, @prefix@_plan_solver_checkout, @prefix@_plan_solver_release,
  @prefix@_plan_solver_return_status, @prefix@_plan_solver_set_warm};
static const struct solver SMOOTHING = {
  @prefix@_plan_smooth_solver, @prefix@_plan_smooth_solver_checkout,
  @prefix@_plan_smooth_solver_release, @prefix@_plan_smooth_solver_return_status,
  @prefix@_plan_smooth_solver_set_warm};

/* What one solve gave: a status of @prefix@_plan_status, with a message. */
struct outcome {
  int status, ipopt, evaluated;  /* evaluated: the solver ran and its functions evaluated */
  double seconds, violation, cost;
  char message[120];
};

/* The multipliers a solve starts from (a neighbour's, with IPOPT's warm-start options)
 * and where it leaves its own; lam_x0 NULL: IPOPT's own start. */
struct multipliers {
  const double *lam_x0, *lam_g0;
  double *lam_x, *lam_g;
};

/* One NLP's numbers, as its generated solver takes them; multipliers may be NULL. */
struct nlp_numbers {
  const double *w0, *p, *lbx, *ubx, *lbg, *ubg;
  int rows;
  const struct multipliers *multipliers;
};

/* Solve one NLP from numbers->w0 into x (scaled variables); the status as solve.py's
 * _status: IPOPT's, and infeasible beyond FEASIBILITY_TOLERANCE. */
static void solve_numbers(const struct solver *solver, const struct nlp_numbers *problem,
                          struct work *work, double *x, double *g, struct outcome *outcome)
{
  double started;
  int memory = solver->checkout(), failed, k;
  memset(outcome, 0, sizeof *outcome);
  if (memory < 0) {
    outcome->status = @PREFIX@_PLAN_BUSY;
    snprintf(outcome->message, sizeof outcome->message, "the solver is in use by another thread (build with -DCASADI_MAX_NUM_THREADS=k for k at once)");
    return;
  }
  work->arg[0] = problem->w0; work->arg[1] = problem->p;
  work->arg[2] = problem->lbx; work->arg[3] = problem->ubx;
  work->arg[4] = problem->lbg; work->arg[5] = problem->ubg;
  work->arg[6] = problem->multipliers ? problem->multipliers->lam_x0 : NULL;
  work->arg[7] = problem->multipliers ? problem->multipliers->lam_g0 : NULL;
  work->res[0] = x; work->res[1] = &outcome->cost; work->res[2] = g;
  work->res[3] = problem->multipliers ? problem->multipliers->lam_x : NULL;
  work->res[4] = problem->multipliers ? problem->multipliers->lam_g : NULL;
  work->res[5] = NULL;
  solver->set_warm(memory, work->arg[6] != NULL);
  started = seconds_now();
  failed = solver->solve(work->arg, work->res, work->iw, work->w, memory);
  outcome->seconds = seconds_now() - started;
  outcome->ipopt = solver->return_status(memory);
  solver->release(memory);
  outcome->evaluated = !failed;
  if (failed) {
    outcome->status = @PREFIX@_PLAN_SOLVER_FAILED;
    snprintf(outcome->message, sizeof outcome->message, "the NLP's functions failed to evaluate");
    return;
  }
  for (k = 0; k < problem->rows; ++k) {
    if (isfinite(problem->lbg[k])) outcome->violation = fmax(outcome->violation, problem->lbg[k] - g[k]);
    if (isfinite(problem->ubg[k])) outcome->violation = fmax(outcome->violation, g[k] - problem->ubg[k]);
  }
  if (outcome->ipopt == Solve_Succeeded || outcome->ipopt == Solved_To_Acceptable_Level) {
    if (outcome->violation > FEASIBILITY_TOLERANCE) {
      outcome->status = @PREFIX@_PLAN_INFEASIBLE;
      snprintf(outcome->message, sizeof outcome->message, "IPOPT converged but a row is violated by %.2g (scaled)", outcome->violation);
    } else {
      outcome->status = @PREFIX@_PLAN_OK;
      snprintf(outcome->message, sizeof outcome->message, "IPOPT converged");
    }
  } else if (outcome->ipopt == Maximum_Iterations_Exceeded) {
    outcome->status = @PREFIX@_PLAN_MAX_ITERATIONS;
    snprintf(outcome->message, sizeof outcome->message, "IPOPT stopped at its iteration limit");
  } else if (outcome->ipopt == Infeasible_Problem_Detected) {
    outcome->status = @PREFIX@_PLAN_INFEASIBLE;
    snprintf(outcome->message, sizeof outcome->message, "IPOPT found the problem locally infeasible");
  } else {
    outcome->status = @PREFIX@_PLAN_SOLVER_FAILED;
    snprintf(outcome->message, sizeof outcome->message, "IPOPT failed (ApplicationReturnStatus %d)", outcome->ipopt);
  }
}

static void solve(const struct solver *solver, const struct problem *problem, struct work *work,
                  const struct multipliers *multipliers, double *x, double *g,
                  struct outcome *outcome)
{
  struct nlp_numbers numbers;
  numbers.w0 = problem->w0; numbers.p = problem->p;
  numbers.lbx = problem->lbx; numbers.ubx = problem->ubx;
  numbers.lbg = problem->lbg; numbers.ubg = problem->ubg;
  numbers.rows = problem->rows;
  numbers.multipliers = multipliers;
  solve_numbers(solver, &numbers, work, x, g, outcome);
}

/* Where unpack_nodes writes one NLP's (or one leg's) nodes. */
struct nodes {
  double *phase_durations, *t;
  double (*q)[NJ], (*qd)[NJ], (*qdd)[NJ], (*tau)[NJ], (*jerk)[NJ];
};

/* Transcription.unpack and the efforts: a solution's nodes (phases[] intervals, its
 * parameters p and time scale, s) into out. */
static void unpack_nodes(const double *x, const int phases[3], double time_scale, const double *p,
                         double payload, struct work *work, const struct nodes *out)
{
  int k, j, intervals = phases[0] + phases[1] + phases[2];
  for (k = 0; k < 3; ++k) out->phase_durations[k] = x[STATE_DURATIONS + k] * time_scale;
  node_times_on(phases, out->phase_durations, out->t);
  for (k = 0; k <= intervals; ++k) {
    const double *state = x + k * (STATE_SIZE + CONTROL_SIZE);
    for (j = 0; j < NJ; ++j) {
      out->q[k][j] = state[STATE_Q + j];
      out->qd[k][j] = state[STATE_QD + j] * p[P_VELOCITY_SCALE + j];
      out->qdd[k][j] = state[STATE_QDD + j] * p[P_ACCELERATION_SCALE + j];
      if (k < intervals) out->jerk[k][j] = state[STATE_SIZE + CONTROL_JERK + j] * p[P_JERK_SCALE + j];
    }
    dynamics(work, out->q[k], out->qd[k], out->qdd[k], payload, out->tau[k]);
  }
}

static void unpack(const double *x, const struct problem *problem, double payload,
                   struct work *work, @prefix@_plan_result *out)
{
  struct nodes nodes;
  nodes.phase_durations = out->phase_durations_s;
  nodes.t = out->t;
  nodes.q = out->q; nodes.qd = out->qd; nodes.qdd = out->qdd; nodes.tau = out->tau;
  nodes.jerk = out->jerk;
  unpack_nodes(x, PHASES, problem->time_scale, problem->p, payload, work, &nodes);
  out->duration_s = out->t[NI];
}

/* The end of a solution's last interval (trajectory.piecewise_constant_jerk at the last
 * node): the cubic from node intervals - 1 with its jerk, h long. */
static void last_cubic_end(const double a[NJ], const double v[NJ], const double c[NJ],
                           const double u[NJ], double h, double q[NJ], double qd[NJ],
                           double qdd[NJ])
{
  int j;
  for (j = 0; j < NJ; ++j) {
    q[j] = a[j] + v[j] * h + c[j] * (h * h) / 2 + u[j] * pow(h, 3.0) / 6;
    qd[j] = v[j] + c[j] * h + u[j] * (h * h) / 2;
    qdd[j] = c[j] + u[j] * h;
  }
}

/* The smoothing stage's problem from stage 1's solution in out (solve.py's _smooth):
 * its time scale T*, the end yaws of T*'s end configurations fixed, and the guess the
 * stage-1 motion sampled on the same grid (the last node is its final cubic's end). */
static void smoothing_problem(const double pick[3], const double place[3], double lift,
                              double payload, const @prefix@_plan_result *out,
                              struct problem *problem, struct work *work)
{
  double features[N_SMOOTHING_FEATURES], yaws[2], dt = out->t[NI] - out->t[NI - 1];
  double q[NI + 1][NJ], qd[NI + 1][NJ], qdd[NI + 1][NJ];
  memcpy(q, out->q, sizeof q);
  memcpy(qd, out->qd, sizeof qd);
  memcpy(qdd, out->qdd, sizeof qdd);
  last_cubic_end(out->q[NI - 1], out->qd[NI - 1], out->qdd[NI - 1], out->jerk[NI - 1], dt,
                 q[NI], qd[NI], qdd[NI]);
  problem->time_scale = out->phase_durations_s[0] + out->phase_durations_s[1] + out->phase_durations_s[2];
  yaws[0] = tool_yaw(q[0]);
  yaws[1] = tool_yaw(q[NI]);
  task_features(pick, place, lift, payload, problem->time_scale, yaws, features);
  smoothing_numbers(features, problem);
  pack(problem, out->t, (const double (*)[NJ]) q, (const double (*)[NJ]) qd,
       (const double (*)[NJ]) qdd, out->phase_durations_s, yaws, payload, work);
}

@neighbour@

/* What one stage needs to be solved, from the neighbour kept in a plan memory first. */
struct stage_solve {
  const struct solver *solver;
  struct problem *problem, *near;  /* own start (poly4567 or stage 1's optimum); scratch */
  struct kept_stage *kept;         /* NULL without a memory */
  int stage_one;
  double *x, *g, *lam_x, *lam_g;
};

/* Solve one stage: from the kept neighbour's solution when there is one, and if that does
 * not converge from the stage's own start. Returns the problem solved; *neighbour 1 when
 * that was the neighbour's start, and note says why the neighbour's did not converge. */
static const struct problem *solve_stage(const struct stage_solve *stage, const double pick[3],
                                         const double place[3], double lift, double payload,
                                         struct work *work, struct outcome *outcome,
                                         int *neighbour, char note[160])
{
  struct multipliers multipliers;
  multipliers.lam_x = stage->lam_x;
  multipliers.lam_g = stage->lam_g;
  *neighbour = 0;
  note[0] = '\0';
  if (stage->kept != NULL && stage->kept->valid) {
    struct problem *near = stage->near;
    if (stage->stage_one) {
      memcpy(near->yaw_targets, stage->problem->yaw_targets, sizeof near->yaw_targets);
      stage_one_task_numbers(pick, place, lift, payload, stage->kept->time_scale, near);
      near->time_scale = stage->kept->time_scale;
    } else {
      memcpy(near, stage->problem, sizeof *near);
    }
    if (moved_start(stage->kept, pick, place, payload, stage->problem, near, work) == 0) {
      multipliers.lam_x0 = stage->kept->lam_x;
      multipliers.lam_g0 = stage->kept->lam_g;
      solve(stage->solver, near, work, &multipliers, stage->x, stage->g, outcome);
      if (outcome->status == @PREFIX@_PLAN_OK) {
        *neighbour = 1;
        return near;
      }
      snprintf(note, 160, "from the previous plan: %s", outcome->message);
    } else {
      snprintf(note, 160, "from the previous plan: its ends could not be moved onto this task's (reach, range or elbow branch)");
    }
  }
  multipliers.lam_x0 = NULL;
  multipliers.lam_g0 = NULL;
  solve(stage->solver, stage->problem, work, &multipliers, stage->x, stage->g, outcome);
  return stage->problem;
}

/* Both stages (smooth) or stage 1, from memory's previous plan when memory is not NULL. */
static int plan(const double pick[3], const double place[3], const double *yaws, double lift,
                double payload, int smooth, @prefix@_plan_memory *memory,
                @prefix@_plan_result *out)
{
  struct problem *problem, *near;
  struct work work = {0, 0, 0, 0};
  struct outcome outcome;
  struct stage_solve stage;
  const struct problem *solved;
  double *x, *g, *lam_x, *lam_g;
  char note[160];
  int neighbour;
#if KEEP_OUT_ZONES > 0
  @prefix@_plan_result *fastest;  /* stage 1's plan, kept while stage 2's motion is checked */
  char crossing[200];
#endif
  if (out == NULL) return @PREFIX@_PLAN_INVALID_INPUT;
  memset(out, 0, sizeof *out);
#if KEEP_OUT_ZONES > 0
  fastest = malloc(sizeof *fastest);
  if (fastest == NULL) {
    say(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory");
    return out->status;
  }
#endif
  problem = malloc(sizeof *problem);
  near = malloc(sizeof *near);
  x = malloc(sizeof(double) * N_VARIABLES);
  g = malloc(sizeof(double) * N_ROWS_MAX);
  lam_x = malloc(sizeof(double) * N_VARIABLES);
  lam_g = malloc(sizeof(double) * N_ROWS_MAX);
  if (problem == NULL || near == NULL || x == NULL || g == NULL || lam_x == NULL
      || lam_g == NULL || work_alloc(&work, NULL, 0) != 0) {
    say(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory");
    goto done;
  }
  if (set_up(pick, place, lift, payload, yaws, problem, &work, out) != 0) goto done;
  stage.solver = &STAGE_ONE;
  stage.problem = problem;
  stage.near = near;
  stage.kept = memory != NULL ? &memory->stage[0] : NULL;
  stage.stage_one = 1;
  stage.x = x; stage.g = g; stage.lam_x = lam_x; stage.lam_g = lam_g;
  solved = solve_stage(&stage, pick, place, lift, payload, &work, &outcome, &neighbour, note);
  out->neighbour_start = neighbour;
  out->solve_time_s = outcome.seconds;
  out->solver_return_status = outcome.ipopt;
  out->max_constraint_violation = outcome.violation;
  out->cost = outcome.cost;
  if (!outcome.evaluated) {
    say(out, outcome.status, "%s", outcome.message);
    goto done;
  }
  unpack(x, solved, payload, &work, out);
  out->minimum_time_s = out->duration_s;
  if (outcome.status != @PREFIX@_PLAN_OK) {
    say(out, outcome.status, "%s", outcome.message);
    goto done;
  }
#if KEEP_OUT_ZONES > 0
  if (motion_clear(&work, out, crossing, sizeof crossing) != 0) {
    /* As the library: a motion through a zone is not a plan (the rows hold at the nodes). */
    say(out, @PREFIX@_PLAN_CROSSES_ZONE, "the motion %s", crossing);
    goto done;
  }
#endif
  if (memory != NULL) keep_stage(&memory->stage[0], out, x, lam_x, lam_g, solved->time_scale);
  snprintf(out->message, sizeof out->message, "IPOPT converged%s: minimum time %.6g s%s%.120s",
           neighbour ? " from the previous plan" : "", out->minimum_time_s,
           note[0] ? "; not " : "", note);
  out->status = @PREFIX@_PLAN_OK;
  if (!smooth) goto done;
  smoothing_problem(pick, place, lift, payload, out, problem, &work);
  stage.solver = &SMOOTHING;
  stage.kept = memory != NULL ? &memory->stage[1] : NULL;
  stage.stage_one = 0;
  solved = solve_stage(&stage, pick, place, lift, payload, &work, &outcome, &neighbour, note);
  out->neighbour_start |= neighbour << 1;
  out->solve_time_s += outcome.seconds;
  out->smoothing_status = outcome.status;
  out->smoothing_return_status = outcome.ipopt;
  if (outcome.status != @PREFIX@_PLAN_OK) {
    /* As the library: the fastest motion is kept, and the message says why. */
    snprintf(out->message, sizeof out->message, "minimum time %.6g s; the smoothing stage failed (%s: %s), kept the fastest",
             out->minimum_time_s, @prefix@_plan_status_name(outcome.status), outcome.message);
    goto done;
  }
#if KEEP_OUT_ZONES > 0
  memcpy(fastest, out, sizeof *fastest);
#endif
  unpack(x, solved, payload, &work, out);
#if KEEP_OUT_ZONES > 0
  if (motion_clear(&work, out, crossing, sizeof crossing) != 0) {
    /* As a failed smoothing stage: the fastest motion is kept, and the message says why. */
    memcpy(out, fastest, sizeof *out);
    out->smoothing_status = @PREFIX@_PLAN_CROSSES_ZONE;
    snprintf(out->message, sizeof out->message, "minimum time %.6g s; the smoothed motion %.130s, kept the fastest",
             out->minimum_time_s, crossing);
    goto done;
  }
#endif
  if (memory != NULL) keep_stage(&memory->stage[1], out, x, lam_x, lam_g, solved->time_scale);
  out->smoothed = 1;
  out->max_constraint_violation = outcome.violation;
  out->smoothing_cost = outcome.cost;
  snprintf(out->message, sizeof out->message, "minimum time %.6g s; smoothed within %.3g %% to %.6g s%s",
           out->minimum_time_s, 100.0 * TIME_SLACK, out->duration_s,
           out->neighbour_start ? " (from the previous plan)" : "");
done:
  work_free(&work);
  free(problem);
  free(near);
  free(x);
  free(g);
  free(lam_x);
  free(lam_g);
#if KEEP_OUT_ZONES > 0
  free(fastest);
#endif
  return out->status;
}

int @prefix@_plan(const double pick[3], const double place[3], double lift, double payload,
                  @prefix@_plan_result *result)
{
  return plan(pick, place, NULL, lift, payload, 1, NULL, result);
}

int @prefix@_plan_minimum_time(const double pick[3], const double place[3], double lift,
                               double payload, @prefix@_plan_result *result)
{
  return plan(pick, place, NULL, lift, payload, 0, NULL, result);
}

int @prefix@_plan_with_yaws(const double pick[3], const double place[3], const double yaws[2],
                            double lift, double payload, @prefix@_plan_result *result)
{
  return plan(pick, place, yaws, lift, payload, 1, NULL, result);
}

int @prefix@_plan_with_yaws_minimum_time(const double pick[3], const double place[3],
                                         const double yaws[2], double lift, double payload,
                                         @prefix@_plan_result *result)
{
  return plan(pick, place, yaws, lift, payload, 0, NULL, result);
}

static int plan_next(@prefix@_plan_memory *memory, const double pick[3], const double place[3],
                     const double *yaws, double lift, double payload, int smooth,
                     @prefix@_plan_result *result)
{
  if (result == NULL) return @PREFIX@_PLAN_INVALID_INPUT;
  if (memory == NULL) {
    memset(result, 0, sizeof *result);
    say(result, @PREFIX@_PLAN_INVALID_INPUT, "memory: expected a plan memory (@prefix@_plan_memory_new), got NULL");
    return result->status;
  }
  return plan(pick, place, yaws, lift, payload, smooth, memory, result);
}

int @prefix@_plan_next(@prefix@_plan_memory *memory, const double pick[3], const double place[3],
                       double lift, double payload, @prefix@_plan_result *result)
{
  return plan_next(memory, pick, place, NULL, lift, payload, 1, result);
}

int @prefix@_plan_next_minimum_time(@prefix@_plan_memory *memory, const double pick[3],
                                    const double place[3], double lift, double payload,
                                    @prefix@_plan_result *result)
{
  return plan_next(memory, pick, place, NULL, lift, payload, 0, result);
}

int @prefix@_plan_next_with_yaws(@prefix@_plan_memory *memory, const double pick[3],
                                 const double place[3], const double yaws[2], double lift,
                                 double payload, @prefix@_plan_result *result)
{
  return plan_next(memory, pick, place, yaws, lift, payload, 1, result);
}

int @prefix@_plan_next_with_yaws_minimum_time(@prefix@_plan_memory *memory,
                                              const double pick[3], const double place[3],
                                              const double yaws[2], double lift,
                                              double payload, @prefix@_plan_result *result)
{
  return plan_next(memory, pick, place, yaws, lift, payload, 0, result);
}

@cycle@

const char *@prefix@_plan_status_name(int status)
{
  switch (status) {
    case @PREFIX@_PLAN_OK: return "ok";
    case @PREFIX@_PLAN_INVALID_INPUT: return "invalid_input";
    case @PREFIX@_PLAN_UNREACHABLE: return "unreachable";
    case @PREFIX@_PLAN_NO_GUESS: return "no_guess";
    case @PREFIX@_PLAN_SOLVER_FAILED: return "solver_failed";
    case @PREFIX@_PLAN_INFEASIBLE: return "infeasible";
    case @PREFIX@_PLAN_MAX_ITERATIONS: return "max_iterations";
    case @PREFIX@_PLAN_OUT_OF_MEMORY: return "out_of_memory";
    case @PREFIX@_PLAN_BUSY: return "busy";
    case @PREFIX@_PLAN_CROSSES_ZONE: return "crosses_zone";
    default: return "unknown";
  }
}
