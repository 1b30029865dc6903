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
 *   7. the nodes' t, q, qd, qdd, the intervals' jerk and the efforts from the solution.
 * With drives, step 3 is plan_poly4567's with friction: the limits tightened by the drives,
 * the effort bound by bisection, the envelope and thermal stretches on a 1 kHz resampling.
 */
#include <math.h>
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

/* ------------------------------------------------------------------ generated functions */

struct work {
  const double **arg;
  double **res, *w;
  casadi_int *iw;
};

static void dynamics(struct work *work, const double *q, const double *qd, const double *qdd,
                     double payload, double *tau)
{
  work->arg[0] = q; work->arg[1] = qd; work->arg[2] = qdd; work->arg[3] = &payload;
  work->res[0] = tau;
  @prefix@_plan_inverse_dynamics(work->arg, work->res, work->iw, work->w, 0);
}

static void friction(struct work *work, const double *qd, double payload, double *tau)
{
  work->arg[0] = qd; work->arg[1] = &payload;
  work->res[0] = tau;
  @prefix@_plan_friction(work->arg, work->res, work->iw, work->w, 0);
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

/* JointPolynomial.evaluate: q, qd, qdd of the move start -> end lasting duration, at t. */
static void polynomial(const double start[NJ], const double end[NJ], double duration, double t,
                       double q[NJ], double qd[NJ], double qdd[NJ])
{
  double sigma = t / duration, s0 = profile(sigma, 0), s1 = profile(sigma, 1) / duration;
  double s2 = profile(sigma, 2) / (duration * duration);
  int j;
  for (j = 0; j < NJ; ++j) {
    double step = end[j] - start[j];
    q[j] = start[j] + s0 * step;
    qd[j] = s1 * step;
    qdd[j] = s2 * step;
  }
}

/* The efforts' largest excess beyond their limits at duration T, with friction
 * (poly4567._friction_duration's excess): A / T^2 + g + friction(qd_1 / T). */
static double effort_excess(double duration, const double *dynamic, const double *gravity,
                            const double *velocity, double payload, struct work *work)
{
  double worst = -INFINITY, qd[NJ], tau_f[NJ];
  int s, j;
  for (s = 0; s < PROFILE_SAMPLES; ++s) {
    for (j = 0; j < NJ; ++j) qd[j] = velocity[s * NJ + j] / duration;
    friction(work, qd, payload, tau_f);
    for (j = 0; j < NJ; ++j) {
      double tau = dynamic[s * NJ + j] / (duration * duration) + gravity[s * NJ + j] + tau_f[j];
      worst = fmax(worst, fmax(tau - EFFORT_LIMIT[j][1], EFFORT_LIMIT[j][0] - tau));
    }
  }
  return worst;
}

/* poly4567._friction_duration: the shortest duration >= shortest whose efforts with
 * friction fit, by doubling and bisection; -3 when none up to 2^MAX_DOUBLINGS does. */
static double friction_duration(double shortest, const double *dynamic, const double *gravity,
                                const double *velocity, double payload, struct work *work)
{
  double low = shortest, high = 2.0 * shortest;
  int k;
  if (effort_excess(shortest, dynamic, gravity, velocity, payload, work) <= 0.0) return shortest;
  for (k = 0; k < MAX_DOUBLINGS; ++k) {
    if (effort_excess(high, dynamic, gravity, velocity, payload, work) <= 0.0) break;
    low = high;
    high = 2.0 * high;
  }
  if (k == MAX_DOUBLINGS) return -3.0;
  while (high - low > DURATION_TOLERANCE * low) {
    double middle = 0.5 * (low + high);
    if (effort_excess(middle, dynamic, gravity, velocity, payload, work) <= 0.0) high = middle;
    else low = middle;
  }
  return high;
}

/* poly4567.shortest_duration: 0 when the segment does not move, -1 if gravity alone
 * exceeds an effort limit on it, -2 out of memory, -3 if no duration keeps the efforts
 * with the drives' friction within their limits. */
static double shortest_duration(const double start[NJ], const double end[NJ], double payload,
                                struct work *work)
{
  double delta[NJ], step[NJ], duration = 0.0, largest = 0.0, per_joint[NJ];
  double *gravity, *dynamic, *velocity;
  const double *limit_of[3] = {VELOCITY_MAGNITUDE, ACCELERATION_MAGNITUDE, JERK_MAGNITUDE};
  int j, s, order, moves = 0, rubs = 0;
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
  gravity = malloc(sizeof(double) * 3 * PROFILE_SAMPLES * NJ);
  if (gravity == NULL) return -2.0;
  dynamic = gravity + PROFILE_SAMPLES * NJ;
  velocity = dynamic + PROFILE_SAMPLES * NJ;
  for (s = 0; s < PROFILE_SAMPLES; ++s) {
    double sigma = (double) s / (PROFILE_SAMPLES - 1), q[NJ], qdd[NJ], zero[NJ], tau_f[NJ];
    double *qd = velocity + s * NJ, s0 = profile(sigma, 0), s1 = profile(sigma, 1),
           s2 = profile(sigma, 2);
    for (j = 0; j < NJ; ++j) {
      q[j] = start[j] + s0 * step[j];
      qd[j] = s1 * step[j];
      qdd[j] = s2 * step[j];
      zero[j] = 0.0;
    }
    dynamics(work, q, zero, zero, payload, gravity + s * NJ);
    dynamics(work, q, qd, qdd, payload, dynamic + s * NJ);
    friction(work, qd, payload, tau_f);  /* at T = 1 s; 0 without drives */
    for (j = 0; j < NJ; ++j) {
      double g = gravity[s * NJ + j];
      if (g > EFFORT_LIMIT[j][1] || g < EFFORT_LIMIT[j][0]) {
        free(gravity);
        return -1.0;
      }
      if (tau_f[j] != 0.0) rubs = 1;
      dynamic[s * NJ + j] = dynamic[s * NJ + j] - g - tau_f[j];
      largest = fmax(largest, fabs(dynamic[s * NJ + j]));
    }
  }
  if (rubs) {
    /* Friction is not of the A / T^2 + g form: bisection on T, not the closed form. */
    duration = friction_duration(duration, dynamic, gravity, velocity, payload, work);
    free(gravity);
    return duration;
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

/* ------------------------------------------------------------------ the drives' stretches */

#if HAS_ENVELOPE || HAS_THERMAL
/* limit_check.check_limits's resampling: the uniform samples of a duration. */
static int sample_count(double duration)
{
  int count = (int) ceil(duration * VERIFY_RATE_HZ) + 1;
  return count > MIN_VERIFY_SAMPLES ? count : MIN_VERIFY_SAMPLES;
}

/* poly4567._shortest_stretch: the smallest factor >= 1 that fits, to STRETCH_TOLERANCE
 * relative; -1 beyond 2^MAX_DOUBLINGS. */
struct stretch {
  const double (*waypoints)[NJ];
  const double *durations;
  int first, count;  /* the segments checked together */
  double payload;
  struct work *work;
};

static double shortest_stretch(int (*fits)(const struct stretch *, double),
                               const struct stretch *stretch)
{
  double low = 1.0, high = 2.0;
  int k;
  if (fits(stretch, 1.0)) return 1.0;
  for (k = 0; k < MAX_DOUBLINGS; ++k) {
    if (fits(stretch, high)) break;
    low = high;
    high = 2.0 * high;
  }
  if (k == MAX_DOUBLINGS) return -1.0;
  while (high - low > STRETCH_TOLERANCE * low) {
    double middle = 0.5 * (low + high);
    if (fits(stretch, middle)) high = middle;
    else low = middle;
  }
  return high;
}
#endif

#if HAS_ENVELOPE
/* drives.torque_envelope: the motor's peak torque, falling above the corner speed. */
static double torque_envelope(int j, double speed)
{
  double peak = DRIVE_PEAK_TORQUE[j], corner = DRIVE_CORNER_SPEED[j], top = DRIVE_MAX_SPEED[j];
  double envelope = peak;
  speed = fabs(speed);
  if (isfinite(top)) {
    if (speed > corner && corner < top) envelope = peak * (top - speed) / (top - corner);
    if (speed >= top) envelope = 0.0;
  }
  return envelope;
}

/* Whether one segment, stretched by factor, keeps its motor torques within the envelope
 * on the 1 kHz resampling (poly4567._fits with "envelope"). */
static int envelope_fits(const struct stretch *stretch, double factor)
{
  const double *start = stretch->waypoints[stretch->first], *end = stretch->waypoints[stretch->first + 1];
  double duration = factor * stretch->durations[stretch->first], q[NJ], qd[NJ], qdd[NJ], tau[NJ];
  int count = sample_count(duration), i, j;
  for (i = 0; i < count; ++i) {
    double t = i == count - 1 ? duration : i * (duration / (count - 1));  /* numpy.linspace */
    polynomial(start, end, duration, t, q, qd, qdd);
    dynamics(stretch->work, q, qd, qdd, stretch->payload, tau);
    for (j = 0; j < NJ; ++j) {
      double torque = tau[j] / DRIVE_GEAR_RATIO[j], speed = qd[j] * DRIVE_GEAR_RATIO[j];
      if (!isfinite(DRIVE_PEAK_TORQUE[j])) continue;
      if (1.0 + (fabs(torque) - torque_envelope(j, speed)) / DRIVE_PEAK_TORQUE[j] > 1.0) return 0;
    }
  }
  return 1;
}
#endif

#if HAS_THERMAL
/* Whether the segments, each stretched by factor and joined, keep every RMS motor torque
 * (the cycle repeated back to back) within its rated torque on the 1 kHz resampling and
 * the joins (poly4567._fits with "thermal", drives.rms_motor_torque). */
static int thermal_fits(const struct stretch *stretch, double factor)
{
  double starts[4], total, step, previous = 0.0, torque[NJ], squares[NJ], q[NJ], qd[NJ], qdd[NJ];
  double tau[NJ], last[NJ];
  int count, i = 0, knot = 0, have = 0, k, j;
  starts[0] = 0.0;
  for (k = 0; k < stretch->count; ++k) starts[k + 1] = starts[k] + factor * stretch->durations[k];
  total = starts[stretch->count];
  count = sample_count(total);
  step = total / (count - 1);
  for (j = 0; j < NJ; ++j) squares[j] = 0.0;
  while (i < count || knot <= stretch->count) {  /* numpy.union1d of the grid and the joins */
    double uniform = i < count ? (i == count - 1 ? total : i * step) : INFINITY;
    double join = knot <= stretch->count ? starts[knot] : INFINITY, t;
    int segment = 0;
    if (uniform < join) { t = uniform; ++i; }
    else if (join < uniform) { t = join; ++knot; }
    else { t = uniform; ++i; ++knot; }
    while (segment + 1 < stretch->count && starts[segment + 1] <= t) ++segment;
    polynomial(stretch->waypoints[segment], stretch->waypoints[segment + 1],
               factor * stretch->durations[segment], t - starts[segment], q, qd, qdd);
    dynamics(stretch->work, q, qd, qdd, stretch->payload, tau);
    for (j = 0; j < NJ; ++j) {
      torque[j] = tau[j] / DRIVE_GEAR_RATIO[j];
      if (have) squares[j] += (t - previous) * (last[j] * last[j] + last[j] * torque[j] + torque[j] * torque[j]) / 3.0;
      last[j] = torque[j];
    }
    previous = t;
    have = 1;
  }
  for (j = 0; j < NJ; ++j) {
    if (isfinite(DRIVE_RATED_TORQUE[j]) && sqrt(squares[j] / total) / DRIVE_RATED_TORQUE[j] > 1.0)
      return 0;
  }
  return 1;
}
#endif

/* plan_poly4567's segment durations through the four via points: each segment's
 * shortest, stretched for the drive envelope, then all for the thermal limit. 0, or -1
 * with out's status and message set. */
static int segment_durations(const double waypoints[4][NJ], double payload, struct work *work,
                             double segments[3], @prefix@_plan_result *out)
{
  int k;
  for (k = 0; k < 3; ++k) {
    segments[k] = shortest_duration(waypoints[k], waypoints[k + 1], payload, work);
    if (segments[k] == -2.0) { say(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory"); return -1; }
    if (segments[k] == -1.0) { say(out, @PREFIX@_PLAN_NO_GUESS, "payload: gravity alone exceeds an effort limit on the way"); return -1; }
    if (segments[k] == -3.0) { say(out, @PREFIX@_PLAN_NO_GUESS, "payload: no duration keeps the efforts with the drives' friction within their limits"); return -1; }
    if (segments[k] == 0.0) { say(out, @PREFIX@_PLAN_NO_GUESS, "pick, place, lift: a segment of the motion does not move"); return -1; }
#if HAS_ENVELOPE
    {
      struct stretch stretch = {waypoints, segments, k, 1, payload, work};
      double factor = shortest_stretch(envelope_fits, &stretch);
      if (factor < 0.0) { say(out, @PREFIX@_PLAN_NO_GUESS, "payload: no stretch of the guess brings the motor torques within the envelope"); return -1; }
      if (factor > 1.0) segments[k] *= factor;
    }
#endif
  }
#if HAS_THERMAL
  {
    struct stretch stretch = {waypoints, segments, 0, 3, payload, work};
    double factor = shortest_stretch(thermal_fits, &stretch);
    if (factor < 0.0) { say(out, @PREFIX@_PLAN_NO_GUESS, "payload: no stretch of the guess brings the RMS motor torques within their rated torques"); return -1; }
    for (k = 0; k < 3; ++k) segments[k] *= factor;
  }
#endif
  return 0;
}

/* ------------------------------------------------------------------ the NLP's numbers */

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
                   int size, const double *features, double *values)
{
  int k;
  memcpy(values, constant, sizeof(double) * size);
  for (k = 0; k < count; ++k) values[terms[k].entry] += terms[k].coefficient * features[terms[k].feature];
}

/* One stage's NLP: its time scale (s), bounds, parameters and initial guess. */
struct problem {
  double time_scale;
  int rows;  /* N_ROWS or N_SMOOTH_ROWS */
  double lbx[N_VARIABLES], ubx[N_VARIABLES], lbg[N_ROWS_MAX], ubg[N_ROWS_MAX], p[N_PARAMETERS];
  double w0[N_VARIABLES];
};

/* The task's features (task_dependence.task_features); yaws NULL for stage 1. */
static void task_features(const double pick[3], const double place[3], double lift,
                          double payload, double time_scale, const double *yaws,
                          double features[N_SMOOTHING_FEATURES])
{
  int k;
  features[0] = 1.0;
  for (k = 0; k < 3; ++k) {
    features[1 + k] = pick[k];
    features[4 + k] = place[k];
  }
  features[7] = lift;
  features[8] = fmax(pick[2], place[2]) + lift;
  features[9] = payload;
  features[10] = time_scale;
  features[11] = 1.0 / time_scale;
  features[12] = yaws != NULL ? yaws[0] : 0.0;
  features[13] = yaws != NULL ? yaws[1] : 0.0;
}

static void stage_one_numbers(const double *features, struct problem *problem)
{
  problem->rows = N_ROWS;
  affine(LBX_CONSTANT, LBX_TERMS, LBX_TERM_COUNT, N_VARIABLES, features, problem->lbx);
  affine(UBX_CONSTANT, UBX_TERMS, UBX_TERM_COUNT, N_VARIABLES, features, problem->ubx);
  affine(LBG_CONSTANT, LBG_TERMS, LBG_TERM_COUNT, N_ROWS, features, problem->lbg);
  affine(UBG_CONSTANT, UBG_TERMS, UBG_TERM_COUNT, N_ROWS, features, problem->ubg);
  affine(P_CONSTANT, P_TERMS, P_TERM_COUNT, N_PARAMETERS, features, problem->p);
}

static void smoothing_numbers(const double *features, struct problem *problem)
{
  problem->rows = N_SMOOTH_ROWS;
  affine(SMOOTH_LBX_CONSTANT, SMOOTH_LBX_TERMS, SMOOTH_LBX_TERM_COUNT, N_VARIABLES, features, problem->lbx);
  affine(SMOOTH_UBX_CONSTANT, SMOOTH_UBX_TERMS, SMOOTH_UBX_TERM_COUNT, N_VARIABLES, features, problem->ubx);
  affine(SMOOTH_LBG_CONSTANT, SMOOTH_LBG_TERMS, SMOOTH_LBG_TERM_COUNT, N_SMOOTH_ROWS, features, problem->lbg);
  affine(SMOOTH_UBG_CONSTANT, SMOOTH_UBG_TERMS, SMOOTH_UBG_TERM_COUNT, N_SMOOTH_ROWS, features, problem->ubg);
  affine(SMOOTH_P_CONSTANT, SMOOTH_P_TERMS, SMOOTH_P_TERM_COUNT, N_PARAMETERS, features, problem->p);
}

/* Transcription.pack: the scaled variables from the nodes' physical values, with the
 * jerk on each interval the difference of its accelerations (Transcription.initial_guess),
 * the yaw-step slacks the steps' magnitudes and the travel their running sum, and the
 * thermal states the running Simpson sums of (tau_m / tau_rated)^2 over the time scale. */
static void pack(struct problem *problem, const double t[NI + 1], const double q[][NJ],
                 const double qd[][NJ], const double qdd[][NJ],
                 const double phase_durations[3], const double yaws[2], double payload,
                 struct work *work)
{
  double travel = 0.0, heat[THERMAL_COUNT > 0 ? THERMAL_COUNT : 1];
  int k, j;
  for (j = 0; j < THERMAL_COUNT; ++j) heat[j] = 0.0;
  for (k = 0; k <= NI; ++k) {
    double *state = problem->w0 + k * (STATE_SIZE + CONTROL_SIZE);
    for (j = 0; j < NJ; ++j) {
      state[STATE_Q + j] = q[k][j];
      state[STATE_QD + j] = qd[k][j] / problem->p[P_VELOCITY_SCALE + j];
      state[STATE_QDD + j] = qdd[k][j] / problem->p[P_ACCELERATION_SCALE + j];
    }
    for (j = 0; j < 3; ++j) state[STATE_DURATIONS + j] = phase_durations[j] / problem->time_scale;
    state[STATE_YAWS] = yaws[0];
    state[STATE_YAWS + 1] = yaws[1];
    state[STATE_TRAVEL] = travel;
    for (j = 0; j < THERMAL_COUNT; ++j) state[STATE_THERMAL + j] = heat[j];
    if (k < NI) {
      double *control = state + STATE_SIZE, jerk[NJ], steps[YAW_STEP_COUNT], h = t[k + 1] - t[k],
             interval_travel = 0.0, loads[THERMAL_COUNT > 0 ? THERMAL_COUNT : 1];
      for (j = 0; j < CONTROL_SIZE; ++j) control[j] = 0.0;
      for (j = 0; j < NJ; ++j) {
        jerk[j] = (qdd[k + 1][j] - qdd[k][j]) / h;
        control[CONTROL_JERK + j] = jerk[j] / problem->p[P_JERK_SCALE + j];
      }
      work->arg[0] = q[k]; work->arg[1] = qd[k]; work->arg[2] = qdd[k];
      work->arg[3] = jerk; work->arg[4] = &h;
      work->res[0] = steps;
      @prefix@_plan_yaw_steps(work->arg, work->res, work->iw, work->w, 0);
      for (j = 0; j < YAW_STEP_COUNT; ++j) {
        control[CONTROL_YAW_STEPS + j] = fabs(steps[j]);
        interval_travel += fabs(steps[j]);
      }
      travel += interval_travel;
      if (THERMAL_COUNT > 0) {
        work->arg[0] = q[k]; work->arg[1] = qd[k]; work->arg[2] = qdd[k];
        work->arg[3] = jerk; work->arg[4] = &h; work->arg[5] = &payload;
        work->res[0] = loads;
        @prefix@_plan_thermal_step(work->arg, work->res, work->iw, work->w, 0);
        for (j = 0; j < THERMAL_COUNT; ++j) heat[j] += loads[j] / problem->time_scale;
      }
    }
  }
  for (k = 0; k < N_VARIABLES; ++k) problem->w0[k] = clip(problem->w0[k], problem->lbx[k], problem->ubx[k]);
}

/* ------------------------------------------------------------------ the API */

static int check_task(const double pick[3], const double place[3], double lift, double payload,
                      @prefix@_plan_result *out)
{
  int k;
  if (pick == NULL || place == NULL) {
    say(out, @PREFIX@_PLAN_INVALID_INPUT, "pick, place: expected two arrays of 3 coordinates (m), got NULL");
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

typedef int (*work_size)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

static int work_alloc(struct work *work)
{
  static const work_size SIZES[6] = {
    @prefix@_plan_solver_work, @prefix@_plan_smooth_solver_work,
    @prefix@_plan_inverse_dynamics_work, @prefix@_plan_friction_work,
    @prefix@_plan_yaw_steps_work, @prefix@_plan_thermal_step_work};
  casadi_int sz_arg = 0, sz_res = 0, sz_iw = 1, sz_w = 1, a, r, i, ww;
  int k;
  for (k = 0; k < 6; ++k) {
    SIZES[k](&a, &r, &i, &ww);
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

/* Steps 1-5 without the solve: stage 1's numbers and its initial guess. */
static int set_up(const double pick[3], const double place[3], double lift, double payload,
                  struct problem *problem, struct work *work, @prefix@_plan_result *out)
{
  double points[4][3], waypoints[4][NJ], segments[3], features[N_SMOOTHING_FEATURES], yaws[2];
  double t[NI + 1], q[NI + 1][NJ], qd[NI + 1][NJ], qdd[NI + 1][NJ], starts[4];
  int k, branch, found = -1;
  if (check_task(pick, place, lift, payload, out) != 0) return -1;
  for (k = 0; k < 3; ++k) {
    points[0][k] = pick[k];
    points[1][k] = pick[k];
    points[2][k] = place[k];
    points[3][k] = place[k];
  }
  points[1][2] = points[2][2] = fmax(pick[2], place[2]) + lift;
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
  if (segment_durations((const double (*)[NJ]) waypoints, payload, work, segments, out) != 0) return -1;
  problem->time_scale = segments[0] + segments[1] + segments[2];
  out->guess_duration_s = problem->time_scale;
  task_features(pick, place, lift, payload, problem->time_scale, NULL, features);
  stage_one_numbers(features, problem);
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
  yaws[0] = tool_yaw(q[0]);
  yaws[1] = tool_yaw(q[NI]);
  pack(problem, t, (const double (*)[NJ]) q, (const double (*)[NJ]) qd,
       (const double (*)[NJ]) qdd, segments, yaws, payload, work);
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
  } else if (problem == NULL || work_alloc(&work) != 0) {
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

/* A generated solver: the function, its memory and IPOPT's status of a memory slot. */
struct solver {
  int (*solve)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
  int (*checkout)(void);
  void (*release)(int);
  int (*return_status)(int);
};

static const struct solver STAGE_ONE = {
  @prefix@_plan_solver, @prefix@_plan_solver_checkout, @prefix@_plan_solver_release,
  @prefix@_plan_solver_return_status};
static const struct solver SMOOTHING = {
  @prefix@_plan_smooth_solver, @prefix@_plan_smooth_solver_checkout,
  @prefix@_plan_smooth_solver_release, @prefix@_plan_smooth_solver_return_status};

/* What one solve gave: a status of @prefix@_plan_status, with a message. */
struct outcome {
  int status, ipopt, evaluated;  /* evaluated: the solver ran and its functions evaluated */
  double seconds, violation, cost;
  char message[120];
};

/* Solve one stage from problem->w0 into x (scaled variables); the status as
 * solve.py's _status: IPOPT's, and infeasible beyond FEASIBILITY_TOLERANCE. */
static void solve(const struct solver *solver, const struct problem *problem, struct work *work,
                  double *x, double *g, struct outcome *outcome)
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
  work->arg[6] = NULL; work->arg[7] = NULL;
  work->res[0] = x; work->res[1] = &outcome->cost; work->res[2] = g;
  work->res[3] = NULL; work->res[4] = NULL; work->res[5] = NULL;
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

/* Transcription.unpack and the efforts: the solution's nodes into out. */
static void unpack(const double *x, const struct problem *problem, double payload,
                   struct work *work, @prefix@_plan_result *out)
{
  int k, j;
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
    dynamics(work, out->q[k], out->qd[k], out->qdd[k], payload, out->tau[k]);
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
  int j;
  memcpy(q, out->q, sizeof q);
  memcpy(qd, out->qd, sizeof qd);
  memcpy(qdd, out->qdd, sizeof qdd);
  for (j = 0; j < NJ; ++j) {  /* trajectory.piecewise_constant_jerk at the last node */
    const double *a = out->q[NI - 1], *v = out->qd[NI - 1], *c = out->qdd[NI - 1], *u = out->jerk[NI - 1];
    q[NI][j] = a[j] + v[j] * dt + c[j] * (dt * dt) / 2 + u[j] * pow(dt, 3.0) / 6;
    qd[NI][j] = v[j] + c[j] * dt + u[j] * (dt * dt) / 2;
    qdd[NI][j] = c[j] + u[j] * dt;
  }
  problem->time_scale = out->phase_durations_s[0] + out->phase_durations_s[1] + out->phase_durations_s[2];
  yaws[0] = tool_yaw(q[0]);
  yaws[1] = tool_yaw(q[NI]);
  task_features(pick, place, lift, payload, problem->time_scale, yaws, features);
  smoothing_numbers(features, problem);
  pack(problem, out->t, (const double (*)[NJ]) q, (const double (*)[NJ]) qd,
       (const double (*)[NJ]) qdd, out->phase_durations_s, yaws, payload, work);
}

static int plan(const double pick[3], const double place[3], double lift, double payload,
                int smooth, @prefix@_plan_result *out)
{
  struct problem *problem;
  struct work work = {0, 0, 0, 0};
  struct outcome outcome;
  double *x = NULL, *g = NULL;
  if (out == NULL) return @PREFIX@_PLAN_INVALID_INPUT;
  memset(out, 0, sizeof *out);
  problem = malloc(sizeof *problem);
  x = malloc(sizeof(double) * N_VARIABLES);
  g = malloc(sizeof(double) * N_ROWS_MAX);
  if (problem == NULL || x == NULL || g == NULL || work_alloc(&work) != 0) {
    say(out, @PREFIX@_PLAN_OUT_OF_MEMORY, "out of memory");
    goto done;
  }
  if (set_up(pick, place, lift, payload, problem, &work, out) != 0) goto done;
  solve(&STAGE_ONE, problem, &work, x, g, &outcome);
  out->solve_time_s = outcome.seconds;
  out->solver_return_status = outcome.ipopt;
  out->max_constraint_violation = outcome.violation;
  out->cost = outcome.cost;
  if (!outcome.evaluated) {
    say(out, outcome.status, outcome.message);
    goto done;
  }
  unpack(x, problem, payload, &work, out);
  out->minimum_time_s = out->duration_s;
  if (outcome.status != @PREFIX@_PLAN_OK) {
    say(out, outcome.status, outcome.message);
    goto done;
  }
  snprintf(out->message, sizeof out->message, "IPOPT converged: minimum time %.6g s", out->minimum_time_s);
  out->status = @PREFIX@_PLAN_OK;
  if (!smooth) goto done;
  smoothing_problem(pick, place, lift, payload, out, problem, &work);
  solve(&SMOOTHING, problem, &work, x, g, &outcome);
  out->solve_time_s += outcome.seconds;
  out->smoothing_status = outcome.status;
  out->smoothing_return_status = outcome.ipopt;
  if (outcome.status != @PREFIX@_PLAN_OK) {
    /* As the library: the fastest motion is kept, and the message says why. */
    snprintf(out->message, sizeof out->message, "minimum time %.6g s; the smoothing stage failed (%s: %s), kept the fastest",
             out->minimum_time_s, @prefix@_plan_status_name(outcome.status), outcome.message);
    goto done;
  }
  unpack(x, problem, payload, &work, out);
  out->smoothed = 1;
  out->max_constraint_violation = outcome.violation;
  out->smoothing_cost = outcome.cost;
  snprintf(out->message, sizeof out->message, "minimum time %.6g s; smoothed within %.3g %% to %.6g s",
           out->minimum_time_s, 100.0 * TIME_SLACK, out->duration_s);
done:
  work_free(&work);
  free(problem);
  free(x);
  free(g);
  return out->status;
}

int @prefix@_plan(const double pick[3], const double place[3], double lift, double payload,
                  @prefix@_plan_result *result)
{
  return plan(pick, place, lift, payload, 1, result);
}

int @prefix@_plan_minimum_time(const double pick[3], const double place[3], double lift,
                               double payload, @prefix@_plan_result *result)
{
  return plan(pick, place, lift, payload, 0, result);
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
