/* The keep-out zones' checks at the stops, part of @prefix@_planner.c
 * (scara_ocp/export/planner_c/planner_zones.c): the zones are fixed at export time and
 * their rows are in the NLPs; here a stop inside a zone is refused (the tasks'
 * check_zones) and a branch whose body at a stop is inside one is not taken
 * (via_points._clear_at_stops), from the distances CasADi generated. */

#if KEEP_OUT_ZONES > 0
/* Each zone's distance to a point, m, negative inside. */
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
      if (distances[z] < 0.0) {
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

/* via_points._clear_at_stops at one stop: 0, or -1 with message set when the robot's
 * body in configuration q is inside a zone (the part closest to being outside named). */
static int body_clear(struct work *work, const double q[NJ], const char *label, char *message,
                      size_t size)
{
  double rows[KEEP_OUT_ROWS_PER_NODE], least[KEEP_OUT_ZONES][NJ + 1];
  int z, p, r;
  for (z = 0; z < KEEP_OUT_ZONES; ++z)
    for (p = 0; p <= NJ; ++p) least[z][p] = INFINITY;
  work->arg[0] = q;
  work->res[0] = rows;
  @prefix@_plan_body_clearances(work->arg, work->res, work->iw, work->w, 0);
  for (r = 0; r < KEEP_OUT_ROWS_PER_NODE; ++r) {
    double *slot = &least[KEEP_OUT_ROW_PART[r][0]][KEEP_OUT_ROW_PART[r][1]];
    *slot = fmin(*slot, rows[r]);
  }
  for (z = 0; z < KEEP_OUT_ZONES; ++z) {
    int part = 0;
    for (p = 1; p <= NJ; ++p)
      if (least[z][p] < least[z][part]) part = p;
    if (least[z][part] < 0.0) {
      snprintf(message, size, "keep_out[%d]: the %s contains the robot's %s at %s (%.3g mm inside)",
               z, KEEP_OUT_DESCRIPTION[z], KEEP_OUT_PART[part], label, -least[z][part] * 1e3);
      return -1;
    }
  }
  return 0;
}
#endif
