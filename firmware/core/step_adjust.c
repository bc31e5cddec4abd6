#include "step_adjust.h"

#include "core_util.h"


void sa_params_default(sa_params_t *p)
{
    SA_PARAM_TABLE(CU_DEFAULT_R, CU_DEFAULT_I)
    st_params_default(&p->st);
}

#define CU_PARAMS_T sa_params_t
static const cu_real_range_t real_ranges[] = {SA_PARAM_TABLE(CU_RANGE_R, CU_NO_ROW)};
static const cu_int_range_t int_ranges[] = {SA_PARAM_TABLE(CU_NO_ROW, CU_RANGE_I)};
#undef CU_PARAMS_T

unsigned sa_params_clamp(sa_params_t *p)
{
    return cu_clamp_ranges(p, real_ranges, CU_COUNT(real_ranges), int_ranges, CU_COUNT(int_ranges), 1u) |
           st_params_clamp(&p->st);
}

void sa_reset(sa_state_t *s)
{
    s->off_m[0] = s->off_m[1] = R(0.0f);
    s->base_off_m = R(0.0f);
    s->delta_m = s->delta_rate_m_s = s->delta_acc_m_s2 = s->target_m = R(0.0f);
    s->xi_err_m = s->xi_err_land_m = R(0.0f);
    s->phase = s->remaining_s = R(0.0f);
    s->time_rate = R(1.0f);
    s->warped = 0;
    s->landed = 0;
    s->time_skip_s = R(0.0f);
    s->step = 0;
    s->swing_leg = LEG_RIGHT;
    s->limited = 0;
    s->ss_s = R(0.0f);
    s->steps_needed = 0;
}

/* The DCM error against the reference's, the base's offset included: what
 * the landing and the double support's check both read. */
static real_t dcm_error(const sa_params_t *p, const sa_state_t *s, const sa_input_t *in, const gait_ref_t *ref)
{
    const real_t w = p->omega_rad_s;
    const real_t xi = real_sanitize(in->base_x_m) + real_sanitize(in->base_xd_m_s) / w;
    return xi - (ref->base.x_m + s->base_off_m + ref->base.xd_m_s / w);
}

/* The single support's planned length, as every stage takes it. */
static real_t swing_time_s(const gait_ref_t *ref)
{
    return real_clamp(ref->phase_duration_s, R(0.05f), R(10.0f));
}

/* The DCM error at the landing, the support CoP held at the sole's edge
 * c where the ankle cannot hold the error (header; why the edge and not
 * the sensed CoP: docs/balance.md). */
static real_t predicted_error(const sa_params_t *p, real_t e, real_t remaining_s)
{
    const real_t c = e > R(0.0f) ? p->sole_ahead_m : p->sole_behind_m;
    const real_t mag = real_abs(e);
    if (mag <= c) {
        return e;
    }
    const real_t grown = c + (mag - c) * cu_exp_pos(p->omega_rad_s * remaining_s);
    return e > R(0.0f) ? grown : -grown;
}

/* The step's gain towards the error's side (header). */
static real_t step_gain(const sa_params_t *p, real_t e)
{
    return e > R(0.0f) ? p->step_gain_ahead : p->step_gain_behind;
}

/* A single support's end puts its swing foot down at its new foothold; the
 * plan from there is translated onto it. */
static void fold_landing(sa_state_t *s)
{
    const int swing = s->swing_leg;
    s->off_m[swing] = s->off_m[cu_other_leg(swing)] + s->delta_m;
    s->base_off_m = s->off_m[swing];
    s->delta_m = s->delta_rate_m_s = s->delta_acc_m_s2 = s->target_m = R(0.0f);
    s->time_rate = R(1.0f);
    s->warped = 0;
    s->landed = 0;
    s->step = 0;
}

/* delta after its target: a critically damped pair, its acceleration and
 * rate bounded, integrated once per cycle. */
static void follow_target(const sa_params_t *p, sa_state_t *s)
{
    const real_t w = p->follow_rad_s, dt = p->dt_s;
    s->delta_acc_m_s2 = real_clamp(w * w * (s->target_m - s->delta_m) - R(2.0f) * w * s->delta_rate_m_s,
                                   -p->acc_max_m_s2, p->acc_max_m_s2);
    s->delta_rate_m_s = real_clamp(s->delta_rate_m_s + s->delta_acc_m_s2 * dt, -p->rate_max_m_s, p->rate_max_m_s);
    s->delta_m += s->delta_rate_m_s * dt;
}

/* The swing's clock: the gait's own until the timing first speeds it up,
 * then its own at rate r; the time left to the landing at that rate. */
static void advance_swing_clock(const sa_params_t *p, sa_state_t *s, const gait_ref_t *ref)
{
    const real_t T = swing_time_s(ref);
    if (!s->warped) {
        s->phase = real_clamp(ref->phase_time_s / T, R(0.0f), R(1.0f));
        s->remaining_s = real_clamp(ref->phase_duration_s - ref->phase_time_s, R(0.0f), R(10.0f));
        return;
    }
    s->phase = real_clamp(s->phase + s->time_rate * p->dt_s / T, R(0.0f), R(1.0f));
    s->remaining_s = (R(1.0f) - s->phase) * T / s->time_rate;
}

/* The swing is over: on its own clock, or a moved swing already down. The
 * gait then moves on to its double support (the rest of the single
 * support skipped), and the next cycle folds the landing. */
static void end_swing_early(const sa_params_t *p, sa_state_t *s, const sa_input_t *in, const gait_ref_t *ref)
{
    /* Moved: beyond the deadband, where the prediction is what placed it
     * (an undisturbed walk keeps its timing as well as its footholds). */
    const int moved = s->warped || real_abs(s->delta_m) > p->deadband_m;
    /* The last quarter: earlier, a contact is the swing foot scuffing the
     * pad on its way, not its landing. */
    const int down = in->contact[s->swing_leg] != 0 && s->phase >= R(0.75f);
    if ((s->warped && s->phase >= R(1.0f)) || (moved && down)) {
        s->time_skip_s += real_clamp(ref->phase_duration_s - ref->phase_time_s, R(0.0f), R(10.0f));
        s->phase = R(1.0f);
        s->landed = 1;
        /* The foot is down where it is: its offset stops. */
        s->target_m = s->delta_m;
        s->delta_rate_m_s = s->delta_acc_m_s2 = R(0.0f);
    }
}

/* The time from now at which the capture point is `reach` from the nominal
 * foothold, the support CoP on the sole's edge c: c + (|e| - c) exp(w T) =
 * reach, by bisection over [0, t_max] (exp is monotone; no logarithm). */
static real_t landing_time_for(const sa_params_t *p, real_t mag, real_t c, real_t reach, real_t t_max)
{
    if (reach <= mag) {
        return R(0.0f);
    }
    real_t lo = R(0.0f), hi = t_max;
    for (int k = 0; k < 16; ++k) {
        const real_t mid = R(0.5f) * (lo + hi);
        if (c + (mag - c) * cu_exp_pos(p->omega_rad_s * mid) > reach) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return lo;
}

/* SA_TIMING_SOONER: the rate that lands the swing when the capture point
 * is where the legs can put the foot; 1 where the planned landing's capture
 * point is within reach. */
static real_t sooner_rate(const sa_params_t *p, const sa_state_t *s, real_t reach_m, real_t left_at_1)
{
    const real_t e = s->xi_err_m, mag = real_abs(e);
    const real_t c = e > R(0.0f) ? p->sole_ahead_m : p->sole_behind_m;
    if (mag > c && s->remaining_s > p->freeze_s && real_abs(predicted_error(p, e, left_at_1)) > reach_m) {
        const real_t t_land = landing_time_for(p, mag, c, reach_m, left_at_1);
        return left_at_1 / real_clamp(t_land, left_at_1 / p->time_rate_max, R(10.0f));
    }
    return R(1.0f);
}

/* The swing's lift-off point as the landing offset it would be. */
static real_t liftoff_offset(const sa_state_t *s, const gait_ref_t *ref)
{
    const int swing = s->swing_leg, sup = cu_other_leg(swing);
    return ref->liftoff_x_m + s->off_m[swing] - (ref->foothold_x_m[swing] + s->off_m[sup]);
}

/* SA_TIMING_ADAPT: the rate that touches down when Khadiv's cost chooses
 * (step_timing.h), the landing offset within [lo, hi]; held over the
 * freeze, 1 while the ankle holds the error. */
static real_t adapted_rate(const sa_params_t *p, const sa_state_t *s, const gait_ref_t *ref, real_t lo, real_t hi,
                           real_t left_at_1)
{
    const real_t e = s->xi_err_m;
    const real_t c = e > R(0.0f) ? p->sole_ahead_m : p->sole_behind_m;
    const real_t planned = left_at_1 - p->touchdown_lead_s;    /* the touchdown at the gait's rate */
    if (s->remaining_s <= p->freeze_s || planned <= real_clamp(p->freeze_s, R(1e-3f), R(1.0f))) {
        return s->time_rate;
    }
    if (real_abs(e) <= c) {
        return R(1.0f);
    }
    const st_input_t in = {e, c, p->omega_rad_s, step_gain(p, e), p->deadband_m, planned,
                           planned / p->time_rate_max, planned / p->time_rate_min, liftoff_offset(s, ref),
                           p->swing_speed_max_m_s * swing_time_s(ref) / planned, lo, hi};
    st_out_t out;
    st_plan(&p->st, &in, &out);
    return planned / real_clamp(out.land_s, R(1e-3f), R(10.0f));
}

/* Timing: the swing's clock rate by the mode (SA_TIMING_*), within the
 * swing's average speed over its span, slewed. */
static void update_time_rate(const sa_params_t *p, sa_state_t *s, const gait_ref_t *ref, const real_t range[4],
                             real_t span_m)
{
    const real_t lo = range[0], hi = range[1];      /* the reach within the swing's speed at its rate */
    const real_t T = swing_time_s(ref);
    const real_t left_at_1 = (R(1.0f) - s->phase) * T;     /* the landing at the gait's rate */
    const real_t rmax = p->time_rate_max;
    const real_t rmin = p->timing == SA_TIMING_ADAPT ? p->time_rate_min : R(1.0f);
    real_t want = R(1.0f);
    if (p->timing != SA_TIMING_PLAN) {
        want = sooner_rate(p, s, real_abs(s->xi_err_m > R(0.0f) ? hi : lo) / step_gain(p, s->xi_err_m), left_at_1);
    }
    if (p->timing == SA_TIMING_ADAPT) {
        /* The legs' reach alone: the cost holds the speed itself, over any landing time. */
        const real_t adapted = adapted_rate(p, s, ref, range[2], range[3] < range[2] ? range[2] : range[3], left_at_1);
        want = (want == R(1.0f) || adapted > want) ? adapted : want;
    }
    if (want != R(1.0f)) {
        /* The swing's average speed over what is left of it at that rate. */
        const real_t speed_cap = p->swing_speed_max_m_s * T / real_clamp(real_abs(span_m), R(0.01f), R(10.0f));
        want = real_clamp(want, rmin, speed_cap < rmax ? (speed_cap < rmin ? rmin : speed_cap) : rmax);
    }
    const real_t slew = p->time_rate_slew_per_s * p->dt_s;
    s->time_rate = real_clamp(s->time_rate + real_clamp(want - s->time_rate, -slew, slew), rmin, rmax);
    if (s->time_rate != R(1.0f)) {
        s->warped = 1;
    }
}

/* A swing on a slower clock than the gait's holds the gait back with it:
 * its single support lasts until the swing lands. */
static void hold_gait(const sa_params_t *p, sa_state_t *s)
{
    if (s->warped && !s->landed && s->time_rate < R(1.0f)) {
        s->time_skip_s -= (R(1.0f) - s->time_rate) * p->dt_s;
    }
}

/* This cycle's landing offset: towards its target within reach, swing
 * speed and rate, held over the swing's last freeze_s. */
static void update_delta(const sa_params_t *p, sa_state_t *s, const sa_input_t *in, const gait_ref_t *ref)
{
    const int swing = s->swing_leg, sup = cu_other_leg(swing);
    advance_swing_clock(p, s, ref);
    const real_t remaining = s->remaining_s;
    s->xi_err_m = real_clamp(dcm_error(p, s, in, ref), R(-10.0f), R(10.0f));
    const real_t a = real_clamp(p->dt_s / real_clamp(p->filter_s + p->dt_s, R(1e-4f), R(1.0f)), R(0.0f), R(1.0f));
    const real_t horizon = real_clamp(remaining - p->touchdown_lead_s, R(0.0f), R(10.0f));
    s->xi_err_land_m += a * (predicted_error(p, s->xi_err_m, horizon) - s->xi_err_land_m);
    const real_t db = p->deadband_m;
    real_t target = s->xi_err_land_m * real_clamp((real_abs(s->xi_err_land_m) - db) / db, R(0.0f), R(1.0f)) *
                    step_gain(p, s->xi_err_land_m);

    /* Reach: the step from the support foothold. */
    const real_t step_nom = ref->foothold_x_m[swing] - ref->foothold_x_m[sup];
    const real_t reach_lo = p->step_min_m - step_nom, reach_hi = p->step_max_m - step_nom;
    /* Speed: the whole swing's span at most swing_speed_max over the swing,
     * which a slower clock makes longer. */
    const real_t span_nom = ref->foothold_x_m[swing] - ref->liftoff_x_m + s->off_m[sup] - s->off_m[swing];
    const real_t slower = s->time_rate < R(1.0f) ? R(1.0f) / real_clamp(s->time_rate, R(0.2f), R(1.0f)) : R(1.0f);
    const real_t span_max = p->swing_speed_max_m_s * ref->phase_duration_s * slower;
    const real_t lo = real_clamp(reach_lo, -span_max - span_nom, R(10.0f));
    const real_t hi = real_clamp(reach_hi, R(-10.0f), span_max - span_nom);
    const real_t reached = real_clamp(target, lo, hi < lo ? lo : hi);
    s->limited = reached != target;
    if (remaining > p->freeze_s) {
        s->target_m = reached;
    }
    follow_target(p, s);
    const real_t range[4] = {lo, hi, reach_lo, reach_hi};
    update_time_rate(p, s, ref, range, span_nom + s->target_m);
    end_swing_early(p, s, in, ref);
    hold_gait(p, s);
}

/* A swing on its own clock: the plan's shape at the swing's phase, its
 * rates at the clock's rate; at its foothold, at rest, once it is over. */
static void retime_swing(const sa_params_t *p, const sa_state_t *s, real_t a_new, real_t b_new,
                         const gait_ref_t *ref, gait_state_t *f)
{
    gait_swing_shape_t g;
    gait_swing_shape(R(2.0f) * s->phase - R(1.0f), &g);
    const real_t T = swing_time_s(ref);
    const real_t cd = s->phase < R(1.0f) ? R(2.0f) * s->time_rate / T : R(0.0f);   /* dc/dt */
    const real_t span = b_new - a_new;
    f->x_m = a_new + span * g.q;
    f->xd_m_s = span * g.dq * cd + s->delta_rate_m_s * g.q;
    f->xdd_m_s2 = span * g.ddq * cd * cd + s->delta_acc_m_s2 * g.q + R(2.0f) * s->delta_rate_m_s * g.dq * cd;
    f->z_m = ref->foothold_z_m + p->swing_height_m * g.beta;
    f->zd_m_s = p->swing_height_m * g.dbeta * cd;
    f->zdd_m_s2 = p->swing_height_m * g.ddbeta * cd * cd;
}

/* The swing foot on the plan's path from its lift-off point to the new
 * foothold: the nominal path's progress q = (x - a) / (b - a), stretched;
 * on its own clock, the plan's shape re-timed. */
static void move_swing(const sa_params_t *p, const sa_state_t *s, gait_ref_t *ref)
{
    const int swing = s->swing_leg, sup = cu_other_leg(swing);
    gait_state_t *f = &ref->foot[swing];
    const real_t a = ref->liftoff_x_m, b = ref->foothold_x_m[swing];
    const real_t span = b - a;
    real_t q = R(0.0f), qd = R(0.0f), qdd = R(0.0f);
    if (real_abs(span) > R(1e-3f)) {
        const real_t inv = R(1.0f) / span;
        q = (f->x_m - a) * inv;
        qd = f->xd_m_s * inv;
        qdd = f->xdd_m_s2 * inv;
    }
    const real_t a_new = a + s->off_m[swing];
    const real_t b_new = b + s->off_m[sup] + s->delta_m;
    ref->foothold_x_m[swing] = b_new;
    ref->liftoff_x_m = a_new;
    if (s->warped) {
        retime_swing(p, s, a_new, b_new, ref, f);
        return;
    }
    /* As offsets to the nominal path, so that zero offsets leave it exact. */
    const real_t stretch = s->off_m[sup] + s->delta_m - s->off_m[swing];
    f->x_m += s->off_m[swing] + stretch * q;
    /* d/dt and d2/dt2 of delta q: the offset's own motion carries the path. */
    f->xd_m_s += stretch * qd + s->delta_rate_m_s * q;
    f->xdd_m_s2 += stretch * qdd + s->delta_acc_m_s2 * q + R(2.0f) * s->delta_rate_m_s * qd;
}

/* At a landing: the steps the DCM error the new stance foot takes over
 * needs (capture.h), with a step's reach beyond the plan's on the error's
 * side and the next step on the plan's time. */
static int steps_needed(const sa_params_t *p, const sa_state_t *s, const sa_input_t *in, const gait_ref_t *ref)
{
    const real_t e = dcm_error(p, s, in, ref);
    const real_t step_nom = real_abs(ref->foothold_x_m[LEG_LEFT] - ref->foothold_x_m[LEG_RIGHT]);
    const real_t ds_left = real_clamp(ref->phase_duration_s - ref->phase_time_s, R(0.0f), R(1.0f));
    const cap_input_t cap = {p->omega_rad_s, e > R(0.0f) ? p->sole_ahead_m : p->sole_behind_m,
                             real_clamp(e > R(0.0f) ? p->step_max_m - step_nom : step_nom - p->step_min_m,
                                        R(0.0f), R(2.0f)),
                             ds_left + s->ss_s - p->touchdown_lead_s};
    return cap_steps_needed(&cap, e);
}

/* The rest of a double support between two steps, skipped by the gait's
 * clock: the next swing lifts at once. */
static void skip_double_support(sa_state_t *s, const gait_ref_t *ref)
{
    s->time_skip_s += real_clamp(ref->phase_duration_s - ref->phase_time_s, R(0.0f), R(1.0f));
}

/* A landing's double support is skipped after a long step: the rear leg
 * near its reach cannot wait for it. Returns 1 if it was. */
static int land(const sa_params_t *p, sa_state_t *s, const gait_ref_t *ref)
{
    const int long_step = real_abs(s->delta_m) > p->long_step_m;
    fold_landing(s);
    if (long_step && ref->segment == GAIT_SEG_DS) {
        skip_double_support(s, ref);
        return 1;
    }
    return 0;
}

/* With n_step 2, so is the rest of one whose DCM error one step on the
 * plan's time cannot capture: at the landing, or later in it when a push
 * comes while both feet are down. */
static void check_double_support(const sa_params_t *p, sa_state_t *s, const sa_input_t *in, const gait_ref_t *ref)
{
    if (ref->segment != GAIT_SEG_DS) {
        return;
    }
    s->steps_needed = steps_needed(p, s, in, ref);
    if (p->n_step == 2 && s->steps_needed > 1) {
        skip_double_support(s, ref);
    }
}

void sa_step(const sa_params_t *p, sa_state_t *s, const sa_input_t *in, gait_ref_t *ref)
{
    if (!p->enabled) {
        return;
    }
    const int ss = ref->segment == GAIT_SEG_SS;
    const int skipped = s->step > 0 && (!ss || ref->step != s->step) && land(p, s, ref);
    if (!ss && !skipped) {
        check_double_support(p, s, in, ref);
    }
    if (ss) {
        s->ss_s = ref->phase_duration_s;
    }
    if (ss && s->step != ref->step) {
        s->step = ref->step;
        s->swing_leg = ref->swing_leg == LEG_LEFT ? LEG_LEFT : LEG_RIGHT;
        s->delta_m = s->delta_rate_m_s = s->delta_acc_m_s2 = s->target_m = R(0.0f);
        s->xi_err_land_m = R(0.0f);
    }
    if (ss && !s->landed) {
        update_delta(p, s, in, ref);
    } else if (!ss) {
        s->limited = 0;
        s->xi_err_m = R(0.0f);
    }

    /* The rear foot of a double support is the one the nominal lift-off
     * point names; it keeps its own offset. */
    const real_t rear_nom = ref->liftoff_x_m;
    const real_t swing_nom_x = ss ? ref->foot[s->swing_leg].x_m : R(0.0f);
    for (int leg = 0; leg < 2; ++leg) {
        if (ss && leg == s->swing_leg) {
            continue;
        }
        ref->foot[leg].x_m += s->off_m[leg];
        ref->foothold_x_m[leg] += s->off_m[leg];
    }
    ref->base.x_m += s->base_off_m;
    if (ss) {
        move_swing(p, s, ref);
        ref->support_x_m += s->off_m[cu_other_leg(s->swing_leg)];
        /* The swing mass point lies on the hip-ankle line: the hip moves
         * with the base, the ankle with the swing foot. */
        const real_t foot_shift = ref->foot[s->swing_leg].x_m - swing_nom_x;
        ref->swing_com_x_m += s->base_off_m + p->swing_com_ratio * (foot_shift - s->base_off_m);
    } else {
        const int rear = real_abs(ref->foothold_x_m[LEG_LEFT] - s->off_m[LEG_LEFT] - rear_nom) <=
                         real_abs(ref->foothold_x_m[LEG_RIGHT] - s->off_m[LEG_RIGHT] - rear_nom)
                             ? LEG_LEFT : LEG_RIGHT;
        ref->liftoff_x_m += s->off_m[rear];
        ref->support_x_m = R(0.5f) * (ref->foothold_x_m[LEG_LEFT] + ref->foothold_x_m[LEG_RIGHT]);
    }
}

int sa_moving(const sa_params_t *p, const sa_state_t *s)
{
    return p->enabled &&
           (s->warped || real_abs(s->delta_m) > p->deadband_m || real_abs(s->xi_err_land_m) > p->deadband_m);
}
