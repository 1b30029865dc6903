/* The closed-form IK and the via points, part of @prefix@_planner.c (export-planner
 * writes scara_ocp/export/planner_c/planner_ik.c in where planner.c says). */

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
  shortest = wrap_half_open_below(change);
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

/* PickAndPlace._waypoints on one branch: 0, or 1 + the index of the first via point out
 * of reach. start (NULL, or the configuration the previous leg of a cycle arrived in) is
 * then the pick's, and its yaw the pick yaw to keep. yaws (NULL: both free) are the given
 * pick and place yaws, rad, NaN where free; a free end takes the other end's yaw where it
 * reaches both its via points with it, else its own. */
static int waypoints_on_branch(const double points[4][3], int branch, const double *start,
                               const double *yaws, double waypoints[4][NJ])
{
  double q[NJ], pick_yaw = 0.0, place_yaw = 0.0;
  int pick_fixed = yaws != NULL && !isnan(yaws[0]), place_fixed = yaws != NULL && !isnan(yaws[1]);
  int pick_given, place_given, k;
  if (pick_fixed) {
    pick_yaw = yaws[0];
    pick_given = 1;
  } else {
    if (start != NULL) pick_yaw = wrap_half_open_above(tool_yaw(start));
    else if (place_fixed) pick_yaw = yaws[1];
    else if (inverse_kinematics(points[0], 0, 0.0, branch, q) != 0) return 1;
    else pick_yaw = wrap_half_open_above(tool_yaw(q));
    pick_given = inverse_kinematics(points[0], 1, pick_yaw, branch, q) == 0
                 && inverse_kinematics(points[1], 1, pick_yaw, branch, q) == 0;
  }
  if (place_fixed) {
    place_yaw = yaws[1];
    place_given = 1;
  } else {
    place_yaw = pick_yaw;
    place_given = pick_given && inverse_kinematics(points[3], 1, pick_yaw, branch, q) == 0
                  && inverse_kinematics(points[2], 1, pick_yaw, branch, q) == 0;
  }
  for (k = 0; k < 4; ++k) {
    int given = k < 2 ? pick_given : place_given;
    if (k == 0 && start != NULL) {
      memcpy(waypoints[0], start, sizeof waypoints[0]);
      continue;
    }
    if (inverse_kinematics(points[k], given, k < 2 ? pick_yaw : place_yaw, branch,
                           waypoints[k]) != 0)
      return 1 + k;
    if (k > 0) short_way(waypoints[k - 1], waypoints[k]);
  }
  return 0;
}
