/* Successive picks, part of @prefix@_planner.c (scara_ocp/export/planner_c/planner_next.c):
 * a plan memory keeps each stage's solution (its nodes, its multipliers, its time scale),
 * and @prefix@_plan_next starts the next task's solve from it, as the library's
 * solve_ocp does when given a neighbour's result (scara_ocp.planning.ocp.neighbour):
 * the end configurations moved by least-norm steps onto the new pick and place, the yaw
 * held (@prefix@_plan_newton_step, the library's newton_step_function), the motion
 * between moved by the 4-5-6-7 blend of the two steps, and the multipliers as they are,
 * with IPOPT's warm-start options. Stage 1 is solved in the neighbour's time scale, as
 * the library; stage 2 in the new T*'s (the exported bound is (1 + TIME_SLACK) times the
 * time scale), its nodes re-packed, its multipliers the neighbour's. */

/* One stage's solution, kept for the next plan. */
struct kept_stage {
  int valid;
  double time_scale;  /* s */
  double t[NI + 1], q[NI + 1][NJ], qd[NI + 1][NJ], qdd[NI + 1][NJ];
  double phase_durations[3], yaws[2];
  double lam_x[N_VARIABLES], lam_g[N_ROWS_MAX];
};

struct @prefix@_plan_memory {
  struct kept_stage stage[2];  /* stage 1, the smoothing stage */
};

/* neighbour.moved_configuration: q nearest start with the tool at target (the yaw held);
 * 0, or -1 if the steps do not get within END_TOLERANCE. */
static int moved_configuration(const double start[NJ], const double target[3], double q[NJ],
                               struct work *work)
{
  double next[NJ], error = INFINITY;
  int k;
  memcpy(q, start, sizeof next);
  for (k = 0; k <= NEWTON_STEPS; ++k) {
    work->arg[0] = q; work->arg[1] = target;
    work->res[0] = next; work->res[1] = &error;
    if (@prefix@_plan_newton_step(work->arg, work->res, work->iw, work->w, 0) != 0) return -1;
    if (error <= END_TOLERANCE) return 0;
    memcpy(q, next, sizeof next);
  }
  return -1;
}

/* scara_layout.branch_of(q, phi_given=False): the sign of the elbow angle. */
static int elbow_branch(const double q[NJ])
{
  double a1 = IK_ANGLE_OFFSET[0], a2 = IK_ANGLE_OFFSET[1];
  int j;
  for (j = 0; j < NJ; ++j) {
    a1 += IK_ANGLE_SIGN[0][j] * q[j];
    a2 += IK_ANGLE_SIGN[1][j] * q[j];
  }
  return IK_ANGLE_SIGN[1][IK_ELBOW] * wrap_half_open_above(a2 - a1) >= 0.0 ? 1 : -1;
}

/* neighbour._on_the_task_branch: within the position limits (LIMIT_TOLERANCE) and on
 * the elbow branch of the reference configuration (the stage's own start). */
static int fits(const double q[NJ], const double reference[NJ])
{
  int j;
  for (j = 0; j < NJ; ++j)
    if (!(POSITION_LIMIT[j][0] - LIMIT_TOLERANCE <= q[j]
          && q[j] <= POSITION_LIMIT[j][1] + LIMIT_TOLERANCE)) return 0;
  return elbow_branch(q) == elbow_branch(reference);
}

/* neighbour.moved_nodes: problem->w0 from a kept solution moved onto the task's ends
 * (problem's bounds and parameters already set); 0, or -1 if an end cannot be moved
 * or leaves the branch of the stage's own start (own->w0: poly4567's via points, or
 * stage 1's optimum). */
static int moved_start(const struct kept_stage *kept, const double pick[3],
                       const double place[3], double payload, const struct problem *own,
                       struct problem *problem, struct work *work)
{
  double first[NJ], last[NJ], q[NI + 1][NJ], qd[NI + 1][NJ], qdd[NI + 1][NJ];
  double duration = kept->t[NI];
  const double *own_first = own->w0 + STATE_Q;
  const double *own_last = own->w0 + NI * (STATE_SIZE + CONTROL_SIZE) + STATE_Q;
  int k, j;
  if (moved_configuration(kept->q[0], pick, first, work) != 0
      || moved_configuration(kept->q[NI], place, last, work) != 0
      || !fits(first, own_first) || !fits(last, own_last)) return -1;
  for (j = 0; j < NJ; ++j) {
    first[j] -= kept->q[0][j];
    last[j] -= kept->q[NI][j];
  }
  for (k = 0; k <= NI; ++k) {
    double s = kept->t[k] / duration, s2 = s * s, s3 = s2 * s, s4 = s3 * s;
    double blend = s4 * (35.0 - 84.0 * s + 70.0 * s2 - 20.0 * s3);
    double rate = s3 * (140.0 - 420.0 * s + 420.0 * s2 - 140.0 * s3) / duration;
    double curvature = s2 * (420.0 - 1680.0 * s + 2100.0 * s2 - 840.0 * s3) / (duration * duration);
    for (j = 0; j < NJ; ++j) {
      double change = last[j] - first[j];
      q[k][j] = kept->q[k][j] + first[j] + blend * change;
      qd[k][j] = kept->qd[k][j] + rate * change;
      qdd[k][j] = kept->qdd[k][j] + curvature * change;
    }
  }
  pack(problem, kept->t, (const double (*)[NJ]) q, (const double (*)[NJ]) qd,
       (const double (*)[NJ]) qdd, kept->phase_durations, kept->yaws, payload, work);
  return 0;
}

/* Keep a stage's solution: out's nodes (just unpacked from x), x's end yaws, the
 * multipliers the solve left, the time scale it was solved in. */
static void keep_stage(struct kept_stage *kept, const @prefix@_plan_result *out,
                       const double *x, const double *lam_x, const double *lam_g,
                       double time_scale)
{
  memcpy(kept->t, out->t, sizeof kept->t);
  memcpy(kept->q, out->q, sizeof kept->q);
  memcpy(kept->qd, out->qd, sizeof kept->qd);
  memcpy(kept->qdd, out->qdd, sizeof kept->qdd);
  memcpy(kept->phase_durations, out->phase_durations_s, sizeof kept->phase_durations);
  kept->yaws[0] = x[STATE_YAWS];
  kept->yaws[1] = x[STATE_YAWS + 1];
  memcpy(kept->lam_x, lam_x, sizeof kept->lam_x);
  memcpy(kept->lam_g, lam_g, sizeof kept->lam_g);
  kept->time_scale = time_scale;
  kept->valid = 1;
}

@prefix@_plan_memory *@prefix@_plan_memory_new(void)
{
  return calloc(1, sizeof(@prefix@_plan_memory));
}

void @prefix@_plan_memory_free(@prefix@_plan_memory *memory)
{
  free(memory);
}
