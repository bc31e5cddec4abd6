#include "walk_ctrl.h"

#include "core_util.h"
#include "foot_imp.h"

void walk_params_default(walk_params_t *p)
{
    WALK_PARAM_TABLE(CU_DEFAULT_R, CU_DEFAULT_I)
    robot_model_default(&p->model);
    dcm_params_default(&p->dcm);
    walk_params_derive(p);
}

void walk_params_derive(walk_params_t *p)
{
    /* A push on the base meets (M0, B0, K0) itself with M0 the robot's
     * apparent inertia at the base: the law depends only on the ratios,
     * the natural frequency and the damping. */
    const robot_model_t *m = &p->model;
    for (int a = 0; a < WALK_NAX; ++a) {
        p->base_stiffness[a] = p->base_mass[a] * (p->base_omega_rad_s[a] * p->base_omega_rad_s[a]);
    }
    p->contact_z_m = m->ankle_height_m + p->pad_thickness_m;
    const real_t total_kg = m->base_mass_kg + R(2.0f) * (m->thigh_mass_kg + m->shank_mass_kg + m->foot_mass_kg);
    p->weight_n = total_kg * m->gravity_m_s2;
}

#define CU_PARAMS_T walk_params_t
static const cu_real_range_t real_ranges[] = {WALK_PARAM_TABLE(CU_RANGE_R, CU_NO_ROW)};
static const cu_int_range_t int_ranges[] = {WALK_PARAM_TABLE(CU_NO_ROW, CU_RANGE_I)};
#undef CU_PARAMS_T

unsigned walk_params_clamp(walk_params_t *p)
{
    return cu_clamp_ranges(p, real_ranges, CU_COUNT(real_ranges), int_ranges, CU_COUNT(int_ranges), 1u);
}

void walk_state_reset(walk_state_t *s)
{
    dcm_reset(&s->dcm);
    for (int leg = 0; leg < 2; ++leg) {
        s->modulated[leg] = 0;
        s->prev_role[leg] = WALK_ROLE_SUPPORT;
        s->prev_contact[leg] = 1;
    }
}

/* 0..1 with zero slope and curvature at both ends. */
static real_t smooth01(real_t s)
{
    s = real_clamp(real_sanitize(s), R(0.0f), R(1.0f));
    return s * s * s * (s * (s * R(6.0f) - R(15.0f)) + R(10.0f));
}

static real_t phase_fraction(const gait_ref_t *ref)
{
    /* phase_duration_s is 0 only at rest, where the fraction is not used. */
    return ref->phase_duration_s > R(1e-3f) ? ref->phase_time_s / ref->phase_duration_s : R(1.0f);
}

/* The leg that swings in single support k (1-based): the right one first. */
static int swing_leg_of_step(int k)
{
    return (k % 2 == 1) ? LEG_RIGHT : LEG_LEFT;
}

void walk_roles(const walk_params_t *p, const gait_ref_t *ref, walk_roles_t *out)
{
    int accept = LEG_RIGHT;
    real_t load = R(0.0f);
    const real_t half = R(0.5f) * p->weight_n;

    switch (ref->segment) {
    case GAIT_SEG_SS:
        out->role[cu_other_leg(ref->swing_leg)] = WALK_ROLE_SUPPORT;
        out->role[ref->swing_leg == LEG_LEFT ? LEG_LEFT : LEG_RIGHT] = WALK_ROLE_SWING;
        out->load_n[0] = out->load_n[1] = R(0.0f);
        return;
    case GAIT_SEG_INIT:
        accept = swing_leg_of_step(1);
        load = half * (R(1.0f) - smooth01(R(2.0f) * phase_fraction(ref) - R(1.0f)));
        break;
    case GAIT_SEG_DS:
        accept = swing_leg_of_step(ref->step);
        load = p->weight_n * smooth01(phase_fraction(ref));
        break;
    case GAIT_SEG_FINAL:
        accept = ref->step > 0 ? swing_leg_of_step(ref->step) : LEG_RIGHT;
        load = half * smooth01(phase_fraction(ref));
        break;
    case GAIT_SEG_DONE:
    default:
        accept = ref->step > 0 ? swing_leg_of_step(ref->step) : LEG_RIGHT;
        load = half;
        break;
    }
    out->role[accept] = WALK_ROLE_ACCEPT;
    out->role[cu_other_leg(accept)] = WALK_ROLE_SUPPORT;
    out->load_n[accept] = load;
    out->load_n[cu_other_leg(accept)] = R(0.0f);
}

/* A 3 x 3 inverse as adj(A) / det A; |det A| is floored at det_min (sign
 * kept) so it never divides by zero. Kept apart from inv3_apply so that one
 * inverse a cycle serves several right-hand sides. */
typedef struct {
    real_t adj[3][3];     /* the transposed cofactor matrix */
    real_t inv_det;
    int floored;          /* det was floored */
} inv3_t;

static void inv3(const real_t A[3][3], real_t det_min, inv3_t *o)
{
    const real_t c00 = A[1][1] * A[2][2] - A[1][2] * A[2][1];
    const real_t c01 = A[1][2] * A[2][0] - A[1][0] * A[2][2];
    const real_t c02 = A[1][0] * A[2][1] - A[1][1] * A[2][0];
    real_t det = A[0][0] * c00 + A[0][1] * c01 + A[0][2] * c02;
    o->floored = 0;
    if (!(real_abs(det) >= det_min)) {   /* also catches NaN */
        det = (det < R(0.0f)) ? -det_min : det_min;
        o->floored = 1;
    }
    o->inv_det = R(1.0f) / det;
    o->adj[0][0] = c00;
    o->adj[0][1] = A[0][2] * A[2][1] - A[0][1] * A[2][2];
    o->adj[0][2] = A[0][1] * A[1][2] - A[0][2] * A[1][1];
    o->adj[1][0] = c01;
    o->adj[1][1] = A[0][0] * A[2][2] - A[0][2] * A[2][0];
    o->adj[1][2] = A[0][2] * A[1][0] - A[0][0] * A[1][2];
    o->adj[2][0] = c02;
    o->adj[2][1] = A[0][1] * A[2][0] - A[0][0] * A[2][1];
    o->adj[2][2] = A[0][0] * A[1][1] - A[0][1] * A[1][0];
}

/* x = adj(A) b / det. */
static void inv3_apply(const inv3_t *o, const real_t b[3], real_t x[3])
{
    for (int r = 0; r < 3; ++r) {
        x[r] = o->inv_det * (o->adj[r][0] * b[0] + o->adj[r][1] * b[1] + o->adj[r][2] * b[2]);
    }
}

/* Solves A x = b; returns 1 if det A was floored. */
static int solve3(const real_t A[3][3], const real_t b[3], real_t det_min, real_t x[3])
{
    inv3_t o;
    inv3(A, det_min, &o);
    inv3_apply(&o, b, x);
    return o.floored;
}

static int leg_col(int leg, int j)
{
    return FBD_JOINT0 + leg * ROBOT_LEG_JOINTS + j;
}

/* A leg's own block of its foot Jacobian: the foot's motion per joint rate. */
static void leg_inverse(const walk_params_t *p, const real_t J[3][FBD_NDOF], int leg, inv3_t *o)
{
    real_t A[3][3];
    for (int r = 0; r < 3; ++r) {
        for (int j = 0; j < ROBOT_LEG_JOINTS; ++j) {
            A[r][j] = J[r][leg_col(leg, j)];
        }
    }
    inv3(A, p->leg_det_min_m2, o);
}

static void update_modulation(const walk_params_t *p, walk_state_t *s, const walk_input_t *in, int touched[2])
{
    /* A swing's contact early in its single support is its foot scuffing
     * the pad on the way (a long re-planned step passes low), not its
     * landing: it must not stop the swing and press. */
    const int may_land = in->ref->segment != GAIT_SEG_SS || phase_fraction(in->ref) >= p->touchdown_min_phase;
    for (int leg = 0; leg < 2; ++leg) {
        const int role = in->roles.role[leg];
        const int contact = in->contact[leg] != 0 && (role != WALK_ROLE_SWING || may_land);
        if (role == WALK_ROLE_SWING && s->prev_role[leg] != WALK_ROLE_SWING) {
            s->modulated[leg] = 0;   /* a new swing: lift-off, not a touchdown */
        }
        if ((role == WALK_ROLE_SWING && contact && !s->prev_contact[leg]) ||
            (role == WALK_ROLE_ACCEPT && contact)) {
            s->modulated[leg] = 1;
        }
        if (role == WALK_ROLE_SUPPORT) {
            s->modulated[leg] = 0;
        }
        /* "The pad is squeezed": in contact after this swing's touchdown;
         * an accepting foot stays pressing through a bounce, so that its
         * press brings it back instead of the weight transfer stalling. */
        touched[leg] = s->modulated[leg] && (contact || role == WALK_ROLE_ACCEPT);
        s->prev_role[leg] = role;
        s->prev_contact[leg] = contact;
    }
}

/* Lambda^-1 = J_leg H_leg^-1 J_leg^T: the foot's acceleration per unit
 * force with the base's acceleration given (H_leg the leg's 3 x 3 joint
 * block of H; its determinant is floored like any other solve here). */
static void leg_mobility(const real_t H[FBD_NDOF][FBD_NDOF], const real_t J[3][FBD_NDOF], int leg,
                         real_t out[3][3])
{
    real_t Hl[3][3], X[3][3];   /* X = H_leg^-1 J_leg^T, column by column */
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            Hl[r][c] = H[leg_col(leg, r)][leg_col(leg, c)];
        }
    }
    for (int a = 0; a < 3; ++a) {
        real_t b[3], x[3];
        for (int j = 0; j < 3; ++j) {
            b[j] = J[a][leg_col(leg, j)];
        }
        (void)solve3(Hl, b, R(1e-9f), x);
        for (int j = 0; j < 3; ++j) {
            X[j][a] = x[j];
        }
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            real_t sum = R(0.0f);
            for (int j = 0; j < 3; ++j) {
                sum += J[r][leg_col(leg, j)] * X[j][c];
            }
            out[r][c] = sum;
        }
    }
}

static real_t damping(real_t zeta, real_t mass, real_t stiffness)
{
    return R(2.0f) * zeta * real_sqrt(real_abs(mass * stiffness));
}


/* The load a foot is taken to carry: the smaller of the one the controller
 * asks of it and the one its sensor reads (a foot the ground does not yet
 * push back on cannot take a moment), never negative. */
static real_t carried_n(real_t asked_n, real_t measured_n)
{
    return real_clamp(asked_n < measured_n ? asked_n : measured_n, R(0.0f), R(1e4f));
}

/* Moves d in [d_lo, d_hi] (N along WALK_AX_Z, N.m about WALK_AX_PITCH) of the
 * ground's wrench onto the other foot so that the supporting foot's moment
 * comes to per_n times its load, in one linear step. Returns 1 if it moved. */
static int shift_to_other(const real_t At[3][3], const real_t Jo[3][FBD_NDOF], int axis, real_t d_lo,
                          real_t d_hi, real_t per_n, real_t za, real_t fz_meas, fbd_wrench_t *wc,
                          fbd_wrench_t *other, real_t gen[FBD_NDOF])
{
    real_t dgen[3], dw[3];
    for (int r = 0; r < 3; ++r) {
        dgen[r] = -Jo[axis][r];
    }
    (void)solve3(At, dgen, R(0.5f), dw);
    const real_t load = carried_n(wc->fz_n, fz_meas);
    const real_t dload = wc->fz_n < fz_meas ? dw[1] : R(0.0f);
    const real_t c_g = wc->my_nm + za * wc->fx_n;
    const real_t den = (dw[2] + za * dw[0]) - per_n * dload;
    if (!(real_abs(den) > R(1e-4f)) || c_g >= per_n * load) {
        return 0;
    }
    const real_t d = real_clamp((per_n * load - c_g) / den, d_lo, d_hi);
    if (d == R(0.0f)) {
        return 0;
    }
    (&other->fx_n)[axis] += d;
    wc->fx_n += d * dw[0];
    wc->fz_n += d * dw[1];
    wc->my_nm += d * dw[2];
    for (int c = 0; c < FBD_NDOF; ++c) {
        gen[c] -= Jo[axis][c] * d;
    }
    return 1;
}


/* What one unit of base x acceleration changes (step 4 is linear in it): the
 * joints, the inverse dynamics, the support wrench and moment (dc). It depends
 * on the cycle's pose alone, so the DCM law's CoP and the relaxation share one. */
typedef struct {
    real_t dqdd[FBD_NDOF], dgen[FBD_NDOF], dw[3];
    real_t dc;
    int ready;
} base_x_unit_t;

static const base_x_unit_t *base_x_unit(const real_t H[FBD_NDOF][FBD_NDOF],
                                        const real_t J[2][3][FBD_NDOF], const inv3_t leg_inv[2],
                                        const real_t At[3][3], real_t za, base_x_unit_t *u)
{
    if (u->ready) {
        return u;
    }
    for (int i = 0; i < FBD_NDOF; ++i) {
        u->dqdd[i] = R(0.0f);
    }
    u->dqdd[FBD_BASE_X] = R(1.0f);
    for (int leg = 0; leg < 2; ++leg) {
        real_t b[3], x[3];
        for (int r = 0; r < 3; ++r) {
            b[r] = -J[leg][r][FBD_BASE_X];
        }
        inv3_apply(&leg_inv[leg], b, x);
        for (int j = 0; j < ROBOT_LEG_JOINTS; ++j) {
            u->dqdd[leg_col(leg, j)] = x[j];
        }
    }
    for (int r = 0; r < FBD_NDOF; ++r) {
        u->dgen[r] = R(0.0f);
        for (int k = 0; k < FBD_NDOF; ++k) {
            u->dgen[r] += H[r][k] * u->dqdd[k];
        }
    }
    (void)solve3(At, u->dgen, R(0.5f), u->dw);
    u->dc = u->dw[2] + za * u->dw[0];
    u->ready = 1;
    return u;
}

/* Moves the x acceleration so that the supporting foot's moment about its
 * ground point (c_g now) becomes c_target. Returns 0, changing nothing,
 * where the moment hardly depends on it. */
static int steer_base_x(const base_x_unit_t *u, real_t c_g, real_t c_target, real_t qdd[FBD_NDOF],
                        real_t gen[FBD_NDOF], fbd_wrench_t *wc)
{
    if (!(real_abs(u->dc) > R(0.05f))) {    /* dc in N.m per m/s2, of the order of m z0 */
        return 0;
    }
    const real_t t = real_clamp((c_target - c_g) / u->dc, R(-20.0f), R(20.0f));
    for (int i = 0; i < FBD_NDOF; ++i) {
        qdd[i] += t * u->dqdd[i];
        gen[i] += t * u->dgen[i];
    }
    wc->fx_n += t * u->dw[0];
    wc->fz_n += t * u->dw[1];
    wc->my_nm += t * u->dw[2];
    return 1;
}

/* The whole robot's CoM error, to first order about the measured pose: the
 * legs' joints moved by A^-1 (dx_foot - J_base dx_base), weighed by row x of H
 * (momentum per joint rate), since a push moves the base and not the swing foot. */
static void com_error(const real_t H[FBD_NDOF][FBD_NDOF], const real_t J[2][3][FBD_NDOF],
                      const inv3_t leg_inv[2], const fbd_pose_t foot_pose[2], const gait_ref_t *ref,
                      const real_t q[FBD_NDOF], const real_t qd[FBD_NDOF], real_t *e_x_m, real_t *e_xd_m_s)
{
    const gait_state_t *b = &ref->base;
    real_t dq[FBD_NDOF], dqd[FBD_NDOF];
    dq[FBD_BASE_X] = q[FBD_BASE_X] - b->x_m;
    dq[FBD_BASE_Z] = q[FBD_BASE_Z] - b->z_m;
    dq[FBD_BASE_PITCH] = q[FBD_BASE_PITCH] - b->pitch_rad;
    dqd[FBD_BASE_X] = qd[FBD_BASE_X] - b->xd_m_s;
    dqd[FBD_BASE_Z] = qd[FBD_BASE_Z] - b->zd_m_s;
    dqd[FBD_BASE_PITCH] = qd[FBD_BASE_PITCH] - b->pitchd_rad_s;
    for (int leg = 0; leg < 2; ++leg) {
        const gait_state_t *f = &ref->foot[leg];
        const real_t dx[3] = { foot_pose[leg].x_m - f->x_m, foot_pose[leg].z_m - f->z_m,
                               foot_pose[leg].pitch_rad - f->pitch_rad };
        const real_t dv_ref[3] = { f->xd_m_s, f->zd_m_s, f->pitchd_rad_s };
        real_t rx[3], rv[3], jx[3], jv[3];
        for (int r = 0; r < 3; ++r) {
            real_t v = R(0.0f);
            for (int c = 0; c < FBD_NDOF; ++c) {
                v += J[leg][r][c] * qd[c];
            }
            rx[r] = dx[r];
            rv[r] = v - dv_ref[r];
            for (int c = 0; c < FBD_NBASE; ++c) {
                rx[r] -= J[leg][r][c] * dq[c];
                rv[r] -= J[leg][r][c] * dqd[c];
            }
        }
        inv3_apply(&leg_inv[leg], rx, jx);
        inv3_apply(&leg_inv[leg], rv, jv);
        for (int j = 0; j < ROBOT_LEG_JOINTS; ++j) {
            dq[leg_col(leg, j)] = jx[j];
            dqd[leg_col(leg, j)] = jv[j];
        }
    }
    real_t ex = R(0.0f), ev = R(0.0f);
    for (int c = 0; c < FBD_NDOF; ++c) {
        ex += H[FBD_BASE_X][c] * dq[c];
        ev += H[FBD_BASE_X][c] * dqd[c];
    }
    const real_t mass = real_clamp(H[FBD_BASE_X][FBD_BASE_X], R(1e-3f), R(1e4f));
    *e_x_m = ex / mass;
    *e_xd_m_s = ev / mass;
}

/* Where the DCM law's CoP may lie under one foot: its sole, margin_m in. */
static void dcm_sole(const robot_model_t *m, real_t ankle_x_m, real_t margin_m, real_t *heel_m, real_t *toe_m)
{
    *heel_m = ankle_x_m - m->sole_heel_m + margin_m;
    *toe_m = ankle_x_m + m->sole_toe_m - margin_m;
}

/* Derived once a cycle and shared by the stages (one kinematic pass, one
 * inverse per leg), then built up by them. */
typedef struct {
    real_t q[FBD_NDOF], qd[FBD_NDOF];
    fbd_wrench_t meas[2];                /* the foot sensors, sanitised */
    int touched[2];                      /* update_modulation's "the pad is squeezed" */
    fbd_kin_t kin;
    real_t J[2][3][FBD_NDOF], jdqd[2][3];
    fbd_pose_t foot_pose[2];             /* each ankle: the free feet, the sole limits */
    real_t H[FBD_NDOF][FBD_NDOF];
    inv3_t leg_inv[2];                   /* each leg's Jacobian block */
    real_t qdd[FBD_NDOF];
    int support;                         /* the supporting leg, -1 for none */
    int pressing[2];                     /* a free foot on the ground: force mode */
    fbd_wrench_t known[2];               /* the free feet's wrenches in the inverse dynamics */
    real_t At[3][3];                     /* J_c,base^T of the supporting foot */
    real_t gen[FBD_NDOF];                /* the inverse dynamics, then the torques */
    fbd_wrench_t wc;                     /* the supporting foot's wrench */
    unsigned flags;
} walk_cycle_t;

/* The DCM law's input and the CoP range of the feet on the ground; returns
 * 0 where no foot is on the ground (the law has nothing to steer with). */
static int dcm_law_input(const walk_params_t *p, const walk_input_t *in, const walk_cycle_t *c,
                         const real_t base_x_ref[3], dcm_input_t *d)
{
    real_t e_x, e_xd;
    com_error(c->H, c->J, c->leg_inv, c->foot_pose, in->ref, c->q, c->qd, &e_x, &e_xd);
    *d = (dcm_input_t){ base_x_ref[0] + e_x, base_x_ref[1] + e_xd, base_x_ref[0], base_x_ref[1],
                        base_x_ref[2], in->ref->u_m_s2, R(1e4f), R(-1e4f) };
    int on_ground = 0;
    for (int leg = 0; leg < 2; ++leg) {
        on_ground += in->roles.role[leg] == WALK_ROLE_SUPPORT || c->touched[leg];
    }
    const real_t margin = on_ground > 1 ? p->dcm_ds_margin_m : p->dcm_cop_margin_m;
    for (int leg = 0; leg < 2; ++leg) {
        if (in->roles.role[leg] == WALK_ROLE_SUPPORT || c->touched[leg]) {
            real_t heel, toe;
            dcm_sole(&p->model, c->foot_pose[leg].x_m, margin, &heel, &toe);
            d->cop_lo_m = heel < d->cop_lo_m ? heel : d->cop_lo_m;
            d->cop_hi_m = toe > d->cop_hi_m ? toe : d->cop_hi_m;
        }
    }
    return !(d->cop_hi_m < d->cop_lo_m);
}

/* 1. The base's acceleration: Eq. 7 on every axis, or with the DCM law the x
 * row from its CoP under any foot on the ground. Returns 1 where the law
 * commanded a CoP (out->dcm). */
static int base_acceleration(const walk_params_t *p, walk_state_t *s, const walk_input_t *in, walk_cycle_t *c,
                             walk_out_t *out)
{
    const gait_ref_t *ref = in->ref;
    const real_t base_ref[WALK_NAX][3] = {
        { ref->base.x_m, ref->base.xd_m_s, ref->base.xdd_m_s2 },
        { ref->base.z_m + real_clamp(real_sanitize(in->base_dz_m), R(-0.2f), R(0.2f)),
          ref->base.zd_m_s + real_clamp(real_sanitize(in->base_dzd_m_s), R(-5.0f), R(5.0f)),
          ref->base.zdd_m_s2 + real_clamp(real_sanitize(in->base_dzdd_m_s2), R(-50.0f), R(50.0f)) },
        { ref->base.pitch_rad, ref->base.pitchd_rad_s, ref->base.pitchdd_rad_s2 },
    };
    for (int a = 0; a < WALK_NAX; ++a) {
        const real_t b0 = damping(p->base_zeta, p->base_mass[a], p->base_stiffness[a]);
        const real_t f = -b0 * (c->qd[a] - base_ref[a][1]) - p->base_stiffness[a] * (c->q[a] - base_ref[a][0]);
        /* M0 floored: a parameter, but a division all the same. */
        c->qdd[a] = base_ref[a][2] + f / real_clamp(p->base_mass[a], R(1e-3f), R(1e4f));
        out->base_acc_cmd[a] = c->qdd[a];
    }
    out->dcm = (dcm_out_t){ R(0.0f), R(0.0f), R(0.0f), R(0.0f), R(0.0f), 0 };
    out->dcm_beyond = 0;
    if (p->balance != WALK_BALANCE_DCM) {
        return 0;
    }
    dcm_input_t d;
    if (!dcm_law_input(p, in, c, base_ref[WALK_AX_X], &d)) {
        s->dcm.valid = 0;
        return 0;
    }
    dcm_step(&p->dcm, &s->dcm, &d, &out->dcm);
    c->qdd[FBD_BASE_X] = out->dcm.xdd_cmd_m_s2;
    out->base_acc_cmd[FBD_BASE_X] = c->qdd[FBD_BASE_X];
    return 1;
}

/* The DCM law's CoP as the supporting foot's moment (c_g now): its feedback
 * on top of the whole body's CoP for the plan, scaled by g / (g + z''); flags a
 * capture point beyond the sole (docs/balance.md, "DCM balance"). */
static real_t dcm_support_moment(const walk_params_t *p, const base_x_unit_t *u, fbd_pose_t ankle, real_t load,
                                 real_t c_g, real_t c_lo, real_t c_hi, real_t xdd_plan_m_s2,
                                 const real_t qdd[FBD_NDOF], walk_out_t *out)
{
    const robot_model_t *m = &p->model;
    const real_t c_plan = c_g + u->dc * (xdd_plan_m_s2 - qdd[FBD_BASE_X]);
    const real_t cop_plan = ankle.x_m - c_plan / (load > R(1.0f) ? load : R(1.0f));
    const real_t g = m->gravity_m_s2;
    const real_t lift = real_clamp(g + qdd[FBD_BASE_Z], R(0.5f) * g, R(2.0f) * g);
    real_t heel, toe;
    dcm_sole(m, ankle.x_m, p->dcm_cop_margin_m, &heel, &toe);
    const real_t capture = cop_plan + (out->dcm.xi_m - out->dcm.xi_ref_m);
    out->dcm_beyond = capture > toe || capture < heel;
    const real_t cop = real_clamp(cop_plan + (out->dcm.cop_cmd_m - out->dcm.cop_ref_m) * g / lift, heel, toe);
    return real_clamp((ankle.x_m - cop) * load, c_lo, c_hi);
}

/* 0. The inputs, NaN replaced by zero (and flagged), and the cycle's one
 * kinematic pass: Jacobians, J' q', the ankles, H, the legs' inverses. */
static void cycle_inputs(const walk_input_t *in, walk_cycle_t *c)
{
    c->flags = 0;
    for (int i = 0; i < FBD_NDOF; ++i) {
        c->q[i] = real_sanitize(in->q[i]);
        c->qd[i] = real_sanitize(in->qd[i]);
        if (c->q[i] != in->q[i] || c->qd[i] != in->qd[i]) {
            c->flags |= WALK_FLAG_BAD_INPUT;
        }
    }
    for (int leg = 0; leg < 2; ++leg) {
        c->meas[leg].fx_n = real_sanitize(in->foot[leg].fx_n);
        c->meas[leg].fz_n = real_sanitize(in->foot[leg].fz_n);
        c->meas[leg].my_nm = real_sanitize(in->foot[leg].my_nm);
    }
}

static void cycle_kinematics(const walk_params_t *p, walk_cycle_t *c)
{
    fbd_kin(&p->model, c->q, &c->kin);
    fbd_kin_feet_jdot_qd(&c->kin, c->qd, c->jdqd);
    for (int leg = 0; leg < 2; ++leg) {
        fbd_kin_foot_jacobian(&c->kin, leg, c->J[leg]);
        fbd_kin_foot_pose(&c->kin, leg, &c->foot_pose[leg]);
    }
    fbd_kin_mass_matrix(&c->kin, c->H);
    for (int leg = 0; leg < 2; ++leg) {
        leg_inverse(p, c->J[leg], leg, &c->leg_inv[leg]);
    }
}

/* A free foot's reference: the plan's, held on the ground once the foot is
 * modulated, and pushed on down while an accepting foot has not landed. */
static void free_foot_reference(const walk_params_t *p, const walk_input_t *in, const walk_cycle_t *c, int leg,
                                int modulated, real_t xr[WALK_NAX], real_t vr[WALK_NAX], real_t ar[WALK_NAX])
{
    const gait_state_t *fr = &in->ref->foot[leg];
    xr[WALK_AX_X] = fr->x_m, xr[WALK_AX_Z] = fr->z_m, xr[WALK_AX_PITCH] = fr->pitch_rad;
    vr[WALK_AX_X] = fr->xd_m_s, vr[WALK_AX_Z] = fr->zd_m_s, vr[WALK_AX_PITCH] = fr->pitchd_rad_s;
    ar[WALK_AX_X] = fr->xdd_m_s2, ar[WALK_AX_Z] = fr->zdd_m_s2, ar[WALK_AX_PITCH] = fr->pitchdd_rad_s2;
    if (in->roles.role[leg] == WALK_ROLE_ACCEPT && !c->touched[leg]) {
        const real_t late_s = real_clamp(in->ref->phase_time_s, R(0.0f), R(1.0f));
        const real_t depth = real_clamp(p->touchdown_search_m_s * late_s, R(0.0f), p->touchdown_search_max_m);
        xr[WALK_AX_Z] -= depth;
        if (depth < p->touchdown_search_max_m) {
            vr[WALK_AX_Z] -= p->touchdown_search_m_s;
        }
    }
    if (modulated) {
        xr[WALK_AX_Z] = p->contact_z_m - p->pad_thickness_m;
        vr[WALK_AX_Z] = R(0.0f);
        ar[WALK_AX_Z] = R(0.0f);
    }
}

/* The foot's velocity along one axis: row a of J q'. */
static real_t foot_rate(const walk_cycle_t *c, int leg, int a)
{
    real_t v = R(0.0f);
    for (int k = 0; k < FBD_NDOF; ++k) {
        v += c->J[leg][a][k] * c->qd[k];
    }
    return v;
}

/* 2. A free foot's acceleration, Eq. 4 per axis (foot_imp.h), or on the
 * ground its press. */
static void free_foot_acceleration(const walk_params_t *p, const walk_state_t *s, const walk_input_t *in,
                                   walk_cycle_t *c, int leg, real_t acc[WALK_NAX], walk_out_t *out)
{
    real_t minv[3][3];
    leg_mobility(c->H, c->J[leg], leg, minv);
    const fbd_pose_t pose = c->foot_pose[leg];
    const real_t x[WALK_NAX] = { pose.x_m, pose.z_m, pose.pitch_rad };
    const int modulated = p->modulation && s->modulated[leg];
    real_t xr[WALK_NAX], vr[WALK_NAX], ar[WALK_NAX];
    free_foot_reference(p, in, c, leg, modulated, xr, vr, ar);
    const int pressing = c->pressing[leg] = c->touched[leg] && p->modulation;
    /* f0 while the pad is squeezed: (0, K_u t_pad - w, 0). */
    const real_t f0[WALK_NAX] = {
        R(0.0f),
        c->touched[leg] ? qr_to_real(fi_press_force(qr_from_real(p->foot_stiffness[WALK_AX_Z]),
                                                    qr_from_real(p->pad_thickness_m),
                                                    qr_from_real(in->roles.load_n[leg])))
                        : R(0.0f),
        R(0.0f)
    };
    for (int a = 0; a < WALK_NAX; ++a) {
        const fi_axis_in_t ax = {
            .stiffness = qr_from_real(p->foot_stiffness[a]),
            .zeta = qr_from_real(modulated ? p->foot_zeta_contact : p->foot_zeta),
            .mobility = qr_from_real(minv[a][a]),
            .damping_cap = qr_from_real(p->foot_damping_cap),
            .dt_s = qr_dt_from_real(real_clamp(p->dt_s, R(1e-4f), R(0.1f))),
            .pressing = pressing,
            .x = qr_from_real(x[a]), .x_ref = qr_from_real(xr[a]),
            .v = qr_from_real(foot_rate(c, leg, a)), .v_ref = qr_from_real(vr[a]),
            .a_ref = qr_from_real(ar[a]), .f0 = qr_from_real(f0[a]),
        };
        fi_axis_out_t imp;
        fi_axis(&ax, &imp);
        if (imp.capped) {
            c->flags |= WALK_FLAG_DAMPING_CAPPED;
        }
        out->foot_mass[leg][a] = qr_to_real(imp.mass);
        out->foot_damping[leg][a] = qr_to_real(imp.damping);
        if (pressing) {
            /* Eq. 4 at rest: the foot stays put and the leg presses with the
             * force that balances the impedance (ground on foot = -force). No
             * measured-force feedback: through the stiff pad that loop diverges. */
            acc[a] = R(0.0f);
            (&c->known[leg].fx_n)[a] = -qr_to_real(imp.force);
            if (a == WALK_AX_Z && c->known[leg].fz_n < R(0.0f)) {
                /* A foot on the ground presses or lets go; the damping of
                 * its landing must not pull it off. */
                c->known[leg].fz_n = R(0.0f);
            }
        } else {
            /* Eq. 4 with M_u = Lambda: only f0 - f goes through Lambda^-1
             * (added below), so each axis answers a force along it as
             * (Lambda_ii, B_ii, K_ii). */
            acc[a] = qr_to_real(imp.acc);
        }
    }
    if (!pressing) {
        const fbd_wrench_t *f = &c->meas[leg];
        const real_t force[WALK_NAX] = { f0[0] + f->fx_n, f0[1] + f->fz_n, f0[2] + f->my_nm };
        for (int a = 0; a < WALK_NAX; ++a) {
            acc[a] += minv[a][0] * force[0] + minv[a][1] * force[1] + minv[a][2] * force[2];
        }
    }
}

/* 3. A leg's joint accelerations for its foot's: J_leg qdd_leg = a_foot -
 * J' q' - J_base qdd_base. */
static void leg_joint_accelerations(walk_cycle_t *c, int leg, const real_t acc[WALK_NAX], walk_out_t *out)
{
    real_t rhs[3], qdd_leg[3];
    for (int r = 0; r < 3; ++r) {
        out->foot_acc_cmd[leg][r] = acc[r];
        rhs[r] = acc[r] - c->jdqd[leg][r];
        for (int k = 0; k < FBD_NBASE; ++k) {
            rhs[r] -= c->J[leg][r][k] * c->qdd[k];
        }
    }
    inv3_apply(&c->leg_inv[leg], rhs, qdd_leg);
    if (c->leg_inv[leg].floored) {
        c->flags |= WALK_FLAG_LEG_SINGULAR;
    }
    for (int j = 0; j < ROBOT_LEG_JOINTS; ++j) {
        c->qdd[leg_col(leg, j)] = qdd_leg[j];
    }
}

/* 2 and 3 for both legs; the supporting leg's foot stays where it is. */
static void leg_accelerations(const walk_params_t *p, const walk_state_t *s, const walk_input_t *in,
                              walk_cycle_t *c, walk_out_t *out)
{
    c->support = -1;
    for (int leg = 0; leg < 2; ++leg) {
        real_t acc[WALK_NAX] = { R(0.0f), R(0.0f), R(0.0f) };
        c->pressing[leg] = 0;
        c->known[leg] = c->meas[leg];
        for (int a = 0; a < WALK_NAX; ++a) {
            out->foot_mass[leg][a] = out->foot_damping[leg][a] = R(0.0f);
        }
        if (in->roles.role[leg] == WALK_ROLE_SUPPORT) {
            c->support = leg;
            c->known[leg].fx_n = c->known[leg].fz_n = c->known[leg].my_nm = R(0.0f);
        } else {
            free_foot_acceleration(p, s, in, c, leg, acc, out);
        }
        leg_joint_accelerations(c, leg, acc, out);
    }
}

/* The moment limits of a foot's ground point for its load: the sole,
 * margin_m in at the toe and the heel. */
static void sole_moment_limits(const robot_model_t *m, real_t margin_m, real_t load_n, real_t *lo_nm, real_t *hi_nm)
{
    *lo_nm = -(m->sole_toe_m - margin_m) * load_n;
    *hi_nm = (m->sole_heel_m - margin_m) * load_n;
}

/* A pressing foot takes a share of the support's horizontal force and moment
 * by its load, so both CoPs sit alike under their ankles; its moment stays
 * within its sole. Returns 1 if any foot took a share. */
static int share_with_pressing_feet(const walk_params_t *p, walk_cycle_t *c)
{
    int shared = 0;
    for (int leg = 0; leg < 2; ++leg) {
        if (leg == c->support || !c->pressing[leg]) {
            continue;
        }
        fbd_wrench_t *k = &c->known[leg];
        /* Its share follows the load it has, not only the one it asks for. */
        const real_t fa = carried_n(k->fz_n, c->meas[leg].fz_n);
        const real_t fs = real_clamp(c->wc.fz_n, R(0.0f), R(1e4f));
        const real_t share = fa / (fa + fs + R(1.0f));   /* +1 N: never 0 / 0 */
        k->fx_n += share * c->wc.fx_n;
        k->my_nm += share * c->wc.my_nm;
        const real_t za = real_clamp(c->foot_pose[leg].z_m, R(0.0f), R(0.5f));
        real_t lo, hi;
        sole_moment_limits(&p->model, p->accept_cop_margin_m, fa, &lo, &hi);
        lo -= za * k->fx_n;
        hi -= za * k->fx_n;
        const real_t my = real_clamp(k->my_nm, lo, hi < lo ? lo : hi);
        if (my != k->my_nm) {
            c->flags |= WALK_FLAG_COP_LIMITED;
        }
        k->my_nm = my;
        shared = 1;
    }
    return shared;
}

/* 4. The supporting foot's wrench from the base rows: J_c,base^T w_c =
 * rows 0..2 of the inverse dynamics with every other foot's wrench; a
 * second pass once the pressing feet have taken their shares. */
static void support_wrench(const walk_params_t *p, walk_cycle_t *c)
{
    c->wc = (fbd_wrench_t){ R(0.0f), R(0.0f), R(0.0f) };
    if (c->support >= 0) {
        for (int r = 0; r < 3; ++r) {
            for (int k = 0; k < 3; ++k) {
                c->At[r][k] = c->J[c->support][k][r];
            }
        }
    }
    for (int pass = 0; pass < 2; ++pass) {
        fbd_kin_inverse_dynamics(&c->kin, c->qd, c->qdd, c->known, c->gen);
        if (c->support < 0) {
            break;
        }
        real_t w[3];
        (void)solve3(c->At, c->gen, R(0.5f), w);   /* det is 1: unit upper triangular */
        c->wc.fx_n = w[0];
        c->wc.fz_n = w[1];
        c->wc.my_nm = w[2];
        if (pass == 1 || !share_with_pressing_feet(p, c)) {
            break;
        }
    }
}

/* The supporting foot's sole against its moment: the moment about the
 * ground point under the ankle (c_g) and its limits for the load the foot
 * has (the measured one, when it is less than the computed one). */
typedef struct {
    fbd_pose_t ankle;
    real_t za, fz_meas;
    real_t c_lo, c_hi, c_g;
    base_x_unit_t unit;                  /* filled on first use */
} sole_t;

static void sole_update(const walk_params_t *p, const walk_cycle_t *c, sole_t *o)
{
    sole_moment_limits(&p->model, p->cop_margin_m, carried_n(c->wc.fz_n, o->fz_meas), &o->c_lo, &o->c_hi);
    o->c_g = c->wc.my_nm + o->za * c->wc.fx_n;
}

static const base_x_unit_t *sole_unit(walk_cycle_t *c, sole_t *o)
{
    return base_x_unit(c->H, c->J, c->leg_inv, c->At, o->za, &o->unit);
}

/* Load shifting: first the moment, then the weight, then the moment the
 * measured load of the foot ahead allows: it brakes with its own sole
 * before the schedule of the weight is touched. */
static void shift_load_ahead(const walk_params_t *p, walk_cycle_t *c, int other, sole_t *o)
{
    const robot_model_t *m = &p->model;
    const real_t za_o = real_clamp(c->foot_pose[other].z_m, R(0.0f), R(0.5f));
    const real_t per_n = -(m->sole_toe_m - p->cop_margin_m);
    for (int k = 0; k < 3; ++k) {
        const int axis = (k == 1) ? WALK_AX_Z : WALK_AX_PITCH;
        real_t d_lo, d_hi;
        if (axis == WALK_AX_Z) {
            d_lo = R(0.0f);
            d_hi = c->wc.fz_n - p->load_shift_min_n;   /* about: dfz_support = -dfz_other */
        } else {
            const fbd_wrench_t *ko = &c->known[other];
            const real_t fa = carried_n(ko->fz_n, c->meas[other].fz_n);
            const real_t c_o = ko->my_nm + za_o * ko->fx_n;
            d_lo = -(m->sole_toe_m - p->accept_cop_margin_m) * fa - c_o;
            d_hi = R(0.0f);
        }
        if (d_hi > d_lo && shift_to_other(c->At, c->J[other], axis, d_lo, d_hi, per_n, o->za, o->fz_meas, &c->wc,
                                          &c->known[other], c->gen)) {
            c->flags |= WALK_FLAG_LOAD_SHIFTED;
        }
    }
    sole_update(p, c, o);
}

/* The pressing foot other than the supporting one, or -1. */
static int pressing_other(const walk_cycle_t *c)
{
    int other = -1;
    for (int leg = 0; leg < 2; ++leg) {
        if (leg != c->support && c->pressing[leg]) {
            other = leg;
        }
    }
    return other;
}

/* 4b. The supporting foot's CoP x_a - (my + z_a fx) / fz kept in its sole: an
 * ankle torque the ground cannot react spins the light foot, not the base
 * (docs/control.md, "The walking controller"). */
static void support_sole_limit(const walk_params_t *p, const walk_input_t *in, walk_cycle_t *c, int dcm_cop,
                               walk_out_t *out)
{
    sole_t o = { .ankle = c->foot_pose[c->support], .unit = { .ready = 0 } };
    o.za = real_clamp(o.ankle.z_m, R(0.0f), R(0.5f));
    o.fz_meas = c->meas[c->support].fz_n;
    if (c->wc.fz_n <= R(0.0f)) {
        c->flags |= WALK_FLAG_UNLOADED;
    }
    sole_update(p, c, &o);
    const int other = pressing_other(c);
    if (dcm_cop && other < 0) {
        const base_x_unit_t *u = sole_unit(c, &o);
        const real_t load = carried_n(c->wc.fz_n, o.fz_meas);
        const real_t c_dcm = dcm_support_moment(p, u, o.ankle, load, o.c_g, o.c_lo, o.c_hi, in->ref->base.xdd_m_s2,
                                                c->qdd, out);
        if (steer_base_x(u, o.c_g, c_dcm, c->qdd, c->gen, &c->wc)) {
            out->base_acc_cmd[FBD_BASE_X] = c->qdd[FBD_BASE_X];
            o.c_g = c->wc.my_nm + o.za * c->wc.fx_n;
        }
    }
    /* Only towards the foot ahead when the toe binds (a base running ahead):
     * both ways rescheduled the nominal transfer at every lift-off, where the
     * rear foot's limits vanish with its load. */
    const int ahead = other >= 0 && c->foot_pose[other].x_m > o.ankle.x_m;
    if (p->load_shift && ahead && o.c_g < o.c_lo - p->load_shift_deadband_nm) {
        shift_load_ahead(p, c, other, &o);
    }
    if (p->relax_base_x && (o.c_g < o.c_lo || o.c_g > o.c_hi)) {
        /* Give up base x rather than pitch: clipping the moment took it out
         * of the pitch, and a push threw the trunk over. */
        if (steer_base_x(sole_unit(c, &o), o.c_g, o.c_g < o.c_lo ? o.c_lo : o.c_hi, c->qdd, c->gen, &c->wc)) {
            out->base_acc_cmd[FBD_BASE_X] = c->qdd[FBD_BASE_X];
            c->flags |= WALK_FLAG_BASE_X_RELAXED;
        }
    }
    const real_t my = real_clamp(c->wc.my_nm, o.c_lo - o.za * c->wc.fx_n, o.c_hi - o.za * c->wc.fx_n);
    if (my != c->wc.my_nm) {
        c->flags |= WALK_FLAG_COP_LIMITED;
    }
    c->wc.my_nm = my;
}

/* The supporting leg's torques: the ground's wrench through its Jacobian,
 * and the foot's rocking on the pad (which the model holds still) damped
 * at the ankle with the foot's measured pitch rate. */
static void support_torques(const walk_params_t *p, walk_cycle_t *c)
{
    const int leg = c->support;
    const real_t wv[3] = { c->wc.fx_n, c->wc.fz_n, c->wc.my_nm };
    for (int k = FBD_JOINT0; k < FBD_NDOF; ++k) {
        for (int r = 0; r < 3; ++r) {
            c->gen[k] -= c->J[leg][r][k] * wv[r];
        }
    }
    c->gen[leg_col(leg, JOINT_ANKLE)] -= p->support_pitch_damping_nms * foot_rate(c, leg, WALK_AX_PITCH);
}

/* 5. Saturation. */
static void saturate_torques(const walk_params_t *p, walk_cycle_t *c, walk_out_t *out)
{
    for (int k = 0; k < ROBOT_NUM_JOINTS; ++k) {
        const real_t lim = p->tau_max_nm[k % ROBOT_LEG_JOINTS];
        const real_t tau = real_sanitize(c->gen[FBD_JOINT0 + k]);
        out->tau_nm[k] = real_clamp(tau, -lim, lim);
        if (out->tau_nm[k] != tau) {
            c->flags |= WALK_FLAG_TAU_SATURATED;
        }
    }
}

void walk_ctrl_step(const walk_params_t *p, walk_state_t *s, const walk_input_t *in, walk_out_t *out)
{
    walk_cycle_t c;
    cycle_inputs(in, &c);
    update_modulation(p, s, in, c.touched);
    cycle_kinematics(p, &c);
    const int dcm_cop = base_acceleration(p, s, in, &c, out);
    leg_accelerations(p, s, in, &c, out);
    support_wrench(p, &c);
    if (c.support >= 0) {
        support_sole_limit(p, in, &c, dcm_cop, out);
        support_torques(p, &c);
    }
    out->support_wrench = c.wc;
    out->support_leg = c.support;
    out->free_wrench[0] = c.known[0];
    out->free_wrench[1] = c.known[1];
    saturate_torques(p, &c, out);
    out->flags = c.flags;
}
