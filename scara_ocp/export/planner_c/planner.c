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
 *      CasADi-generated NLP (@prefix@_nlp.c);
 *   6. the nodes' t, q, qd, qdd, the intervals' jerk and the efforts from the solution.
 * This is stage 1 of scara_ocp's time_optimal (the minimum time T*), not its smoothing stage.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <coin-or/IpStdCInterface.h>

#include "@prefix@_planner.h"
#include "@prefix@_nlp.h"
#include "@prefix@_planner_data.h"

/* Appended to @prefix@_nlp.c by the export: IPOPT's ApplicationReturnStatus of the last
 * solve in a memory slot (CasADi's generated solver keeps it there, unexported). */
int @prefix@_plan_solver_return_status(int memory);

#define NJ @PREFIX@_N_JOINTS
#define NI @PREFIX@_N_INTERVALS
#define TWO_PI 6.283185307179586476925
#define PI 3.141592653589793238463

/* ------------------------------------------------------------------ small helpers */

static void say(@prefix@_plan_result *out, int status, const char *text)
{
  out->status = status;
  snprintf(out->message, sizeof out->message, "%s", text);
}

static double wrap_half_open_above(double angle)  /* into (-pi, pi], as numpy's _wrap */
{
  double m = fmod(PI - angle, TWO_PI);
  if (m < 0.0) m += TWO_PI;
  return PI - m;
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

/* ------------------------------------------------------------------ closed-form IK */

/* The 2pi-equivalent of an angle within [lower, upper] closest to reference
 * (scara_layout._equivalent_within). nearbyint rounds half to even, as Python's round. */
static double equivalent_within(double value, double lower, double upper, double reference)
{
  double k_low = ceil((lower - IK_LIMIT_TOL - value) / TWO_PI);
  double k_high = floor((upper + IK_LIMIT_TOL - value) / TWO_PI);
  double k;
  if (k_low > k_high) return value + TWO_PI * nearbyint((0.5 * (lower + upper) - value) / TWO_PI);
  k = nearbyint((reference - value) / TWO_PI);
  if (k < k_low) k = k_low;
  if (k > k_high) k = k_high;
  return value + TWO_PI * k;
}

/* scara_layout._closed_form: 0, or -1 when the target is out of reach. */
static int closed_form(const double position[3], int phi_given, double phi, int branch,
                       int rail_given, double rail, double q[NJ])
{
  double x = position[0], y = position[1], z = position[2], a1, a2, arm_yaw;
  int j;
  for (j = 0; j < NJ; ++j) q[j] = 0.0;
  q[IK_QUILL] = (z - IK_Z_OFFSET) / IK_Z_SIGN;
  if (IK_RAIL >= 0 && IK_WRIST < 0 && phi_given) {
    double ex, ey, across, along, half_chord;
    a2 = IK_ANGLE_OFFSET[1] + (phi - IK_ANGLE_OFFSET[2]);
    ex = x - IK_L2 * cos(a2) - IK_ORIGIN[0];
    ey = y - IK_L2 * sin(a2) - IK_ORIGIN[1];
    across = ex * IK_RAIL_DIRECTION[1] - ey * IK_RAIL_DIRECTION[0];
    along = ex * IK_RAIL_DIRECTION[0] + ey * IK_RAIL_DIRECTION[1];
    if (fabs(across) > IK_L1 + IK_REACH_TOL) return -1;
    half_chord = sqrt(fmax((IK_L1 - fabs(across)) * (IK_L1 + fabs(across)), 0.0));
    q[IK_RAIL] = along - branch * half_chord;
    a1 = atan2(ey - IK_RAIL_DIRECTION[1] * q[IK_RAIL], ex - IK_RAIL_DIRECTION[0] * q[IK_RAIL]);
  } else {
    double dx = x - IK_ORIGIN[0], dy = y - IK_ORIGIN[1], distance, gamma;
    double inner = fabs(IK_L1 - IK_L2), outer = IK_L1 + IK_L2;
    if (IK_RAIL >= 0) {
      if (!rail_given)
        rail = clip(dx * IK_RAIL_DIRECTION[0] + dy * IK_RAIL_DIRECTION[1],
                    POSITION_LIMIT[IK_RAIL][0], POSITION_LIMIT[IK_RAIL][1]);
      q[IK_RAIL] = rail;
      dx -= IK_RAIL_DIRECTION[0] * rail;
      dy -= IK_RAIL_DIRECTION[1] * rail;
    }
    distance = hypot(dx, dy);
    if (!(inner - IK_REACH_TOL <= distance && distance <= outer + IK_REACH_TOL)) return -1;
    gamma = IK_ANGLE_SIGN[1][IK_ELBOW] * branch * 2.0 * atan2(
        sqrt(fmax((outer - distance) * (outer + distance), 0.0)),
        sqrt(fmax((distance - inner) * (distance + inner), 0.0)));
    a1 = atan2(dy, dx) - atan2(IK_L2 * sin(gamma), IK_L1 + IK_L2 * cos(gamma));
    a2 = a1 + gamma;
  }
  q[IK_SHOULDER] = (a1 - IK_ANGLE_OFFSET[0]) / IK_ANGLE_SIGN[0][IK_SHOULDER];
  q[IK_ELBOW] = (a2 - IK_ANGLE_OFFSET[1] - IK_ANGLE_SIGN[1][IK_SHOULDER] * q[IK_SHOULDER])
                / IK_ANGLE_SIGN[1][IK_ELBOW];
  arm_yaw = IK_ANGLE_OFFSET[2] + IK_ANGLE_SIGN[2][IK_SHOULDER] * q[IK_SHOULDER]
            + IK_ANGLE_SIGN[2][IK_ELBOW] * q[IK_ELBOW];
  if (IK_WRIST >= 0) {
    q[IK_WRIST] = phi_given ? (phi - arm_yaw) / IK_ANGLE_SIGN[2][IK_WRIST]
                            : clip(0.0, POSITION_LIMIT[IK_WRIST][0], POSITION_LIMIT[IK_WRIST][1]);
  } else if (phi_given && fabs(wrap_half_open_above(arm_yaw - phi)) > IK_GEOMETRY_TOL) {
    return -1;
  }
  q[IK_SHOULDER] = equivalent_within(q[IK_SHOULDER], POSITION_LIMIT[IK_SHOULDER][0],
                                     POSITION_LIMIT[IK_SHOULDER][1], 0.0);
  q[IK_ELBOW] = equivalent_within(q[IK_ELBOW], POSITION_LIMIT[IK_ELBOW][0],
                                  POSITION_LIMIT[IK_ELBOW][1], 0.0);
  if (IK_WRIST >= 0)
    q[IK_WRIST] = equivalent_within(q[IK_WRIST], POSITION_LIMIT[IK_WRIST][0],
                                    POSITION_LIMIT[IK_WRIST][1], 0.0);
  return 0;
}

/* inverse_kinematics._check_limits: clip onto the ranges, or -1 when a joint is beyond. */
static int within_limits(double q[NJ])
{
  int j;
  for (j = 0; j < NJ; ++j) {
    if (!(POSITION_LIMIT[j][0] - IK_LIMIT_TOL <= q[j] && q[j] <= POSITION_LIMIT[j][1] + IK_LIMIT_TOL))
      return -1;
  }
  for (j = 0; j < NJ; ++j) q[j] = clip(q[j], POSITION_LIMIT[j][0], POSITION_LIMIT[j][1]);
  return 0;
}

#if IK_RAIL >= 0
/* inverse_kinematics._search_rail's margins at one rail position: each joint's to its
 * range (NaN out of reach), then the target's to the arm's reach. */
static void rail_margins(const double position[3], int branch, double rail, double values[NJ + 1])
{
  double q[NJ], dx = position[0] - IK_ORIGIN[0] - IK_RAIL_DIRECTION[0] * rail;
  double dy = position[1] - IK_ORIGIN[1] - IK_RAIL_DIRECTION[1] * rail, distance = hypot(dx, dy);
  int j;
  for (j = 0; j < NJ; ++j) values[j] = NAN;
  values[NJ] = fmin(distance - fabs(IK_L1 - IK_L2), IK_L1 + IK_L2 - distance) + IK_REACH_TOL;
  if (values[NJ] >= 0.0) {
    if (closed_form(position, 0, 0.0, branch, 1, rail, q) != 0) {
      values[NJ] = fmin(values[NJ], -IK_REACH_TOL);
    } else {
      for (j = 0; j < NJ; ++j)
        values[j] = fmin(q[j] - POSITION_LIMIT[j][0], POSITION_LIMIT[j][1] - q[j]) + IK_LIMIT_TOL;
    }
  }
}

static int margins_work(const double values[NJ + 1])
{
  int j;
  for (j = 0; j <= NJ; ++j)
    if (!(values[j] >= 0.0)) return 0;  /* NaN fails too */
  return 1;
}

/* inverse_kinematics._search_rail: the rail position closest to the target's foot point
 * that puts every joint within its range; the travel is searched on a grid, refined by
 * bisection wherever a margin changes sign. 0, or -1 when no rail position works. */
static int search_rail(const double position[3], int branch, double q[NJ])
{
  double lower = POSITION_LIMIT[IK_RAIL][0], upper = POSITION_LIMIT[IK_RAIL][1];
  double foot = (position[0] - IK_ORIGIN[0]) * IK_RAIL_DIRECTION[0]
                + (position[1] - IK_ORIGIN[1]) * IK_RAIL_DIRECTION[1];
  double preferred = clip(foot, lower, upper), values[NJ + 1], table[RAIL_GRID][NJ + 1];
  double grid[RAIL_GRID], best = 0.0;
  int have = 0, k, c;
  rail_margins(position, branch, preferred, values);
  if (margins_work(values)) {
    best = preferred;
    have = 1;
  } else if (values[IK_QUILL] < 0.0) {
    return -1;  /* the height alone is out of the stroke: no rail helps */
  } else {
    for (k = 0; k < RAIL_GRID; ++k) {  /* numpy.linspace */
      grid[k] = k == RAIL_GRID - 1 ? upper : lower + k * ((upper - lower) / (RAIL_GRID - 1));
      rail_margins(position, branch, grid[k], table[k]);
    }
#define CONSIDER(rail, margins)                                                           \
  if (margins_work(margins)) {                                                            \
    double distance = fabs((rail) - preferred);                                           \
    if (!have || distance < fabs(best - preferred)                                        \
        || (distance == fabs(best - preferred) && (rail) < best)) {                       \
      best = (rail);                                                                      \
      have = 1;                                                                           \
    }                                                                                     \
  }
    for (k = 0; k < RAIL_GRID; ++k) { CONSIDER(grid[k], table[k]) }
    for (c = 0; c <= NJ; ++c) {
      for (k = 0; k + 1 < RAIL_GRID; ++k) {
        double a, b, at_a[NJ + 1], at_b[NJ + 1];
        int inside_a, bisection;
        if (!isfinite(table[k][c]) || !isfinite(table[k + 1][c])
            || (table[k][c] >= 0.0) == (table[k + 1][c] >= 0.0))
          continue;
        a = grid[k];
        b = grid[k + 1];
        inside_a = table[k][c] >= 0.0;
        for (bisection = 0; bisection < RAIL_BISECTIONS; ++bisection) {
          double middle = 0.5 * (a + b), at[NJ + 1];
          rail_margins(position, branch, middle, at);
          if (!isfinite(at[c])) break;
          if ((at[c] >= 0.0) == inside_a) a = middle;
          else b = middle;
        }
        rail_margins(position, branch, a, at_a);
        rail_margins(position, branch, b, at_b);
        CONSIDER(a, at_a)
        CONSIDER(b, at_b)
      }
    }
#undef CONSIDER
  }
  if (!have || closed_form(position, 0, 0.0, branch, 1, best, q) != 0) return -1;
  return within_limits(q);
}
#endif

/* InverseKinematics.solve on one branch (a redundant rail is searched, as the library). */
static int inverse_kinematics(const double position[3], int phi_given, double phi, int branch,
                              double q[NJ])
{
#if IK_RAIL >= 0
  if (!(IK_WRIST < 0 && phi_given)) return search_rail(position, branch, q);
#endif
  if (closed_form(position, phi_given, phi, branch, 0, 0.0, q) != 0) return -1;
  return within_limits(q);
}

/* task._short_way: the 2pi-equivalents of q's revolute joints that turn the tool yaw the
 * short way from previous and, among those, move the joints least. */
static void short_way(const double previous[NJ], double q[NJ])
{
  double options[NJ][2], best[NJ], candidate[NJ], change, shortest, best_flag = 0.0,
         best_travel = 0.0;
  int counts[NJ], revolute[NJ], nr = 0, combinations = 1, c, j, r, have = 0;
  for (j = 0; j < NJ; ++j) {
    if (JOINT_REVOLUTE[j]) revolute[nr++] = j;
  }
  for (r = 0; r < nr; ++r) {
    double inside[7];
    int count = 0, t, a, b;
    j = revolute[r];
    for (t = -3; t <= 3; ++t) {
      double turn = t * TWO_PI + q[j];
      if (turn >= POSITION_LIMIT[j][0] - 1e-9 && turn <= POSITION_LIMIT[j][1] + 1e-9)
        inside[count++] = turn;
    }
    if (count == 0) inside[count++] = q[j];
    /* the two closest to the previous value, the earlier one first on a tie */
    a = 0;
    for (t = 1; t < count; ++t)
      if (fabs(inside[t] - previous[j]) < fabs(inside[a] - previous[j])) a = t;
    b = -1;
    for (t = 0; t < count; ++t) {
      if (t == a) continue;
      if (b < 0 || fabs(inside[t] - previous[j]) < fabs(inside[b] - previous[j])) b = t;
    }
    options[r][0] = inside[a];
    if (b >= 0) options[r][1] = inside[b];
    counts[r] = b >= 0 ? 2 : 1;
    combinations *= counts[r];
  }
  change = wrap_half_open_above(tool_yaw(q)) - wrap_half_open_above(tool_yaw(previous));
  shortest = change - TWO_PI * floor((change + PI) / TWO_PI);
  memcpy(best, q, sizeof best);
  for (c = 0; c < combinations; ++c) {  /* the last joint varies fastest, as itertools.product */
    double rate_step = 0.0, travel = 0.0, flag;
    int rest = c;
    memcpy(candidate, q, sizeof candidate);
    for (r = nr - 1; r >= 0; --r) {
      candidate[revolute[r]] = options[r][rest % counts[r]];
      rest /= counts[r];
    }
    for (j = 0; j < NJ; ++j) rate_step += IK_ANGLE_SIGN[2][j] * (candidate[j] - previous[j]);
    for (r = 0; r < nr; ++r) travel += fabs(candidate[revolute[r]] - previous[revolute[r]]);
    flag = fabs(rate_step - shortest) > 1e-6 ? 1.0 : 0.0;
    if (!have || flag < best_flag || (flag == best_flag && travel < best_travel)) {
      memcpy(best, candidate, sizeof best);
      best_flag = flag;
      best_travel = travel;
      have = 1;
    }
  }
  memcpy(q, best, sizeof best);
}

/* PickAndPlace._waypoints with both end yaws free, on one branch: 0, or 1 + the index of
 * the first via point out of reach. */
static int waypoints_on_branch(const double points[4][3], int branch, double waypoints[4][NJ])
{
  double q[NJ], pick_yaw = 0.0, place_yaw = 0.0;
  int pick_given, place_given, k;
  if (inverse_kinematics(points[0], 0, 0.0, branch, q) != 0) return 1;
  pick_yaw = wrap_half_open_above(tool_yaw(q));
  pick_given = inverse_kinematics(points[0], 1, pick_yaw, branch, q) == 0
               && inverse_kinematics(points[1], 1, pick_yaw, branch, q) == 0;
  place_given = pick_given && inverse_kinematics(points[3], 1, pick_yaw, branch, q) == 0
                && inverse_kinematics(points[2], 1, pick_yaw, branch, q) == 0;
  place_yaw = pick_yaw;
  for (k = 0; k < 4; ++k) {
    int given = k < 2 ? pick_given : place_given;
    if (inverse_kinematics(points[k], given, k < 2 ? pick_yaw : place_yaw, branch,
                           waypoints[k]) != 0)
      return 1 + k;
    if (k > 0) short_way(waypoints[k - 1], waypoints[k]);
  }
  return 0;
}

/* ------------------------------------------------------------------ the poly4567 guess */

static double profile(double tau, int order)  /* s(tau) and its derivatives, tau clipped */
{
  double value = 0.0, power = 1.0;
  int k;
  tau = clip(tau, 0.0, 1.0);
  for (k = order; k < PROFILE_TERMS; ++k) {
    double factor = PROFILE_COEFFICIENT[k];
    int m;
    for (m = 0; m < order; ++m) factor *= (double) (k - m);
    value += factor * power;
    power *= tau;
  }
  return value;
}

/* poly4567.shortest_duration: 0 when the segment does not move, -1 if gravity alone
 * exceeds an effort limit on it. */
static double shortest_duration(const double start[NJ], const double end[NJ], double payload,
                                double *work_w, casadi_int *work_iw, const double **work_arg,
                                double **work_res)
{
  double delta[NJ], step[NJ], duration = 0.0, largest = 0.0, per_joint[NJ];
  double *gravity, *dynamic;
  const double *limit_of[3] = {VELOCITY_MAGNITUDE, ACCELERATION_MAGNITUDE, JERK_MAGNITUDE};
  int j, s, order, moves = 0;
  for (j = 0; j < NJ; ++j) {
    step[j] = end[j] - start[j];
    delta[j] = fabs(step[j]);
    if (delta[j] > 0.0) moves = 1;
  }
  if (!moves) return 0.0;
  for (order = 1; order <= 3; ++order) {
    double bound = 0.0;
    for (j = 0; j < NJ; ++j) bound = fmax(bound, delta[j] * PROFILE_PEAK[order - 1] / limit_of[order - 1][j]);
    duration = fmax(duration, pow(bound, 1.0 / order));
  }
  gravity = malloc(sizeof(double) * 2 * PROFILE_SAMPLES * NJ);
  if (gravity == NULL) return -2.0;
  dynamic = gravity + PROFILE_SAMPLES * NJ;
  for (s = 0; s < PROFILE_SAMPLES; ++s) {
    double sigma = (double) s / (PROFILE_SAMPLES - 1), q[NJ], qd[NJ], qdd[NJ], zero[NJ];
    double s0 = profile(sigma, 0), s1 = profile(sigma, 1), s2 = profile(sigma, 2);
    for (j = 0; j < NJ; ++j) {
      q[j] = start[j] + s0 * step[j];
      qd[j] = s1 * step[j];
      qdd[j] = s2 * step[j];
      zero[j] = 0.0;
    }
    work_arg[0] = q; work_arg[1] = zero; work_arg[2] = zero; work_arg[3] = &payload;
    work_res[0] = gravity + s * NJ;
    @prefix@_plan_inverse_dynamics(work_arg, work_res, work_iw, work_w, 0);
    work_arg[1] = qd; work_arg[2] = qdd;
    work_res[0] = dynamic + s * NJ;
    @prefix@_plan_inverse_dynamics(work_arg, work_res, work_iw, work_w, 0);
    for (j = 0; j < NJ; ++j) {
      double g = gravity[s * NJ + j];
      if (g > EFFORT_LIMIT[j][1] || g < EFFORT_LIMIT[j][0]) {
        free(gravity);
        return -1.0;
      }
      dynamic[s * NJ + j] -= g;
      largest = fmax(largest, fabs(dynamic[s * NJ + j]));
    }
  }
  for (j = 0; j < NJ; ++j) per_joint[j] = INFINITY;
  for (s = 0; s < PROFILE_SAMPLES; ++s) {
    for (j = 0; j < NJ; ++j) {
      double a = dynamic[s * NJ + j], g = gravity[s * NJ + j], room = INFINITY;
      if (fabs(a) > 1e-12 * largest) {
        if (a > 0.0) room = (EFFORT_LIMIT[j][1] - g) / a;
        else if (a < 0.0) room = (EFFORT_LIMIT[j][0] - g) / a;
      }
      per_joint[j] = fmin(per_joint[j], room);
    }
  }
  free(gravity);
  {
    double smallest = per_joint[0];
    for (j = 1; j < NJ; ++j) smallest = fmin(smallest, per_joint[j]);
    duration = fmax(duration, 1.0 / sqrt(smallest));
  }
  return duration;
}

/* The NLP's node times: three uniform phases (multiple_shooting.node_times). */
static void node_times(const double phase_durations[3], double t[NI + 1])
{
  double start = 0.0;
  int phase, k, node = 1;
  t[0] = 0.0;
  for (phase = 0; phase < 3; ++phase) {
    for (k = 1; k <= PHASES[phase]; ++k) t[node++] = start + phase_durations[phase] * k / PHASES[phase];
    start += phase_durations[phase];
  }
}

static void affine(const double *constant, const struct @prefix@_term *terms, int count,
                   int size, const double features[N_FEATURES], double *values)
{
  int k;
  memcpy(values, constant, sizeof(double) * size);
  for (k = 0; k < count; ++k) values[terms[k].entry] += terms[k].coefficient * features[terms[k].feature];
}

/* ------------------------------------------------------------------ the API */

struct problem {
  double time_scale;
  double lbx[N_VARIABLES], ubx[N_VARIABLES], lbg[N_ROWS], ubg[N_ROWS], p[N_PARAMETERS];
  double w0[N_VARIABLES];
};

static int check_task(const double pick[3], const double place[3], double lift, double payload,
                      @prefix@_plan_result *out)
{
  int k;
  if (pick == NULL || place == NULL || out == NULL) {
    if (out != NULL) say(out, @PREFIX@_PLAN_INVALID_INPUT, "pick, place: expected two arrays of 3 coordinates (m), got NULL");
    return -1;
  }
  for (k = 0; k < 3; ++k) {
    if (!isfinite(pick[k])) { say(out, @PREFIX@_PLAN_INVALID_INPUT, "pick: expected 3 finite coordinates (m)"); return -1; }
    if (!isfinite(place[k])) { say(out, @PREFIX@_PLAN_INVALID_INPUT, "place: expected 3 finite coordinates (m)"); return -1; }
  }
  if (!(isfinite(lift) && lift > 0.0)) { say(out, @PREFIX@_PLAN_INVALID_INPUT, "lift: expected a positive height (m)"); return -1; }
  if (!(isfinite(payload) && payload >= 0.0)) { say(out, @PREFIX@_PLAN_INVALID_INPUT, "payload: expected a mass >= 0 kg"); return -1; }
  if (fabs(pick[0] - place[0]) <= 1e-6 + 1e-5 * fabs(place[0])
      && fabs(pick[1] - place[1]) <= 1e-6 + 1e-5 * fabs(place[1])) {
    say(out, @PREFIX@_PLAN_INVALID_INPUT, "pick, place: expected different horizontal positions");
    return -1;
  }
  if (pick[2] < FLOOR_Z) { say(out, @PREFIX@_PLAN_UNREACHABLE, "pick: z is below the floor"); return -1; }
  if (place[2] < FLOOR_Z) { say(out, @PREFIX@_PLAN_UNREACHABLE, "place: z is below the floor"); return -1; }
  return 0;
}

struct work {
  const double **arg;
  double **res, *w;
  casadi_int *iw;
};

static int work_alloc(struct work *work)
{
  casadi_int sz_arg, sz_res, sz_iw, sz_w, a, r, i, ww;
  @prefix@_plan_solver_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  @prefix@_plan_inverse_dynamics_work(&a, &r, &i, &ww);
  if (a > sz_arg) sz_arg = a;
  if (r > sz_res) sz_res = r;
  if (i > sz_iw) sz_iw = i;
  if (ww > sz_w) sz_w = ww;
  @prefix@_plan_yaw_steps_work(&a, &r, &i, &ww);
  if (a > sz_arg) sz_arg = a;
  if (r > sz_res) sz_res = r;
  if (i > sz_iw) sz_iw = i;
  if (ww > sz_w) sz_w = ww;
  work->arg = malloc(sizeof(double *) * (size_t) sz_arg);
  work->res = malloc(sizeof(double *) * (size_t) sz_res);
  work->iw = malloc(sizeof(casadi_int) * (size_t) (sz_iw > 0 ? sz_iw : 1));
  work->w = malloc(sizeof(double) * (size_t) (sz_w > 0 ? sz_w : 1));
  return work->arg && work->res && work->iw && work->w ? 0 : -1;
}

static void work_free(struct work *work)
{
  free((void *) work->arg);
  free(work->res);
  free(work->iw);
  free(work->w);
}

/* Steps 1-5 without the solve: the problem's numbers and the initial guess. */
static int set_up(const double pick[3], const double place[3], double lift, double payload,
                  struct problem *problem, struct work *work, @prefix@_plan_result *out)
{
  double points[4][3], waypoints[4][NJ], segments[3], features[N_FEATURES];
  double t[NI + 1], q[NI + 1][NJ], qd[NI + 1][NJ], qdd[NI + 1][NJ], starts[4];
  double clearance, velocity_scale[NJ], acceleration_scale[NJ], jerk_scale[NJ], time_scale;
  int k, j, branch, found = -1;
  if (check_task(pick, place, lift, payload, out) != 0) return -1;
  clearance = fmax(pick[2], place[2]) + lift;
  for (k = 0; k < 3; ++k) {
    points[0][k] = pick[k];
    points[1][k] = pick[k];
    points[2][k] = place[k];
    points[3][k] = place[k];
  }
  points[1][2] = points[2][2] = clearance;
  for (branch = 1; branch >= -1 && found != 0; branch -= 2) {
    int failed = waypoints_on_branch((const double (*)[3]) points, branch, waypoints);
    if (found < 0) found = failed;  /* report the +1 branch's failure, as the library */
    if (failed == 0) found = 0;
  }
  if (found != 0) {
    static const char *const LABELS[4] = {"pick", "lift: above the pick", "lift: above the place", "place"};
    snprintf(out->message, sizeof out->message,
             "%s at (%.4g, %.4g, %.4g) m: out of reach, or needs a joint beyond its range, on either elbow branch",
             LABELS[found - 1], points[found - 1][0], points[found - 1][1], points[found - 1][2]);
    out->status = @PREFIX@_PLAN_UNREACHABLE;
    return -1;
  }
  for (k = 0; k < 3; ++k) {
    segments[k] = shortest_duration(waypoints[k], waypoints[k + 1], payload, work->w, work->iw,
                                    work->arg, work->res);
    if (segments[k] == -2.0) { say(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory"); return -1; }
    if (segments[k] < 0.0) { say(out, @PREFIX@_PLAN_NO_GUESS, "payload: gravity alone exceeds an effort limit on the way"); return -1; }
    if (segments[k] == 0.0) { say(out, @PREFIX@_PLAN_NO_GUESS, "pick, place, lift: a segment of the motion does not move"); return -1; }
  }
  time_scale = segments[0] + segments[1] + segments[2];
  problem->time_scale = time_scale;
  out->guess_duration_s = time_scale;
  features[0] = 1.0;
  for (k = 0; k < 3; ++k) {
    features[1 + k] = pick[k];
    features[4 + k] = place[k];
  }
  features[7] = lift;
  features[8] = clearance;
  features[9] = payload;
  features[10] = time_scale;
  features[11] = 1.0 / time_scale;
  affine(LBX_CONSTANT, LBX_TERMS, LBX_TERM_COUNT, N_VARIABLES, features, problem->lbx);
  affine(UBX_CONSTANT, UBX_TERMS, UBX_TERM_COUNT, N_VARIABLES, features, problem->ubx);
  affine(LBG_CONSTANT, LBG_TERMS, LBG_TERM_COUNT, N_ROWS, features, problem->lbg);
  affine(UBG_CONSTANT, UBG_TERMS, UBG_TERM_COUNT, N_ROWS, features, problem->ubg);
  affine(P_CONSTANT, P_TERMS, P_TERM_COUNT, N_PARAMETERS, features, problem->p);
  for (j = 0; j < NJ; ++j) {
    velocity_scale[j] = problem->p[P_VELOCITY_SCALE + j];
    acceleration_scale[j] = problem->p[P_ACCELERATION_SCALE + j];
    jerk_scale[j] = problem->p[P_JERK_SCALE + j];
  }
  /* The baseline on the NLP's grid (Transcription.initial_guess, plan_poly4567). */
  node_times(segments, t);
  starts[0] = 0.0;
  for (k = 0; k < 3; ++k) starts[k + 1] = starts[k] + segments[k];
  for (k = 0; k <= NI; ++k) {
    int segment = 0;
    double local, s0, s1, s2;
    while (segment < 2 && starts[segment + 1] <= t[k]) ++segment;
    local = (t[k] - starts[segment]) / segments[segment];
    s0 = profile(local, 0);
    s1 = profile(local, 1) / segments[segment];
    s2 = profile(local, 2) / (segments[segment] * segments[segment]);
    for (j = 0; j < NJ; ++j) {
      double step = waypoints[segment + 1][j] - waypoints[segment][j];
      q[k][j] = waypoints[segment][j] + s0 * step;
      qd[k][j] = s1 * step;
      qdd[k][j] = s2 * step;
    }
  }
  {
    /* Transcription.pack: the yaw-step slacks are the steps' magnitudes, the travel
     * their running sum. */
    double yaw_pick = tool_yaw(q[0]), yaw_place = tool_yaw(q[NI]), travel = 0.0;
    for (k = 0; k <= NI; ++k) {
      double *state = problem->w0 + k * (STATE_SIZE + CONTROL_SIZE);
      for (j = 0; j < NJ; ++j) {
        state[STATE_Q + j] = q[k][j];
        state[STATE_QD + j] = qd[k][j] / velocity_scale[j];
        state[STATE_QDD + j] = qdd[k][j] / acceleration_scale[j];
      }
      for (j = 0; j < 3; ++j) state[STATE_DURATIONS + j] = segments[j] / time_scale;
      state[STATE_YAWS] = yaw_pick;
      state[STATE_YAWS + 1] = yaw_place;
      state[STATE_TRAVEL] = travel;
      if (k < NI) {
        double *control = state + STATE_SIZE, jerk[NJ], steps[YAW_STEP_COUNT], h = t[k + 1] - t[k],
               interval_travel;
        for (j = 0; j < CONTROL_SIZE; ++j) control[j] = 0.0;
        for (j = 0; j < NJ; ++j) {
          jerk[j] = (qdd[k + 1][j] - qdd[k][j]) / h;
          control[CONTROL_JERK + j] = jerk[j] / jerk_scale[j];
        }
        work->arg[0] = q[k]; work->arg[1] = qd[k]; work->arg[2] = qdd[k];
        work->arg[3] = jerk; work->arg[4] = &h;
        work->res[0] = steps;
        @prefix@_plan_yaw_steps(work->arg, work->res, work->iw, work->w, 0);
        interval_travel = 0.0;
        for (j = 0; j < YAW_STEP_COUNT; ++j) {
          control[CONTROL_YAW_STEPS + j] = fabs(steps[j]);
          interval_travel += fabs(steps[j]);
        }
        travel += interval_travel;
      }
    }
    for (k = 0; k < N_VARIABLES; ++k) problem->w0[k] = clip(problem->w0[k], problem->lbx[k], problem->ubx[k]);
  }
  return 0;
}

int @prefix@_initial_guess(const double pick[3], const double place[3], double lift,
                           double payload, double w[@PREFIX@_N_VARIABLES], double *time_scale,
                           @prefix@_plan_result *out)
{
  struct problem *problem = malloc(sizeof *problem);
  struct work work = {0, 0, 0, 0};
  int status;
  if (out == NULL) return @PREFIX@_PLAN_INVALID_INPUT;
  memset(out, 0, sizeof *out);
  if (problem == NULL || work_alloc(&work) != 0) {
    say(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory");
  } else if (set_up(pick, place, lift, payload, problem, &work, out) == 0) {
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

int @prefix@_plan(const double pick[3], const double place[3], double lift, double payload,
                  @prefix@_plan_result *out)
{
  struct problem *problem;
  struct work work = {0, 0, 0, 0};
  double *x = NULL, *g = NULL, f = 0.0, started, violation = 0.0;
  int memory, k, j, ipopt;
  if (out == NULL) return @PREFIX@_PLAN_INVALID_INPUT;
  memset(out, 0, sizeof *out);
  problem = malloc(sizeof *problem);
  x = malloc(sizeof(double) * N_VARIABLES);
  g = malloc(sizeof(double) * N_ROWS);
  if (problem == NULL || x == NULL || g == NULL || work_alloc(&work) != 0) {
    say(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory");
    goto done;
  }
  if (set_up(pick, place, lift, payload, problem, &work, out) != 0) goto done;
  memory = @prefix@_plan_solver_checkout();
  if (memory < 0) {
    say(out, @PREFIX@_PLAN_BUSY, "the solver is in use by another thread (build with -DCASADI_MAX_NUM_THREADS=k for k at once)");
    goto done;
  }
  work.arg[0] = problem->w0; work.arg[1] = problem->p;
  work.arg[2] = problem->lbx; work.arg[3] = problem->ubx;
  work.arg[4] = problem->lbg; work.arg[5] = problem->ubg;
  work.arg[6] = NULL; work.arg[7] = NULL;
  work.res[0] = x; work.res[1] = &f; work.res[2] = g;
  work.res[3] = NULL; work.res[4] = NULL; work.res[5] = NULL;
  started = seconds_now();
  k = @prefix@_plan_solver(work.arg, work.res, work.iw, work.w, memory);
  out->solve_time_s = seconds_now() - started;
  ipopt = @prefix@_plan_solver_return_status(memory);
  @prefix@_plan_solver_release(memory);
  out->solver_return_status = ipopt;
  if (k != 0) { say(out, @PREFIX@_PLAN_SOLVER_FAILED, "the NLP's functions failed to evaluate"); goto done; }
  for (k = 0; k < N_ROWS; ++k) {
    if (isfinite(problem->lbg[k])) violation = fmax(violation, problem->lbg[k] - g[k]);
    if (isfinite(problem->ubg[k])) violation = fmax(violation, g[k] - problem->ubg[k]);
  }
  out->max_constraint_violation = violation;
  out->cost = f;
  /* The solution's nodes (Transcription.unpack) and efforts. */
  for (k = 0; k < 3; ++k) out->phase_durations_s[k] = x[STATE_DURATIONS + k] * problem->time_scale;
  node_times(out->phase_durations_s, out->t);
  out->duration_s = out->t[NI];
  for (k = 0; k <= NI; ++k) {
    const double *state = x + k * (STATE_SIZE + CONTROL_SIZE);
    for (j = 0; j < NJ; ++j) {
      out->q[k][j] = state[STATE_Q + j];
      out->qd[k][j] = state[STATE_QD + j] * problem->p[P_VELOCITY_SCALE + j];
      out->qdd[k][j] = state[STATE_QDD + j] * problem->p[P_ACCELERATION_SCALE + j];
      if (k < NI) out->jerk[k][j] = state[STATE_SIZE + CONTROL_JERK + j] * problem->p[P_JERK_SCALE + j];
    }
    work.arg[0] = out->q[k]; work.arg[1] = out->qd[k]; work.arg[2] = out->qdd[k];
    work.arg[3] = &payload;
    work.res[0] = out->tau[k];
    @prefix@_plan_inverse_dynamics(work.arg, work.res, work.iw, work.w, 0);
  }
  if (ipopt == Solve_Succeeded || ipopt == Solved_To_Acceptable_Level) {
    if (violation > FEASIBILITY_TOLERANCE) {
      snprintf(out->message, sizeof out->message, "IPOPT converged but a row is violated by %.2g (scaled)", violation);
      out->status = @PREFIX@_PLAN_INFEASIBLE;
    } else {
      snprintf(out->message, sizeof out->message, "IPOPT converged: minimum time %.6g s", out->duration_s);
      out->status = @PREFIX@_PLAN_OK;
    }
  } else if (ipopt == Maximum_Iterations_Exceeded) {
    say(out, @PREFIX@_PLAN_MAX_ITERATIONS, "IPOPT stopped at its iteration limit");
  } else if (ipopt == Infeasible_Problem_Detected) {
    say(out, @PREFIX@_PLAN_INFEASIBLE, "IPOPT found the problem locally infeasible");
  } else {
    snprintf(out->message, sizeof out->message, "IPOPT failed (ApplicationReturnStatus %d)", ipopt);
    out->status = @PREFIX@_PLAN_SOLVER_FAILED;
  }
done:
  work_free(&work);
  free(problem);
  free(x);
  free(g);
  return out->status;
}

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
    default: return "unknown";
  }
}
