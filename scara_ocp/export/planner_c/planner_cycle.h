/* ------------------------------------------------------------------ whole cycles
 *
 * Exported with --stops @stops@: a cycle of @PREFIX@_N_STOPS stops, planned as scara_ocp plans
 * a StopSequence (planning/ocp/cycle.py): one NLP over every leg (each leg the
 * pick-and-place NLP on @PREFIX@_LEG_INTERVALS intervals, its own payload in its
 * dynamics), the legs joined at rest in the same configuration at each stop, and for a
 * periodic cycle the last configuration the first. Stage 1 minimises the sum of the legs'
 * durations (the stop yaws free, or given with @prefix@_plan_cycle_with_yaws), stage 2 smooths the cycle within
 * (1 + @PREFIX@_TIME_SLACK) times that sum, each leg's end yaws those of stage 1. The dwells
 * are fixed rests between the legs: they add to the cycle time and change no leg.
 * One elbow branch for the whole cycle: +1 if it reaches every via point, else -1; a
 * leg starts in the configuration the previous one arrived in, and keeps its yaw unless
 * its stop gives one.
 */
#define @PREFIX@_N_STOPS @stops@
#define @PREFIX@_N_LEGS (@PREFIX@_N_STOPS - 1)
#define @PREFIX@_LEG_INTERVALS @leg_intervals@
#define @PREFIX@_LEG_SAMPLES (@PREFIX@_LEG_INTERVALS + 1)

typedef struct {
  int status;                    /* enum @prefix@_plan_status */
  char message[200];             /* one line: what happened, naming the bad field */
  double duration_s;             /* s, the cycle time: every leg and every dwell */
  double minimum_time_s;         /* s, stage 1's cycle time (dwells included) */
  double leg_durations_s[@PREFIX@_N_LEGS];        /* s, each leg's motion */
  double phase_durations_s[@PREFIX@_N_LEGS][3];   /* s, each leg's rise, transfer, descent */
  double dwells_s[@PREFIX@_N_STOPS];              /* s, at rest at each stop (as given) */
  double arrival_times_s[@PREFIX@_N_STOPS];       /* s, the arrival at each stop (the first 0) */
  double guess_duration_s;       /* s, the poly4567 start's cycle time, dwells included */
  double solve_time_s;           /* s, wall-clock time inside IPOPT, both stages */
  int solver_return_status;      /* stage 1's IPOPT ApplicationReturnStatus */
  int smoothed;                  /* 1: the motion is stage 2's; 0: stage 1's */
  int smoothing_status;          /* stage 2's status, when it ran */
  int smoothing_return_status;   /* stage 2's IPOPT ApplicationReturnStatus */
  double max_constraint_violation;  /* the returned motion's largest row violation, scaled */
  double cost;                   /* stage 1's objective */
  double smoothing_cost;         /* stage 2's objective, when smoothed */
  /* Each leg's nodes, t in cycle time (leg k departs at arrival_times_s[k] + dwells_s[k]);
   * between its nodes the jerk is constant. The robot rests at the stops in between. */
  double t[@PREFIX@_N_LEGS][@PREFIX@_LEG_SAMPLES];                              /* s */
  double q[@PREFIX@_N_LEGS][@PREFIX@_LEG_SAMPLES][@PREFIX@_N_JOINTS];           /* m or rad */
  double qd[@PREFIX@_N_LEGS][@PREFIX@_LEG_SAMPLES][@PREFIX@_N_JOINTS];          /* m/s or rad/s */
  double qdd[@PREFIX@_N_LEGS][@PREFIX@_LEG_SAMPLES][@PREFIX@_N_JOINTS];         /* m/s^2 or rad/s^2 */
  double tau[@PREFIX@_N_LEGS][@PREFIX@_LEG_SAMPLES][@PREFIX@_N_JOINTS];         /* N or N m */
  double jerk[@PREFIX@_N_LEGS][@PREFIX@_LEG_INTERVALS][@PREFIX@_N_JOINTS];      /* per interval */
} @prefix@_cycle_result;

/* Plan a whole cycle (both stages). stops: (n_stops, 3) m, world frame, consecutive ones
 * at different horizontal positions; dwell_s: (n_stops,) s >= 0 at rest at each stop;
 * payload_kg: (n_stops,) kg >= 0 carried from each stop to the next (the last stop's
 * only during its dwell; each mass's CoM and inertia are the robot file's); n_stops must
 * be @PREFIX@_N_STOPS; lift: m, > 0, every leg's clearance above the higher of its stops;
 * periodic: 1 when the cycle repeats (the last stop must be the first, and the motion ends
 * in the configuration it started from), 0 otherwise. Returns result->status as
 * @prefix@_plan; if stage 2 fails, 0 with stage 1's cycle (result->smoothed == 0), so too
 * when stage 2's motion enters a keep-out zone between its nodes (stage 1's doing so is
 * @PREFIX@_PLAN_CROSSES_ZONE). */
int @prefix@_plan_cycle(const double stops[][3], const double dwell_s[], const double payload_kg[],
                        int n_stops, double lift, int periodic, @prefix@_cycle_result *result);

/* Stage 1 only: the minimum-time cycle. Same arguments. */
int @prefix@_plan_cycle_minimum_time(const double stops[][3], const double dwell_s[],
                                     const double payload_kg[], int n_stops, double lift,
                                     int periodic, @prefix@_cycle_result *result);

/* The same with given stop yaws: stop_yaws (n_stops,) rad, the tool yaw at each stop, NaN
 * where free (stop_yaws NULL: all free), as scara_ocp.Stop's yaw. The tool turns the short
 * way between consecutive given yaws; a yaw the arm cannot reach at its stop or above it
 * is @PREFIX@_PLAN_UNREACHABLE, an infinite one invalid input. */
int @prefix@_plan_cycle_with_yaws(const double stops[][3], const double stop_yaws[],
                                  const double dwell_s[], const double payload_kg[], int n_stops,
                                  double lift, int periodic, @prefix@_cycle_result *result);
int @prefix@_plan_cycle_with_yaws_minimum_time(const double stops[][3], const double stop_yaws[],
                                               const double dwell_s[], const double payload_kg[],
                                               int n_stops, double lift, int periodic,
                                               @prefix@_cycle_result *result);
