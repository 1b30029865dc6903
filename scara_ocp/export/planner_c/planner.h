/* @prefix@_planner.h: time-optimal pick-and-place planning for @robot@, in plain C.
 *
 * Written by scara_ocp's export-planner (@N@ intervals, CasADi @casadi_version@, IPOPT).
 * Link @prefix@_planner.o, @prefix@_nlp.o, @prefix@_smooth_nlp.o and IPOPT (see the
 * Makefile); no Python.
 *
 *   @prefix@_plan_result result;
 *   int status = @prefix@_plan(pick, place, lift, payload, &result);
 *
 * plans a rest-to-rest pick and place: rise vertically by `lift` at `pick`, transfer at
 * or above max(pick z, place z) + lift, descend vertically to `place`, nearly in the
 * least time the limits allow (position, velocity, acceleration and jerk at every instant,
 * effort at the start and middle of every interval and the final node, and a robot's
 * drive limits: envelope, motor speed, thermal RMS torque, as the Python library). It is
 * scara_ocp's time_optimal: stage 1 finds the minimum time T* (the tool yaw free at both
 * ends), stage 2 the smoothest motion within T <= (1 + time slack) T* (its end yaws those
 * of stage 1). @prefix@_plan_minimum_time stops after stage 1 (faster; its motion may
 * chatter between effort limits). @prefix@_plan_with_yaws takes given end yaws. Whole
 * cycles of stops come with an export --stops K (@prefix@_plan_cycle, and
 * @prefix@_plan_cycle_with_yaws for given stop yaws, at the end of this header when
 * present).
@keep_out_zones@
 *
 * Units: SI; positions in the world frame (m), joint values m or rad, efforts N or N m.
 * Joints, in this order: @joints@.
 * Reentrancy: one plan at a time per process (CasADi's solver memory); build with
 * -DCASADI_MAX_NUM_THREADS=k to allow k concurrent calls.
 */
#ifndef @PREFIX@_PLANNER_H
#define @PREFIX@_PLANNER_H

#ifdef __cplusplus
extern "C" {
#endif

#define @PREFIX@_N_JOINTS @n@
#define @PREFIX@_N_INTERVALS @N@
#define @PREFIX@_N_SAMPLES (@PREFIX@_N_INTERVALS + 1)
#define @PREFIX@_N_VARIABLES @nx@

/* What @prefix@_plan returns (and stores in result->status). */
enum @prefix@_plan_status {
  @PREFIX@_PLAN_OK = 0,             /* a minimum-time motion within every limit */
  @PREFIX@_PLAN_INVALID_INPUT = 1,  /* NaN, a non-positive lift, a negative payload, ... */
  @PREFIX@_PLAN_UNREACHABLE = 2,    /* a via point out of reach or beyond a joint range */
  @PREFIX@_PLAN_NO_GUESS = 3,       /* no poly4567 start (gravity or friction exceeds an effort limit) */
  @PREFIX@_PLAN_SOLVER_FAILED = 4,  /* IPOPT failed (result->solver_return_status says how) */
  @PREFIX@_PLAN_INFEASIBLE = 5,     /* no motion within the limits was found */
  @PREFIX@_PLAN_MAX_ITERATIONS = 6, /* IPOPT stopped at its iteration limit */
  @PREFIX@_PLAN_OUT_OF_MEMORY = 7,
  @PREFIX@_PLAN_BUSY = 8,           /* every solver memory slot is in use */
  @PREFIX@_PLAN_CROSSES_ZONE = 9    /* the motion enters a keep-out zone on its 1 kHz
                                     * resampling, where the zones' rows (at the nodes, at
                                     * 9 points per link segment) do not see it */
};

#define @PREFIX@_TIME_SLACK @time_slack@  /* stage 2's T <= (1 + this) T* */

typedef struct {
  int status;                    /* enum @prefix@_plan_status */
  char message[200];             /* one line: what happened, naming the bad field */
  double duration_s;             /* s, the returned motion's duration */
  double minimum_time_s;         /* s, stage 1's minimum time T* */
  double phase_durations_s[3];   /* s, the rise, the transfer and the descent */
  double guess_duration_s;       /* s, the poly4567 start's duration */
  double solve_time_s;           /* s, wall-clock time inside IPOPT, both stages */
  int solver_return_status;      /* stage 1's IPOPT ApplicationReturnStatus */
  int smoothed;                  /* 1: the motion is stage 2's; 0: stage 1's (T*) */
  int smoothing_status;          /* stage 2's status (enum above), when it ran */
  int smoothing_return_status;   /* stage 2's IPOPT ApplicationReturnStatus */
  double max_constraint_violation;  /* the returned motion's largest row violation, scaled */
  double cost;                   /* stage 1's objective: T plus a tiny effort term, s */
  double smoothing_cost;         /* stage 2's objective (effort rate and lift), when smoothed */
  int neighbour_start;           /* @prefix@_plan_next: 1 stage 1, 2 stage 2 (bits) started from
                                  * the memory's previous plan; 0 otherwise */
  /* The samples: the NLP's nodes. Between nodes the jerk is constant, so q is the cubic
   * through (q, qd, qdd) at t[k] with jerk[k]: exact, not an interpolation. */
  double t[@PREFIX@_N_SAMPLES];                         /* s */
  double q[@PREFIX@_N_SAMPLES][@PREFIX@_N_JOINTS];      /* m or rad */
  double qd[@PREFIX@_N_SAMPLES][@PREFIX@_N_JOINTS];     /* m/s or rad/s */
  double qdd[@PREFIX@_N_SAMPLES][@PREFIX@_N_JOINTS];    /* m/s^2 or rad/s^2 */
  double tau[@PREFIX@_N_SAMPLES][@PREFIX@_N_JOINTS];    /* N or N m, inverse dynamics */
  double jerk[@PREFIX@_N_INTERVALS][@PREFIX@_N_JOINTS]; /* m/s^3 or rad/s^3, per interval */
} @prefix@_plan_result;

/* Plan one pick and place (both stages). pick, place: (3,) m, world frame; lift: m, > 0;
 * payload: kg, >= 0 (its CoM and inertia are the robot file's). Returns result->status:
 * 0 when the motion is planned, otherwise nonzero with result->message saying why. If
 * stage 2 fails, the status is still 0 with stage 1's motion (result->smoothed == 0,
 * result->smoothing_status and the message say why), as in the library; so too when
 * stage 2's motion enters a keep-out zone between its nodes (smoothing_status
 * @PREFIX@_PLAN_CROSSES_ZONE), while stage 1's doing so fails the plan. */
int @prefix@_plan(const double pick[3], const double place[3], double lift, double payload,
                  @prefix@_plan_result *result);

/* Stage 1 only: the minimum-time motion T* (result->smoothed == 0). Same arguments. */
int @prefix@_plan_minimum_time(const double pick[3], const double place[3], double lift,
                               double payload, @prefix@_plan_result *result);

/* @prefix@_plan and @prefix@_plan_minimum_time with given end yaws: yaws[0] the tool yaw
 * at the pick, yaws[1] at the place, rad, each NaN where free (yaws NULL: both free), as
 * PickAndPlace's pick_yaw and place_yaw. The tool turns the short way between them (the
 * library's end_yaw_targets), and a free end takes the other's yaw where it reaches both
 * its via points with it. A given yaw the arm cannot reach at its via points is
 * @PREFIX@_PLAN_UNREACHABLE; an infinite one invalid input. */
int @prefix@_plan_with_yaws(const double pick[3], const double place[3], const double yaws[2],
                            double lift, double payload, @prefix@_plan_result *result);
int @prefix@_plan_with_yaws_minimum_time(const double pick[3], const double place[3],
                                         const double yaws[2], double lift, double payload,
                                         @prefix@_plan_result *result);

/* Successive picks. A plan memory keeps the last plan's solution of each stage (about
 * 2 (N_VARIABLES + rows) doubles); @prefix@_plan_next plans the next task from it: the
 * end configurations moved onto the new pick and place, the multipliers as they were,
 * IPOPT's warm-start options (the library's solve_ocp given a neighbour's result, in
 * scara_ocp.planning.ocp.neighbour). A stage whose start from the memory does not
 * converge is solved as @prefix@_plan solves it. Tasks near each other gain most: on
 * the irb910sc at N = 100, stage 1 took 3-5 IPOPT iterations instead of about 42 from
 * poly4567 for a place 2 cm away; a redundant rail gains nothing. The first call, with
 * an empty memory, is @prefix@_plan. result->neighbour_start says which stages started
 * from the memory. A memory serves one caller at a time. */
typedef struct @prefix@_plan_memory @prefix@_plan_memory;

/* A new, empty plan memory (NULL when out of memory); free it with
 * @prefix@_plan_memory_free. */
@prefix@_plan_memory *@prefix@_plan_memory_new(void);
void @prefix@_plan_memory_free(@prefix@_plan_memory *memory);

/* @prefix@_plan and @prefix@_plan_minimum_time, started from memory, which they update
 * with each stage that converges. A NULL memory is invalid input. */
int @prefix@_plan_next(@prefix@_plan_memory *memory, const double pick[3], const double place[3],
                       double lift, double payload, @prefix@_plan_result *result);
int @prefix@_plan_next_minimum_time(@prefix@_plan_memory *memory, const double pick[3],
                                    const double place[3], double lift, double payload,
                                    @prefix@_plan_result *result);
/* The same with given end yaws, as @prefix@_plan_with_yaws: the moved ends keep the
 * previous plan's yaws, and the solver fixes the given ones (as the library). */
int @prefix@_plan_next_with_yaws(@prefix@_plan_memory *memory, const double pick[3],
                                 const double place[3], const double yaws[2], double lift,
                                 double payload, @prefix@_plan_result *result);
int @prefix@_plan_next_with_yaws_minimum_time(@prefix@_plan_memory *memory,
                                              const double pick[3], const double place[3],
                                              const double yaws[2], double lift,
                                              double payload, @prefix@_plan_result *result);

/* The NLP's initial guess (scaled variables, @PREFIX@_N_VARIABLES) and time scale (s, the
 * poly4567 duration) for a task, without solving; returns a status as @prefix@_plan. */
int @prefix@_initial_guess(const double pick[3], const double place[3], double lift,
                           double payload, double w[@PREFIX@_N_VARIABLES], double *time_scale,
                           @prefix@_plan_result *result);

/* "ok", "invalid_input", ...: the status's name. */
const char *@prefix@_plan_status_name(int status);
@cycle_api@
#ifdef __cplusplus
}
#endif

#endif
