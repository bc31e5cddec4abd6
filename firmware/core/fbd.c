/* Planar floating-base dynamics: one forward pass of positions (fbd_kin)
 * shared by everything, a motion pass for each (qd, qdd), a Newton-Euler backward pass for the inverse dynamics, and
 * the mass matrix from the bodies' CoM Jacobians.
 *
 * The two dynamic terms are built by different algorithms on purpose:
 * H from sum_i J_i^T M_i J_i and b from the recursion, so that
 * "inverse dynamics == H qdd + b" (tests/test_fbd.py) checks one against
 * the other instead of restating itself.
 *
 * Planar algebra, with y the pitch axis and vectors (x, z):
 *   w x r   = (w r_z, -w r_x)           (angular rate about +y crossed with r)
 *   r x f   = r_z f_x - r_x f_z          (moment about +y of f applied at r)
 *   a point at r from an axis turning at (w, alpha) accelerates by
 *   alpha x r - w^2 r relative to the axis.
 */
#include "fbd.h"

#include <stddef.h>

typedef struct {
    real_t x, z;
} v2_t;

static v2_t v2(real_t x, real_t z)
{
    v2_t r = { x, z };
    return r;
}
static v2_t add(v2_t a, v2_t b) { return v2(a.x + b.x, a.z + b.z); }
static v2_t sub(v2_t a, v2_t b) { return v2(a.x - b.x, a.z - b.z); }
static v2_t scale(real_t s, v2_t a) { return v2(s * a.x, s * a.z); }
static v2_t w_cross(real_t w, v2_t r) { return v2(w * r.z, -w * r.x); }
static real_t moment(v2_t r, v2_t f) { return r.z * f.x - r.x * f.z; }

/* Acceleration of a point at r from an axis of the same body. No linear
 * velocities: in the world frame there is no Coriolis term, only the
 * centripetal -w^2 r. */
static v2_t carry_acc(v2_t a_axis, real_t w, real_t alpha, v2_t r)
{
    return sub(add(a_axis, w_cross(alpha, r)), scale(w * w, r));
}

/* Mass properties and the two offsets that place a body on its parent. */
typedef struct {
    real_t mass_kg, inertia_kgm2;
    v2_t joint_in_parent;   /* proximal joint from the parent's CoM, parent frame (fwd, up) */
    v2_t com_in_body;       /* own CoM from the proximal joint, own frame (fwd, up) */
} link_geom_t;

/* A body's angular rate and acceleration and the accelerations of its CoM and
 * proximal joint (world axes): the second pass, over fbd_kin_t, for one (qd, qdd). */
typedef struct {
    real_t w, alpha;
    v2_t a, pa;
} body_motion_t;

static int parent_of(int body) { return (body - 1) % 3 == 0 ? FBD_BODY_BASE : body - 1; }
/* The coordinate that turns `body` relative to its parent. */
static int coord_of(int body) { return body == FBD_BODY_BASE ? FBD_BASE_PITCH : FBD_JOINT0 + body - 1; }
static int foot_of(int leg) { return leg == LEG_LEFT ? FBD_BODY_FOOT_L : FBD_BODY_FOOT_R; }
static int valid_leg(int leg) { return leg == LEG_LEFT || leg == LEG_RIGHT; }

static link_geom_t link_geom(const robot_model_t *m, int body)
{
    link_geom_t g;
    const int link = (body - 1) % 3;
    if (body == FBD_BODY_BASE) {
        g.mass_kg = m->base_mass_kg;
        g.inertia_kgm2 = m->base_inertia_kgm2;
        g.joint_in_parent = v2(R(0.0f), R(0.0f));
        g.com_in_body = v2(R(0.0f), R(0.0f));
    } else if (link == JOINT_HIP) {
        /* Both hips sit on the base CoM (docs/plant.md, "Model and assumptions"). */
        g.mass_kg = m->thigh_mass_kg;
        g.inertia_kgm2 = m->thigh_inertia_kgm2;
        g.joint_in_parent = v2(R(0.0f), R(0.0f));
        g.com_in_body = v2(R(0.0f), R(-0.5f) * m->thigh_len_m);
    } else if (link == JOINT_KNEE) {
        g.mass_kg = m->shank_mass_kg;
        g.inertia_kgm2 = m->shank_inertia_kgm2;
        g.joint_in_parent = v2(R(0.0f), R(-0.5f) * m->thigh_len_m);
        g.com_in_body = v2(R(0.0f), R(-0.5f) * m->shank_len_m);
    } else {
        g.mass_kg = m->foot_mass_kg;
        g.inertia_kgm2 = m->foot_inertia_kgm2;
        g.joint_in_parent = v2(R(0.0f), R(-0.5f) * m->shank_len_m);
        g.com_in_body = v2(R(0.5f) * (m->sole_toe_m - m->sole_heel_m), R(-0.5f) * m->ankle_height_m);
    }
    return g;
}

static v2_t to_world(const fbd_body_kin_t *b, v2_t local)
{
    /* fwd = (cos, -sin), up = (sin, cos) */
    return v2(local.x * b->cos_th + local.z * b->sin_th, -local.x * b->sin_th + local.z * b->cos_th);
}

static v2_t joint_at(const fbd_body_kin_t *b) { return v2(b->p_x, b->p_z); }
static v2_t com_at(const fbd_body_kin_t *b) { return v2(b->c_x, b->c_z); }

/* The forward pass of positions, from the base out to the feet: every
 * sine and cosine of the configuration, once. */
void fbd_kin(const robot_model_t *m, const real_t q[FBD_NDOF], fbd_kin_t *k)
{
    k->model = m;
    k->base_x_m = q[FBD_BASE_X];
    k->base_z_m = q[FBD_BASE_Z];
    for (int i = 0; i < FBD_NBODIES; ++i) {
        fbd_body_kin_t *b = &k->b[i];
        const int j = coord_of(i);
        if (i == FBD_BODY_BASE) {
            b->th = q[j];
            b->c_x = b->c_z = b->p_x = b->p_z = R(0.0f);
            b->r_x = b->r_z = b->s_x = b->s_z = R(0.0f);
            b->sin_th = real_sin(b->th);
            b->cos_th = real_cos(b->th);
            continue;
        }
        /* Parents precede their children in the body order. */
        const fbd_body_kin_t *par = &k->b[parent_of(i)];
        const link_geom_t g = link_geom(m, i);
        const v2_t r = to_world(par, g.joint_in_parent);
        const v2_t p = add(com_at(par), r);
        b->th = par->th + q[j];
        b->sin_th = real_sin(b->th);
        b->cos_th = real_cos(b->th);
        const v2_t s = to_world(b, g.com_in_body);
        const v2_t c = add(p, s);
        b->r_x = r.x;
        b->r_z = r.z;
        b->s_x = s.x;
        b->s_z = s.z;
        b->p_x = p.x;
        b->p_z = p.z;
        b->c_x = c.x;
        b->c_z = c.z;
    }
}

/* The motion pass over the positions. qd or qdd may be NULL for zero,
 * which is how the bias, gravity and Jdot qd terms are obtained. */
static void motion(const fbd_kin_t *k, const real_t *qd, const real_t *qdd, body_motion_t mo[FBD_NBODIES])
{
    for (int i = 0; i < FBD_NBODIES; ++i) {
        body_motion_t *b = &mo[i];
        const int j = coord_of(i);
        const real_t qd_j = qd ? qd[j] : R(0.0f);
        const real_t qdd_j = qdd ? qdd[j] : R(0.0f);
        if (i == FBD_BODY_BASE) {
            b->w = qd_j;
            b->alpha = qdd_j;
            b->a = qdd ? v2(qdd[FBD_BASE_X], qdd[FBD_BASE_Z]) : v2(R(0.0f), R(0.0f));
            b->pa = b->a;
            continue;
        }
        const body_motion_t *par = &mo[parent_of(i)];
        const fbd_body_kin_t *bk = &k->b[i];
        b->pa = carry_acc(par->a, par->w, par->alpha, v2(bk->r_x, bk->r_z));
        b->w = par->w + qd_j;
        b->alpha = par->alpha + qdd_j;
        b->a = carry_acc(b->pa, b->w, b->alpha, v2(bk->s_x, bk->s_z));
    }
}

/* d(point x, point z, body pitch)/dqd for a point fixed on `body`. With
 * `zero_rest` 0 only the base's and the path's columns are written (the mass
 * matrix reads no other). */
static void point_jacobian_cols(const fbd_kin_t *k, int body, v2_t pt, int zero_rest, real_t J[3][FBD_NDOF])
{
    if (zero_rest) {
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < FBD_NDOF; ++c) {
                J[r][c] = R(0.0f);
            }
        }
    }
    J[0][FBD_BASE_X] = R(1.0f);
    J[1][FBD_BASE_X] = J[2][FBD_BASE_X] = R(0.0f);
    J[1][FBD_BASE_Z] = R(1.0f);
    J[0][FBD_BASE_Z] = J[2][FBD_BASE_Z] = R(0.0f);
    for (int b = body;; b = parent_of(b)) {
        const int c = coord_of(b);
        const v2_t r = sub(pt, joint_at(&k->b[b]));
        J[0][c] = r.z;
        J[1][c] = -r.x;
        J[2][c] = R(1.0f);
        if (b == FBD_BODY_BASE) {
            break;
        }
    }
}

static void point_jacobian(const fbd_kin_t *k, int body, v2_t pt, real_t J[3][FBD_NDOF])
{
    point_jacobian_cols(k, body, pt, 1, J);
}

/* The columns where a body's Jacobian can be nonzero, ascending: the
 * base's three coordinates, then the joints from the hip out to the body.
 * Returns how many. */
static int chain_columns(int body, int cols[FBD_NDOF])
{
    int n = 0;
    cols[n++] = FBD_BASE_X;
    cols[n++] = FBD_BASE_Z;
    cols[n++] = FBD_BASE_PITCH;
    if (body != FBD_BODY_BASE) {
        const int hip = body - (body - 1) % 3;
        for (int b = hip; b <= body; ++b) {
            cols[n++] = coord_of(b);
        }
    }
    return n;
}

void fbd_body_poses(const robot_model_t *m, const real_t q[FBD_NDOF], fbd_pose_t out[FBD_NBODIES])
{
    fbd_kin_t k;
    fbd_kin(m, q, &k);
    for (int i = 0; i < FBD_NBODIES; ++i) {
        out[i].x_m = q[FBD_BASE_X] + k.b[i].c_x;
        out[i].z_m = q[FBD_BASE_Z] + k.b[i].c_z;
        out[i].pitch_rad = k.b[i].th;
    }
}

void fbd_kin_foot_pose(const fbd_kin_t *k, int leg, fbd_pose_t *out)
{
    if (!valid_leg(leg)) {
        out->x_m = out->z_m = out->pitch_rad = R(0.0f);
        return;
    }
    const fbd_body_kin_t *f = &k->b[foot_of(leg)];
    out->x_m = k->base_x_m + f->p_x;
    out->z_m = k->base_z_m + f->p_z;
    out->pitch_rad = f->th;
}

void fbd_kin_mass_matrix(const fbd_kin_t *k, real_t H[FBD_NDOF][FBD_NDOF])
{
    real_t J[3][FBD_NDOF];
    for (int r = 0; r < FBD_NDOF; ++r) {
        for (int c = 0; c < FBD_NDOF; ++c) {
            H[r][c] = R(0.0f);
        }
    }
    /* Kinetic energy sum_i 1/2 (m v_i^2 + I w_i^2), (v_i, w_i) = J_i qd, over
     * body i's chain columns only: the terms left out are zeros, so the sums
     * are bit for bit those of the full product. */
    for (int i = 0; i < FBD_NBODIES; ++i) {
        const link_geom_t g = link_geom(k->model, i);
        point_jacobian_cols(k, i, com_at(&k->b[i]), 0, J);
        int cols[FBD_NDOF];
        const int n = chain_columns(i, cols);
        for (int a = 0; a < n; ++a) {
            const int r = cols[a];
            for (int b = a; b < n; ++b) {
                const int c = cols[b];
                H[r][c] += g.mass_kg * (J[0][r] * J[0][c] + J[1][r] * J[1][c]) +
                           g.inertia_kgm2 * J[2][r] * J[2][c];
            }
        }
    }
    /* Only the upper triangle was summed, so H is symmetric to the bit. */
    for (int r = 1; r < FBD_NDOF; ++r) {
        for (int c = 0; c < r; ++c) {
            H[r][c] = H[c][r];
        }
    }
}

void fbd_kin_inverse_dynamics(const fbd_kin_t *k, const real_t qd[FBD_NDOF], const real_t qdd[FBD_NDOF],
                              const fbd_wrench_t *foot_wrench, real_t out[FBD_NDOF])
{
    const robot_model_t *m = k->model;
    body_motion_t mo[FBD_NBODIES];
    motion(k, qd, qdd, mo);
    const v2_t gravity = v2(R(0.0f), -m->gravity_m_s2);

    const body_motion_t *base = &mo[FBD_BODY_BASE];
    const link_geom_t gb = link_geom(m, FBD_BODY_BASE);
    v2_t f_base = scale(gb.mass_kg, sub(base->a, gravity));
    real_t n_base = gb.inertia_kgm2 * base->alpha;

    for (int leg = 0; leg < 2; ++leg) {
        /* f_child, tau_child: what the body in hand exerts on the next one
         * out, at p_child. For the foot the next one out is the ground, at
         * the ankle: the foot exerts -w on it when the ground exerts w. */
        v2_t f_child = v2(R(0.0f), R(0.0f));
        real_t tau_child = R(0.0f);
        v2_t p_child = joint_at(&k->b[foot_of(leg)]);
        if (foot_wrench) {
            f_child = v2(-foot_wrench[leg].fx_n, -foot_wrench[leg].fz_n);
            tau_child = -foot_wrench[leg].my_nm;
        }
        for (int link = JOINT_ANKLE; link >= JOINT_HIP; --link) {
            const int i = 1 + 3 * leg + link;
            const body_motion_t *b = &mo[i];
            const v2_t p = joint_at(&k->b[i]), c = com_at(&k->b[i]);
            const link_geom_t g = link_geom(m, i);
            /* Newton-Euler about the CoM for the parent's f, tau at the joint:
             *   m (a - g) = f - f_child
             *   I alpha   = tau - tau_child + (p - c) x f - (p_child - c) x f_child */
            const v2_t f = add(scale(g.mass_kg, sub(b->a, gravity)), f_child);
            const real_t tau = g.inertia_kgm2 * b->alpha + tau_child - moment(sub(p, c), f) +
                               moment(sub(p_child, c), f_child);
            out[coord_of(i)] = tau;
            f_child = f;
            tau_child = tau;
            p_child = p;
        }
        f_base = add(f_base, f_child);
        n_base += tau_child + moment(sub(p_child, com_at(&k->b[FBD_BODY_BASE])), f_child);
    }
    out[FBD_BASE_X] = f_base.x;
    out[FBD_BASE_Z] = f_base.z;
    out[FBD_BASE_PITCH] = n_base;
}

void fbd_kin_foot_jacobian(const fbd_kin_t *k, int leg, real_t J[3][FBD_NDOF])
{
    if (!valid_leg(leg)) {
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < FBD_NDOF; ++c) {
                J[r][c] = R(0.0f);
            }
        }
        return;
    }
    point_jacobian(k, foot_of(leg), joint_at(&k->b[foot_of(leg)]), J);
}

void fbd_kin_foot_jdot_qd(const fbd_kin_t *k, const real_t qd[FBD_NDOF], int leg, real_t out[3])
{
    out[0] = out[1] = out[2] = R(0.0f);
    if (!valid_leg(leg)) {
        return;
    }
    body_motion_t mo[FBD_NBODIES];
    motion(k, qd, NULL, mo);
    /* The foot pitch is a sum of coordinates, so its row of J is constant. */
    out[0] = mo[foot_of(leg)].pa.x;
    out[1] = mo[foot_of(leg)].pa.z;
}

void fbd_kin_feet_jdot_qd(const fbd_kin_t *k, const real_t qd[FBD_NDOF], real_t out[2][3])
{
    body_motion_t mo[FBD_NBODIES];
    motion(k, qd, NULL, mo);
    for (int leg = 0; leg < 2; ++leg) {
        out[leg][0] = mo[foot_of(leg)].pa.x;
        out[leg][1] = mo[foot_of(leg)].pa.z;
        out[leg][2] = R(0.0f);
    }
}

/* The one-configuration forms: a forward pass each. */
void fbd_foot_pose(const robot_model_t *m, const real_t q[FBD_NDOF], int leg, fbd_pose_t *out)
{
    fbd_kin_t k;
    fbd_kin(m, q, &k);
    fbd_kin_foot_pose(&k, leg, out);
}

void fbd_mass_matrix(const robot_model_t *m, const real_t q[FBD_NDOF], real_t H[FBD_NDOF][FBD_NDOF])
{
    fbd_kin_t k;
    fbd_kin(m, q, &k);
    fbd_kin_mass_matrix(&k, H);
}

void fbd_inverse_dynamics(const robot_model_t *m, const real_t q[FBD_NDOF], const real_t qd[FBD_NDOF],
                          const real_t qdd[FBD_NDOF], const fbd_wrench_t *foot_wrench,
                          real_t out[FBD_NDOF])
{
    fbd_kin_t k;
    fbd_kin(m, q, &k);
    fbd_kin_inverse_dynamics(&k, qd, qdd, foot_wrench, out);
}

void fbd_bias(const robot_model_t *m, const real_t q[FBD_NDOF], const real_t qd[FBD_NDOF],
              real_t b[FBD_NDOF])
{
    fbd_inverse_dynamics(m, q, qd, NULL, NULL, b);
}

void fbd_gravity(const robot_model_t *m, const real_t q[FBD_NDOF], real_t g[FBD_NDOF])
{
    fbd_inverse_dynamics(m, q, NULL, NULL, NULL, g);
}

void fbd_foot_jacobian(const robot_model_t *m, const real_t q[FBD_NDOF], int leg,
                       real_t J[3][FBD_NDOF])
{
    fbd_kin_t k;
    fbd_kin(m, q, &k);
    fbd_kin_foot_jacobian(&k, leg, J);
}

void fbd_foot_jdot_qd(const robot_model_t *m, const real_t q[FBD_NDOF], const real_t qd[FBD_NDOF],
                      int leg, real_t out[3])
{
    fbd_kin_t k;
    fbd_kin(m, q, &k);
    fbd_kin_foot_jdot_qd(&k, qd, leg, out);
}
