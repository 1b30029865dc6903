/* The NLP's numbers: bounds, parameters and the packed guess, part of @prefix@_planner.c
 * (scara_ocp/export/planner_c/planner_numbers.c). */

/* ------------------------------------------------------------------ the NLP's numbers */

/* An NLP's node times: three uniform phases of phases[] intervals
 * (multiple_shooting.node_times). */
static void node_times_on(const int phases[3], const double phase_durations[3], double *t)
{
  double start = 0.0;
  int phase, k, node = 1;
  t[0] = 0.0;
  for (phase = 0; phase < 3; ++phase) {
    for (k = 1; k <= phases[phase]; ++k) t[node++] = start + phase_durations[phase] * k / phases[phase];
    start += phase_durations[phase];
  }
}

static void node_times(const double phase_durations[3], double t[NI + 1])
{
  node_times_on(PHASES, phase_durations, t);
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
  double yaw_targets[2];  /* rad, stage 1's given end yaws (end_yaw_targets); NaN where free */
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

/* The keep-out rows' bounds, rows first to end - 1 (add_keep_out_rows: the margin, m). */
static void keep_out_bounds(int first, int end, double *lbg, double *ubg)
{
  int k;
  for (k = first; k < end; ++k) {
    lbg[k] = KEEP_OUT_MARGIN;
    ubg[k] = INFINITY;
  }
}

static void stage_one_numbers(const double *features, struct problem *problem)
{
  problem->rows = N_ROWS;
  affine(LBX_CONSTANT, LBX_TERMS, LBX_TERM_COUNT, N_VARIABLES, features, problem->lbx);
  affine(UBX_CONSTANT, UBX_TERMS, UBX_TERM_COUNT, N_VARIABLES, features, problem->ubx);
  affine(LBG_CONSTANT, LBG_TERMS, LBG_TERM_COUNT, N_BASE_ROWS, features, problem->lbg);
  affine(UBG_CONSTANT, UBG_TERMS, UBG_TERM_COUNT, N_BASE_ROWS, features, problem->ubg);
  keep_out_bounds(N_BASE_ROWS, N_ROWS, problem->lbg, problem->ubg);
  affine(P_CONSTANT, P_TERMS, P_TERM_COUNT, N_PARAMETERS, features, problem->p);
}

static void smoothing_numbers(const double *features, struct problem *problem)
{
  problem->rows = N_SMOOTH_ROWS;
  affine(SMOOTH_LBX_CONSTANT, SMOOTH_LBX_TERMS, SMOOTH_LBX_TERM_COUNT, N_VARIABLES, features, problem->lbx);
  affine(SMOOTH_UBX_CONSTANT, SMOOTH_UBX_TERMS, SMOOTH_UBX_TERM_COUNT, N_VARIABLES, features, problem->ubx);
  affine(SMOOTH_LBG_CONSTANT, SMOOTH_LBG_TERMS, SMOOTH_LBG_TERM_COUNT, N_SMOOTH_BASE_ROWS, features, problem->lbg);
  affine(SMOOTH_UBG_CONSTANT, SMOOTH_UBG_TERMS, SMOOTH_UBG_TERM_COUNT, N_SMOOTH_BASE_ROWS, features, problem->ubg);
  keep_out_bounds(N_SMOOTH_BASE_ROWS, N_SMOOTH_ROWS, problem->lbg, problem->ubg);
  affine(SMOOTH_P_CONSTANT, SMOOTH_P_TERMS, SMOOTH_P_TERM_COUNT, N_PARAMETERS, features, problem->p);
}

/* What a given end yaw changes in stage 1's vectors (task_dependence.yaw_overrides). */
struct override_table {
  const struct @prefix@_override *entries;
  int count;
  const struct @prefix@_term *terms;
  int term_count;
};

static const struct override_table GIVEN_YAW[2] = {
  {GIVEN_PICK_YAW, GIVEN_PICK_YAW_COUNT, GIVEN_PICK_YAW_TERMS, GIVEN_PICK_YAW_TERM_COUNT},
  {GIVEN_PLACE_YAW, GIVEN_PLACE_YAW_COUNT, GIVEN_PLACE_YAW_TERMS, GIVEN_PLACE_YAW_TERM_COUNT}};

/* Set a table's entries of vectors (lbx, ubx, lbg, ubg, p: task_dependence.VECTORS'
 * order) at features, those of the smoothing stage with the end yaw targets. */
static void apply_override(const struct override_table *table, const double *features,
                           double *const vectors[5])
{
  int k, t;
  for (k = 0; k < table->count; ++k) {
    double value = table->entries[k].constant;
    for (t = 0; t < table->term_count; ++t)
      if (table->terms[t].entry == k) value += table->terms[t].coefficient * features[table->terms[t].feature];
    vectors[table->entries[k].vector][table->entries[k].entry] = value;
  }
}

/* Stage 1's entries that a given end yaw changes, over stage_one_numbers' values: end 0
 * the pick yaw's, 1 the place yaw's. */
static void given_yaw_numbers(int end, const double *features, struct problem *problem)
{
  double *const vectors[5] = {problem->lbx, problem->ubx, problem->lbg, problem->ubg, problem->p};
  apply_override(&GIVEN_YAW[end], features, vectors);
}

/* One NLP's (or one leg's) numbers that pack reads and fills: its grid, its time scale
 * (s), its parameters and variable bounds, and the guess w0 to fill. */
struct stage_view {
  int intervals;
  double time_scale;
  const double *p, *lbx, *ubx;
  double *w0;
};

/* Transcription.pack: the scaled variables from the nodes' physical values, with the
 * jerk on each interval the difference of its accelerations (Transcription.initial_guess),
 * the yaw-step slacks the steps' magnitudes and the travel their running sum, and the
 * thermal states the running Simpson sums of (tau_m / tau_rated)^2 over the time scale. */
static void pack_nodes(const struct stage_view *view, const double *t, const double q[][NJ],
                       const double qd[][NJ], const double qdd[][NJ],
                       const double phase_durations[3], const double yaws[2], double payload,
                       struct work *work)
{
  double travel = 0.0, heat[THERMAL_COUNT > 0 ? THERMAL_COUNT : 1];
  const double *p = view->p;
  int k, j, size = (view->intervals + 1) * STATE_SIZE + view->intervals * CONTROL_SIZE;
  for (j = 0; j < THERMAL_COUNT; ++j) heat[j] = 0.0;
  for (k = 0; k <= view->intervals; ++k) {
    double *state = view->w0 + k * (STATE_SIZE + CONTROL_SIZE);
    for (j = 0; j < NJ; ++j) {
      state[STATE_Q + j] = q[k][j];
      state[STATE_QD + j] = qd[k][j] / p[P_VELOCITY_SCALE + j];
      state[STATE_QDD + j] = qdd[k][j] / p[P_ACCELERATION_SCALE + j];
    }
    for (j = 0; j < 3; ++j) state[STATE_DURATIONS + j] = phase_durations[j] / view->time_scale;
    state[STATE_YAWS] = yaws[0];
    state[STATE_YAWS + 1] = yaws[1];
    state[STATE_TRAVEL] = travel;
    for (j = 0; j < THERMAL_COUNT; ++j) state[STATE_THERMAL + j] = heat[j];
    if (k < view->intervals) {
      double *control = state + STATE_SIZE, jerk[NJ], steps[YAW_STEP_COUNT], h = t[k + 1] - t[k],
             interval_travel = 0.0, loads[THERMAL_COUNT > 0 ? THERMAL_COUNT : 1];
      for (j = 0; j < CONTROL_SIZE; ++j) control[j] = 0.0;
      for (j = 0; j < NJ; ++j) {
        jerk[j] = (qdd[k + 1][j] - qdd[k][j]) / h;
        control[CONTROL_JERK + j] = jerk[j] / p[P_JERK_SCALE + j];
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
        for (j = 0; j < THERMAL_COUNT; ++j) heat[j] += loads[j] / view->time_scale;
      }
    }
  }
  for (k = 0; k < size; ++k) view->w0[k] = clip(view->w0[k], view->lbx[k], view->ubx[k]);
}

static void pack(struct problem *problem, const double t[NI + 1], const double q[][NJ],
                 const double qd[][NJ], const double qdd[][NJ],
                 const double phase_durations[3], const double yaws[2], double payload,
                 struct work *work)
{
  struct stage_view view;
  view.intervals = NI;
  view.time_scale = problem->time_scale;
  view.p = problem->p;
  view.lbx = problem->lbx;
  view.ubx = problem->ubx;
  view.w0 = problem->w0;
  pack_nodes(&view, t, q, qd, qdd, phase_durations, yaws, payload, work);
}
