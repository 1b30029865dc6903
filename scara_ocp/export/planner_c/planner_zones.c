/* The keep-out zones' checks at the stops, part of @prefix@_planner.c
 * (scara_ocp/export/planner_c/planner_zones.c): the zones are fixed at export time and
 * their rows are in the NLPs; here a stop inside a zone is refused (the tasks'
 * check_zones) and a branch whose body at a stop is inside one is not taken
 * (via_points._clear_at_stops), from the exact distances CasADi generated from the
 * library's own expressions (keep_out.py, no smoothing) and each link segment's smallest
 * distance (keep_out.segment_minimum's search), with the library's rule: inside
 * where below KEEP_OUT_INSIDE_BELOW (keep_out.INSIDE_BELOW_M, 0: the surface is outside). */

#if KEEP_OUT_ZONES > 0
/* Each zone's exact distance to a point, m, negative inside: keep_out.py's
 * signed_distance, the same arithmetic. */
static void zone_distances(struct work *work, const double point[3], double distances[KEEP_OUT_ZONES])
{
  work->arg[0] = point;
  work->res[0] = distances;
  @prefix@_plan_zone_distances(work->arg, work->res, work->iw, work->w, 0);
}

/* check_zones: 0, or -1 with message set when a zone contains one of the count points
 * (labels[k], or "stops[k]" when labels is NULL), zone by zone as the library checks. */
static int points_clear(struct work *work, const double (*points)[3], int count,
                        const char *const *labels, char *message, size_t size)
{
  double distances[KEEP_OUT_ZONES];
  int z, k;
  for (z = 0; z < KEEP_OUT_ZONES; ++z) {
    for (k = 0; k < count; ++k) {
      char x[32], y[32], h[32], label[32];
      int m, finite = 1;
      for (m = 0; m < 3; ++m) finite = finite && isfinite(points[k][m]);
      if (!finite) continue;  /* left to the coordinates' own check */
      zone_distances(work, points[k], distances);
      if (distances[z] < KEEP_OUT_INSIDE_BELOW) {
        if (labels != NULL) snprintf(label, sizeof label, "%s", labels[k]);
        else snprintf(label, sizeof label, "stops[%d]", k);
        snprintf(message, size, "keep_out[%d]: the %s contains %s at [%s, %s, %s] m", z,
                 KEEP_OUT_DESCRIPTION[z], label, shortest(points[k][0], x),
                 shortest(points[k][1], y), shortest(points[k][2], h));
        return -1;
      }
    }
  }
  return 0;
}

/* Zone z's distance at the fraction t along the segment a -> b, m. */
static double distance_along(struct work *work, int z, const double a[3], const double b[3], double t)
{
  double point[3], distances[KEEP_OUT_ZONES];
  int m;
  for (m = 0; m < 3; ++m) point[m] = a[m] + t * (b[m] - a[m]);
  zone_distances(work, point, distances);
  return distances[z];
}

/* keep_out.segment_minimum: zone z's smallest distance along the segment a -> b, m (exact:
 * the distance is convex along a line), by the same golden-section steps, one new
 * distance each. */
static double segment_minimum(struct work *work, int z, const double a[3], const double b[3])
{
  double low = 0.0, high = 1.0, left = 1.0 - INVERSE_GOLDEN, right = INVERSE_GOLDEN;
  double at_left = distance_along(work, z, a, b, left), at_right = distance_along(work, z, a, b, right);
  int step;
  for (step = 0; step < GOLDEN_STEPS; ++step) {
    if (at_left < at_right) {  /* the minimum is in [low, right] */
      high = right;
      right = left;
      at_right = at_left;
      left = high - INVERSE_GOLDEN * (high - low);
      at_left = distance_along(work, z, a, b, left);
    } else {                   /* in [left, high] */
      low = left;
      left = right;
      at_left = at_right;
      right = low + INVERSE_GOLDEN * (high - low);
      at_right = distance_along(work, z, a, b, right);
    }
  }
  return fmin(fmin(at_left, at_right), fmin(distance_along(work, z, a, b, 0.0),
                                            distance_along(work, z, a, b, 1.0)));
}

/* keep_out.clearances at one configuration: per zone, each link's clearance (its two
 * segments' smallest distance less its radius) and the tool point's, m. */
static void body_clearances(struct work *work, const double q[NJ], double clearance[KEEP_OUT_ZONES][NJ + 1])
{
  double vertices[2 * NJ + 1][3], distances[KEEP_OUT_ZONES];
  int z, i;
  work->arg[0] = q;
  work->res[0] = &vertices[0][0];  /* (3, 2n + 1) column-major: vertex k is vertices[k] */
  @prefix@_plan_link_vertices(work->arg, work->res, work->iw, work->w, 0);
  zone_distances(work, vertices[2 * NJ], distances);
  for (z = 0; z < KEEP_OUT_ZONES; ++z) {
    for (i = 0; i < NJ; ++i)
      clearance[z][i] = fmin(segment_minimum(work, z, vertices[2 * i], vertices[2 * i + 1]),
                             segment_minimum(work, z, vertices[2 * i + 1], vertices[2 * i + 2]))
                        - LINK_RADIUS[i];
    clearance[z][NJ] = distances[z];
  }
}

/* via_points._clear_at_stops at one stop: 0, or -1 with message set when the robot's
 * body in configuration q is inside a zone (the part closest to being outside named). */
static int body_clear(struct work *work, const double q[NJ], const char *label, char *message,
                      size_t size)
{
  double least[KEEP_OUT_ZONES][NJ + 1];
  int z, p;
  body_clearances(work, q, least);
  for (z = 0; z < KEEP_OUT_ZONES; ++z) {
    int part = 0;
    for (p = 1; p <= NJ; ++p)
      if (least[z][p] < least[z][part]) part = p;
    if (least[z][part] < KEEP_OUT_INSIDE_BELOW) {
      snprintf(message, size, "keep_out[%d]: the %s contains the robot's %s at %s (%.3g mm inside)",
               z, KEEP_OUT_DESCRIPTION[z], KEEP_OUT_PART[part], label, -least[z][part] * 1e3);
      return -1;
    }
  }
  return 0;
}
#endif

#if KEEP_OUT_ZONES > 0
/* Where a motion is least clear of the zones on its resampling: the clearance (m,
 * negative inside), the zone and body part, the time (s) and the interval it is in. */
struct least_clearance {
  double clearance, time_s;
  int zone, part, interval;
};

/* clearance.py's clearance_figures on the verification's resampling, for the nodes'
 * motion between its first and last node times t[0], t[intervals] (s, on a clock that
 * starts at 0 and runs duration s): every sample of the uniform VERIFY_RATE_HZ grid over
 * [0, duration] (Trajectory.sample's) in that span, each on the exact cubic of its interval
 * (piecewise_constant_jerk: q_k + qd_k s + qdd_k s^2/2 + jerk_k s^3/6), its body's exact
 * clearances (body_clearances). least is updated where a sample is less clear. */
static void resampled_clearance(struct work *work, const double *t, const double (*q)[NJ],
                                const double (*qd)[NJ], const double (*qdd)[NJ],
                                const double (*jerk)[NJ], int intervals, double duration,
                                struct least_clearance *least)
{
  double clearance[KEEP_OUT_ZONES][NJ + 1], at[NJ];
  int count = (int) ceil(duration * VERIFY_RATE_HZ) + 1, i, k = 0, j, z, p;
  double step;
  if (count < 2) count = 2;
  step = duration / (count - 1);
  for (i = (int) floor(t[0] / step); i < count; ++i) {
    double time = i == count - 1 ? duration : i * step, s;
    if (time < t[0]) continue;
    if (time > t[intervals]) break;
    while (k < intervals - 1 && t[k + 1] <= time) ++k;
    s = time - t[k];
    for (j = 0; j < NJ; ++j)
      at[j] = q[k][j] + s * (qd[k][j] + s * (qdd[k][j] / 2 + s * jerk[k][j] / 6));
    body_clearances(work, at, clearance);
    for (z = 0; z < KEEP_OUT_ZONES; ++z) {
      for (p = 0; p <= NJ; ++p) {
        if (clearance[z][p] < least->clearance) {
          least->clearance = clearance[z][p];
          least->time_s = time;
          least->zone = z;
          least->part = p;
          least->interval = k;
        }
      }
    }
  }
}

/* The one line of a motion that enters a zone (least->clearance below
 * KEEP_OUT_INSIDE_BELOW): which zone, the body part, how deep on the 1 kHz resampling and
 * when, and the nodes around that instant (at a node when it is one). The NLP's rows see
 * its nodes only, at 9 points per link segment: between two nodes, or between two
 * points, a zone can reach the body unseen. */
static void crossing_message(const struct least_clearance *least, const double *t, char *message,
                             size_t size)
{
  char where[64];
  if (fabs(least->time_s - t[least->interval]) <= 1e-12)
    snprintf(where, sizeof where, "at node %d", least->interval);
  else if (fabs(least->time_s - t[least->interval + 1]) <= 1e-12)
    snprintf(where, sizeof where, "at node %d", least->interval + 1);
  else
    snprintf(where, sizeof where, "between nodes %d and %d", least->interval, least->interval + 1);
  snprintf(message, size, "enters keep_out[%d]: the robot's %s is %.3g mm inside at t = %.4f s, %s "
           "(the rows see the nodes only, 9 points per link segment)", least->zone,
           KEEP_OUT_PART[least->part], -least->clearance * 1e3, least->time_s, where);
}

/* The plan's motion (its nodes in out): 0 when it keeps clear of every zone on the
 * resampling (clearance >= 0, the verification's and the studies' rule), else -1 with
 * the crossing's line in message. */
static int motion_clear(struct work *work, const @prefix@_plan_result *out, char *message,
                        size_t size)
{
  struct least_clearance least = {INFINITY, 0.0, 0, 0, 0};
  resampled_clearance(work, out->t, (const double (*)[NJ]) out->q, (const double (*)[NJ]) out->qd,
                      (const double (*)[NJ]) out->qdd, (const double (*)[NJ]) out->jerk, NI,
                      out->duration_s, &least);
  if (least.clearance >= KEEP_OUT_INSIDE_BELOW) return 0;
  crossing_message(&least, out->t, message, size);
  return -1;
}
#endif
