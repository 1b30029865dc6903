/* The poly4567 initial guess and the drives' stretches of it, part of @prefix@_planner.c
 * (scara_ocp/export/planner_c/planner_guess.c). */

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
