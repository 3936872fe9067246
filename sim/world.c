#include "world.h"

#include <math.h>
#include <ode/ode.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "debris.h"
#include "scalar_conv.h"

/* the simulator's numbers are doubles end to end: Debian's libode-dev is built with dDOUBLE */
_Static_assert(sizeof(dReal) == sizeof(double), "the simulator needs ODE built in double precision");

/* ---- small 3-D helpers (row-major 3x3) ----------------------------------- */

typedef struct {
    double R[9];
    double p[3];
} xf_t;

static void w_mat_mul(const double *A, const double *B, double *C)
{
    double T[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            T[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
        }
    }
    memcpy(C, T, sizeof T);
}

static void w_mat_vec(const double *A, const double *v, double *out)
{
    double t[3];
    for (int i = 0; i < 3; i++) {
        t[i] = A[3 * i] * v[0] + A[3 * i + 1] * v[1] + A[3 * i + 2] * v[2];
    }
    memcpy(out, t, sizeof t);
}

static void w_matT_vec(const double *A, const double *v, double *out)
{
    double t[3];
    for (int i = 0; i < 3; i++) {
        t[i] = A[i] * v[0] + A[3 + i] * v[1] + A[6 + i] * v[2];
    }
    memcpy(out, t, sizeof t);
}

static void w_cross(const double *a, const double *b, double *c)
{
    double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    memcpy(c, t, sizeof t);
}

static double w_dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static xf_t xf_mul(const xf_t *A, const xf_t *B)
{
    xf_t C;
    w_mat_mul(A->R, B->R, C.R);
    w_mat_vec(A->R, B->p, C.p);
    for (int i = 0; i < 3; i++) {
        C.p[i] += A->p[i];
    }
    return C;
}

static xf_t xf_identity(void)
{
    xf_t x;
    memset(&x, 0, sizeof x);
    x.R[0] = x.R[4] = x.R[8] = 1;
    return x;
}

/* Rz(θ)·Tz(d)·Tx(a)·Rx(α), the standard DH link. */
static xf_t xf_dh(double a, double alpha, double d, double theta)
{
    double ct = cos(theta), st = sin(theta), ca = cos(alpha), sa = sin(alpha);
    xf_t x = {{ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0, sa, ca}, {a * ct, a * st, d}};
    return x;
}

static xf_t xf_rpy(const double *xyz, const double *rpy)
{
    double cr = cos(rpy[0]), sr = sin(rpy[0]), cp = cos(rpy[1]), sp = sin(rpy[1]);
    double cy = cos(rpy[2]), sy = sin(rpy[2]);
    xf_t x = {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, sy * cp, sy * sp * sr + cy * cr,
               sy * sp * cr - cy * sr, -sp, cp * sr, cp * cr},
              {xyz[0], xyz[1], xyz[2]}};
    return x;
}

static xf_t xf_from_frame(const frame_t *f)
{
    xf_t x;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            x.R[3 * i + j] = r_to_double(f->R.m[i][j]);
        }
        x.p[i] = r_to_double(f->p.x[i]);
    }
    return x;
}

static void R_to_ode(const double *R, dMatrix3 out)
{
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            out[4 * i + j] = R[3 * i + j];
        }
        out[4 * i + 3] = 0;
    }
}

static void R_from_ode(const dReal *in, double *R)
{
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            R[3 * i + j] = in[4 * i + j];
        }
    }
}

/* A rotation whose z axis is the unit vector u (for capsules/cylinders along a segment). */
static void R_z_along(const double *u, double *R)
{
    double t[3] = {1, 0, 0};
    if (fabs(u[0]) > 0.9) {
        t[0] = 0, t[1] = 1;
    }
    double x[3], y[3];
    w_cross(t, u, x);
    double n = sqrt(w_dot(x, x));
    for (int i = 0; i < 3; i++) {
        x[i] /= n;
    }
    w_cross(u, x, y);
    for (int i = 0; i < 3; i++) {
        R[3 * i] = x[i], R[3 * i + 1] = y[i], R[3 * i + 2] = u[i];
    }
}

/* ---- the world ------------------------------------------------------------ */

typedef enum { J_HINGE = 0, J_SLIDER } jtype_t;

typedef struct {
    jtype_t type;
    int parent;     /* body index (chain order), -1 = the world */
    xf_t pre;       /* parent's reference frame -> the joint's frame (z = axis, origin = anchor) */
    double a, alpha, d, theta_off; /* the moving DH link after the joint (hinges; zero for the yaw) */
    double q_create; /* q when the ODE joint was made (its zero) */
    double q_min, q_max, effort_max, damping, coulomb, rotor, brake;
    int api; /* index in the API's joint order */
    dJointID id;
    dJointFeedback fb;
} sjoint_t;

typedef struct {
    dBodyID id;
    double com[3]; /* in the body's reference frame */
    double mass;
    double I[9];   /* about the COM, reference-frame axes */
} sbody_t;

typedef struct {
    sim_touch_t kind;
    int index; /* API joint index (links) or object index */
    int body;  /* chain body index for links, -1 otherwise */
} geom_tag_t;

/* Per-step gain of the residual's low-pass (time constant dt/gain = 20 ms at 1 ms): small enough
 * that contact impulses cannot feed back through the rotor correction, see docs/sim.md. */
#define SIM_RESID_GAIN 0.05

#define MAX_GEOMS (3 * SIM_MAX_BODIES + SIM_MAX_OBJECTS + 2)

struct sim_world {
    chain_model_t model;
    sim_config_t cfg;
    int n_arm, n_pelvis, n; /* joints: chain order = pelvis (x, y, z, yaw) then the arm */
    dWorldID world;
    dSpaceID space;
    dJointGroupID contacts;
    sjoint_t j[SIM_MAX_JOINTS];
    sbody_t b[SIM_MAX_BODIES];
    xf_t tool;
    int n_geoms;
    dGeomID geom[MAX_GEOMS];
    geom_tag_t tag[MAX_GEOMS];
    int have_ground;
    int n_objects;
    dBodyID obj_body[SIM_MAX_OBJECTS];
    dGeomID obj_geom[SIM_MAX_OBJECTS];
    double obj_k[SIM_MAX_OBJECTS], obj_c[SIM_MAX_OBJECTS]; /* contact spring (N/m), damper (N·s/m); k 0: cfg's */
    double t_s;
    long steps;
    /* state, chain order */
    double q[SIM_MAX_JOINTS], qd[SIM_MAX_JOINTS];
    double tau_cmd[SIM_MAX_JOINTS], tau_sat[SIM_MAX_JOINTS];
    double tau_eff[SIM_MAX_JOINTS], tau_meas[SIM_MAX_JOINTS], tau_ext[SIM_MAX_JOINTS];
    double beta[SIM_MAX_JOINTS]; /* the bias the rotor correction assumes: −(gravity force + residual) */
    double tau_fric[SIM_MAX_JOINTS]; /* axial torque of the joint's own rows (friction, brake, stop) last step */
    /* the rotor correction's memory: last step's M, q̇, gravity force, and the low-passed residual */
    int have_prev;
    double M_prev[SIM_MAX_JOINTS * SIM_MAX_JOINTS];
    double qd_prev[SIM_MAX_JOINTS];
    double Q_prev[SIM_MAX_JOINTS];
    double resid[SIM_MAX_JOINTS];
    /* contacts of the last step */
    int n_contacts;
    sim_contact_t contact[SIM_MAX_CONTACTS];
    dJointFeedback cfb[SIM_MAX_CONTACTS];
    int cbody[SIM_MAX_CONTACTS][2]; /* chain body index of a, b (-1 = not the robot) */
};

static int ode_users;
static long ode_messages;

/* ODE's Dantzig LCP reports degenerate contact sets (e.g. "LCP internal error, s <= 0" on a
 * stack of boxes with coplanar contact points) as messages and carries on with a valid step;
 * they are counted (sim_ode_message_count) rather than printed on every occurrence. */
static void ode_message(int num, const char *msg, va_list ap)
{
    (void)num;
    (void)msg;
    (void)ap;
    ode_messages++;
}

long sim_ode_message_count(void) { return ode_messages; }

static void ode_acquire(void)
{
    if (ode_users++ == 0) {
        dInitODE2(0);
        dSetMessageHandler(ode_message);
    }
    dRandSetSeed(0);
}

static void ode_release(void)
{
    if (--ode_users == 0) {
        dCloseODE();
    }
}

static int chain_of_api(const sim_world_t *w, int api) { return api < w->n_arm ? w->n_pelvis + api : api - w->n_arm; }

int sim_world_n_joints(const sim_world_t *w) { return w->n; }

int sim_world_n_objects(const sim_world_t *w) { return w->n_objects; }

double sim_world_time(const sim_world_t *w) { return w->t_s; }

/* Reference frame of body k from ODE: origin = COM − R·com. */
static xf_t body_frame(const sim_world_t *w, int k)
{
    xf_t x;
    if (k < 0) {
        return xf_identity();
    }
    R_from_ode(dBodyGetRotation(w->b[k].id), x.R);
    const dReal *c = dBodyGetPosition(w->b[k].id);
    double rc[3];
    w_mat_vec(x.R, w->b[k].com, rc);
    for (int i = 0; i < 3; i++) {
        x.p[i] = c[i] - rc[i];
    }
    return x;
}

/* The joint's own frame (z = axis, origin = anchor) in the world. */
static xf_t joint_frame(const sim_world_t *w, int k)
{
    xf_t pf = body_frame(w, w->j[k].parent);
    return xf_mul(&pf, &w->j[k].pre);
}

static xf_t joint_motion(const sjoint_t *jt, double q)
{
    if (jt->type == J_SLIDER) {
        xf_t x = xf_identity();
        x.p[2] = q;
        return x;
    }
    return xf_dh(jt->a, jt->alpha, jt->d, q + jt->theta_off);
}

static void place_bodies(sim_world_t *w, const xf_t *frames)
{
    for (int k = 0; k < w->n; k++) {
        double c[3];
        dMatrix3 R = {0};
        w_mat_vec(frames[k].R, w->b[k].com, c);
        dBodySetPosition(w->b[k].id, frames[k].p[0] + c[0], frames[k].p[1] + c[1], frames[k].p[2] + c[2]);
        R_to_ode(frames[k].R, R);
        dBodySetRotation(w->b[k].id, R);
        dBodySetLinearVel(w->b[k].id, 0, 0, 0);
        dBodySetAngularVel(w->b[k].id, 0, 0, 0);
        dBodySetForce(w->b[k].id, 0, 0, 0);
        dBodySetTorque(w->b[k].id, 0, 0, 0);
    }
}

static double wrap_pi(double a)
{
    while (a > M_PI) {
        a -= 2 * M_PI;
    }
    while (a <= -M_PI) {
        a += 2 * M_PI;
    }
    return a;
}

/* Joint positions and velocities from the bodies (unwrapped against the last q). */
static void read_state(sim_world_t *w)
{
    for (int k = 0; k < w->n; k++) {
        const sjoint_t *jt = &w->j[k];
        xf_t jf = joint_frame(w, k);
        xf_t cf = body_frame(w, k);
        double axis[3] = {jf.R[2], jf.R[5], jf.R[8]};
        if (jt->type == J_HINGE) {
            /* R_rel = jfᵀ·cf = Rz(θ)·Rx(α): its first column is (cos θ, sin θ, 0) */
            double c0[3] = {cf.R[0], cf.R[3], cf.R[6]}, r[3];
            w_matT_vec(jf.R, c0, r);
            double qraw = atan2(r[1], r[0]) - jt->theta_off;
            w->q[k] += wrap_pi(qraw - w->q[k]);
            const dReal *wc = dBodyGetAngularVel(w->b[k].id);
            double om[3] = {wc[0], wc[1], wc[2]};
            if (jt->parent >= 0) {
                const dReal *wp = dBodyGetAngularVel(w->b[jt->parent].id);
                om[0] -= wp[0], om[1] -= wp[1], om[2] -= wp[2];
            }
            w->qd[k] = w_dot(axis, om);
        } else {
            double dp[3] = {cf.p[0] - jf.p[0], cf.p[1] - jf.p[1], cf.p[2] - jf.p[2]};
            w->q[k] = w_dot(axis, dp);
            dVector3 vc, vp = {0, 0, 0, 0};
            dBodyGetPointVel(w->b[k].id, cf.p[0], cf.p[1], cf.p[2], vc);
            if (jt->parent >= 0) {
                dBodyGetPointVel(w->b[jt->parent].id, cf.p[0], cf.p[1], cf.p[2], vp);
            }
            double dv[3] = {vc[0] - vp[0], vc[1] - vp[1], vc[2] - vp[2]};
            w->qd[k] = w_dot(axis, dv);
        }
    }
}

/* Motion of body k's COM per unit q̇ of joint j (k in j's subtree): linear v, angular om. */
static void motion_column(const sim_world_t *w, const xf_t *jf, int j, int k, double *v, double *om)
{
    double axis[3] = {jf[j].R[2], jf[j].R[5], jf[j].R[8]};
    if (w->j[j].type == J_SLIDER) {
        memcpy(v, axis, sizeof axis);
        om[0] = om[1] = om[2] = 0;
        return;
    }
    const dReal *c = dBodyGetPosition(w->b[k].id);
    double r[3] = {c[0] - jf[j].p[0], c[1] - jf[j].p[1], c[2] - jf[j].p[2]};
    w_cross(axis, r, v);
    memcpy(om, axis, sizeof axis);
}

/* Serial chain: body k hangs below joints 0..k; M = Σ_k m_k v_jkᵀv_ik + ω_jkᵀ I_k ω_ik. */
static void mass_matrix(const sim_world_t *w, double *M)
{
    xf_t jf[SIM_MAX_JOINTS];
    double Iw[SIM_MAX_BODIES][9];
    for (int j = 0; j < w->n; j++) {
        jf[j] = joint_frame(w, j);
        double R[9], T[9], Rt[9];
        R_from_ode(dBodyGetRotation(w->b[j].id), R);
        w_mat_mul(R, w->b[j].I, T);
        for (int a = 0; a < 3; a++) {
            for (int c = 0; c < 3; c++) {
                Rt[3 * a + c] = R[3 * c + a];
            }
        }
        w_mat_mul(T, Rt, Iw[j]);
    }
    memset(M, 0, sizeof(double) * (size_t)(w->n * w->n));
    for (int k = 0; k < w->n; k++) {
        double v[SIM_MAX_JOINTS][3], om[SIM_MAX_JOINTS][3];
        for (int j = 0; j <= k; j++) {
            motion_column(w, jf, j, k, v[j], om[j]);
        }
        for (int i = 0; i <= k; i++) {
            double Io[3];
            w_mat_vec(Iw[k], om[i], Io);
            for (int j = 0; j <= i; j++) {
                double e = w->b[k].mass * w_dot(v[i], v[j]) + w_dot(om[j], Io);
                M[i * w->n + j] += e;
                if (i != j) {
                    M[j * w->n + i] += e;
                }
            }
        }
    }
}

/* Generalised gravity force Q_j = Σ_k v_jk·m_k g (chain order). */
static void gravity_force(const sim_world_t *w, double *Q)
{
    xf_t jf[SIM_MAX_JOINTS];
    dVector3 g;
    dWorldGetGravity(w->world, g);
    for (int j = 0; j < w->n; j++) {
        jf[j] = joint_frame(w, j);
        Q[j] = 0;
    }
    for (int k = 0; k < w->n; k++) {
        double mg[3] = {w->b[k].mass * g[0], w->b[k].mass * g[1], w->b[k].mass * g[2]};
        for (int j = 0; j <= k; j++) {
            double v[3], om[3];
            motion_column(w, jf, j, k, v, om);
            Q[j] += w_dot(v, mg);
        }
    }
}

/* Solves A x = b (A symmetric positive definite, n x n) by Cholesky; A is overwritten. */
static int spd_solve(double *A, int n, double *x)
{
    for (int j = 0; j < n; j++) {
        double s = A[j * n + j];
        for (int k = 0; k < j; k++) {
            s -= A[j * n + k] * A[j * n + k];
        }
        if (!(s > 0)) {
            return -1;
        }
        A[j * n + j] = sqrt(s);
        for (int i = j + 1; i < n; i++) {
            double t = A[i * n + j];
            for (int k = 0; k < j; k++) {
                t -= A[i * n + k] * A[j * n + k];
            }
            A[i * n + j] = t / A[j * n + j];
        }
    }
    for (int i = 0; i < n; i++) {
        double t = x[i];
        for (int k = 0; k < i; k++) {
            t -= A[i * n + k] * x[k];
        }
        x[i] = t / A[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double t = x[i];
        for (int k = i + 1; k < n; k++) {
            t -= A[k * n + i] * x[k];
        }
        x[i] = t / A[i * n + i];
    }
    return 0;
}

static void apply_motor_params(sim_world_t *w, int k)
{
    sjoint_t *jt = &w->j[k];
    double fmax = jt->brake > 0 ? jt->brake : jt->coulomb;
    if (jt->type == J_HINGE) {
        dJointSetHingeParam(jt->id, dParamVel, 0);
        dJointSetHingeParam(jt->id, dParamFMax, fmax);
    } else {
        dJointSetSliderParam(jt->id, dParamVel, 0);
        dJointSetSliderParam(jt->id, dParamFMax, fmax);
    }
}

static int add_geom(sim_world_t *w, dGeomID g, sim_touch_t kind, int index, int body)
{
    if (w->n_geoms >= MAX_GEOMS) {
        dGeomDestroy(g);
        return -1;
    }
    w->tag[w->n_geoms].kind = kind;
    w->tag[w->n_geoms].index = index;
    w->tag[w->n_geoms].body = body;
    dGeomSetData(g, &w->tag[w->n_geoms]);
    w->geom[w->n_geoms++] = g;
    return 0;
}

/* A capsule of radius r from a to b (world, at the current pose) fixed to body k. */
static void add_capsule(sim_world_t *w, int k, int api, const double *a, const double *b, double r)
{
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double len = sqrt(w_dot(u, u));
    if (len < 1e-3 || r <= 0) {
        return;
    }
    for (int i = 0; i < 3; i++) {
        u[i] /= len;
    }
    double R[9];
    dMatrix3 Ro = {0};
    R_z_along(u, R);
    R_to_ode(R, Ro);
    dGeomID g = dCreateCapsule(w->space, r, len);
    dGeomSetBody(g, w->b[k].id);
    dGeomSetOffsetWorldPosition(g, 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2]));
    dGeomSetOffsetWorldRotation(g, Ro);
    (void)add_geom(w, g, SIM_TOUCH_LINK, api, k);
}

static void set_body_mass(sim_world_t *w, int k, double mass, const double *I6)
{
    dMass dm;
    /* about the COM in the body frame (= the reference frame's axes): Ixx Iyy Izz Ixy Ixz Iyz */
    dMassSetParameters(&dm, mass, 0, 0, 0, I6[0], I6[1], I6[2], I6[3], I6[4], I6[5]);
    dBodySetMass(w->b[k].id, &dm);
    w->b[k].mass = mass;
    double I[9] = {I6[0], I6[3], I6[4], I6[3], I6[1], I6[5], I6[4], I6[5], I6[2]};
    memcpy(w->b[k].I, I, sizeof I);
}

static void build_pelvis(sim_world_t *w)
{
    const sim_pelvis_config_t *p = &w->cfg.pelvis;
    static const double axes[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    double small[6] = {1e-3, 1e-3, 1e-3, 0, 0, 0};
    for (int k = 0; k < SIM_PELVIS_DOF; k++) {
        sjoint_t *jt = &w->j[k];
        jt->parent = k - 1;
        jt->pre = xf_identity();
        if (k < SIM_PELVIS_YAW) {
            jt->type = J_SLIDER;
            R_z_along(axes[k], jt->pre.R);
        } else {
            jt->type = J_HINGE;
        }
        jt->q_min = p->q_min[k];
        jt->q_max = p->q_max[k];
        jt->effort_max = p->effort_max[k];
        jt->damping = p->damping[k];
        jt->rotor = p->rotor[k];
        jt->api = w->n_arm + k;
        memset(w->b[k].com, 0, sizeof w->b[k].com);
    }
    /* the slider frames are rotated so their z is the axis; the bodies keep the world's axes */
    set_body_mass(w, 0, p->carriage_mass_kg, small);
    set_body_mass(w, 1, p->carriage_mass_kg, small);
    double sx = p->pelvis_box_m[0], sy = p->pelvis_box_m[1], sz = p->pelvis_box_m[2], m = p->pelvis_mass_kg;
    double Ip[6] = {m * (sy * sy + sz * sz) / 12, m * (sx * sx + sz * sz) / 12, m * (sx * sx + sy * sy) / 12, 0, 0, 0};
    set_body_mass(w, 2, m, Ip);
    double It[6] = {p->torso_inertia_kgm2[0], p->torso_inertia_kgm2[1], p->torso_inertia_kgm2[2], 0, 0, 0};
    set_body_mass(w, 3, p->torso_mass_kg, It);
    memcpy(w->b[3].com, p->torso_com_m, sizeof w->b[3].com);
}

/* FK with the slider convention: a slider's child keeps its parent's orientation. */
static void fk_bodies(const sim_world_t *w, const double *q, xf_t *frames)
{
    for (int k = 0; k < w->n; k++) {
        const sjoint_t *jt = &w->j[k];
        xf_t pf = jt->parent < 0 ? xf_identity() : frames[jt->parent];
        xf_t jf = xf_mul(&pf, &jt->pre);
        xf_t m = joint_motion(jt, q[k]);
        frames[k] = xf_mul(&jf, &m);
        if (jt->type == J_SLIDER) {
            memcpy(frames[k].R, pf.R, sizeof pf.R);
        }
    }
}

static void add_link_geoms(sim_world_t *w, const xf_t *frames)
{
    for (int i = 0; i < w->n_arm; i++) {
        int k = w->n_pelvis + i;
        const sjoint_t *jt = &w->j[k];
        xf_t pf = jt->parent < 0 ? xf_identity() : frames[jt->parent];
        xf_t jf = xf_mul(&pf, &jt->pre);
        double r = w->cfg.link_radius_m[i];
        double o0[3] = {jf.p[0], jf.p[1], jf.p[2]};
        double mid[3] = {jf.p[0] + jt->d * jf.R[2], jf.p[1] + jt->d * jf.R[5], jf.p[2] + jt->d * jf.R[8]};
        add_capsule(w, k, i, o0, mid, r);
        add_capsule(w, k, i, mid, frames[k].p, r);
        if (i == w->n_arm - 1) {
            xf_t tf = xf_mul(&frames[k], &w->tool);
            add_capsule(w, k, i, frames[k].p, tf.p, r);
            if (w->cfg.tool_radius_m > 0) {
                dGeomID g = dCreateSphere(w->space, w->cfg.tool_radius_m);
                dGeomSetBody(g, w->b[k].id);
                dGeomSetOffsetWorldPosition(g, tf.p[0], tf.p[1], tf.p[2]);
                (void)add_geom(w, g, SIM_TOUCH_LINK, i, k);
            }
        }
    }
    if (w->n_pelvis) {
        const sim_pelvis_config_t *p = &w->cfg.pelvis;
        dGeomID g = dCreateBox(w->space, p->pelvis_box_m[0], p->pelvis_box_m[1], p->pelvis_box_m[2]);
        dGeomSetBody(g, w->b[2].id);
        (void)add_geom(w, g, SIM_TOUCH_LINK, w->n_arm + SIM_PELVIS_Z, 2);
        g = dCreateBox(w->space, p->torso_box_m[0], p->torso_box_m[1], p->torso_box_m[2]);
        dGeomSetBody(g, w->b[3].id);
        double c[3];
        w_mat_vec(frames[3].R, p->torso_box_center_m, c);
        dGeomSetOffsetWorldPosition(g, frames[3].p[0] + c[0], frames[3].p[1] + c[1], frames[3].p[2] + c[2]);
        (void)add_geom(w, g, SIM_TOUCH_LINK, w->n_arm + SIM_PELVIS_YAW, 3);
    }
}

static void fail(char *err, size_t len, const char *msg)
{
    if (err && len) {
        snprintf(err, len, "%s", msg);
    }
}

sim_world_t *sim_world_create(const chain_model_t *m, const sim_config_t *cfg, char *err, size_t errlen)
{
    if (m->n_joints < 1 || m->n_joints > CHAIN_MAX_JOINTS || cfg->n_joints != m->n_joints) {
        fail(err, errlen, "sim_world_create: the sim config was loaded for another joint count");
        return NULL;
    }
    if (!(cfg->dt_s > 0 && cfg->dt_s <= 1e-3)) {
        fail(err, errlen, "sim_world_create: dt_s must be in (0, 1 ms]");
        return NULL;
    }
    sim_world_t *w = calloc(1, sizeof *w);
    if (!w) {
        fail(err, errlen, "sim_world_create: out of memory");
        return NULL;
    }
    w->model = *m;
    w->cfg = *cfg;
    w->n_arm = m->n_joints;
    w->n_pelvis = cfg->pelvis.enabled ? SIM_PELVIS_DOF : 0;
    w->n = w->n_arm + w->n_pelvis;
    ode_acquire();
    w->world = dWorldCreate();
    w->space = dSimpleSpaceCreate(0); /* insertion-ordered: deterministic pair order */
    w->contacts = dJointGroupCreate(0);
    dWorldSetGravity(w->world, r_to_double(m->gravity_m_s2.x[0]), r_to_double(m->gravity_m_s2.x[1]),
                     r_to_double(m->gravity_m_s2.x[2]));
    dWorldSetERP(w->world, cfg->world_erp);
    dWorldSetCFM(w->world, cfg->world_cfm);
    dWorldSetContactSurfaceLayer(w->world, SIM_CONTACT_SURFACE_LAYER_M);
    for (int k = 0; k < w->n; k++) {
        w->b[k].id = dBodyCreate(w->world);
    }
    if (w->n_pelvis) {
        build_pelvis(w);
    }
    xf_t base = xf_from_frame(&m->base);
    for (int i = 0; i < w->n_arm; i++) {
        int k = w->n_pelvis + i;
        const chain_joint_t *cj = &m->joint[i];
        sjoint_t *jt = &w->j[k];
        jt->type = J_HINGE;
        jt->parent = k - 1;
        jt->pre = xf_identity();
        if (i == 0) {
            xf_t mount = xf_identity();
            if (w->n_pelvis) {
                memcpy(mount.p, cfg->pelvis.arm_mount_m, sizeof mount.p);
            }
            jt->pre = xf_mul(&mount, &base);
        }
        jt->a = r_to_double(cj->a_m);
        jt->alpha = r_to_double(cj->alpha_rad);
        jt->d = r_to_double(cj->d_m);
        jt->theta_off = r_to_double(cj->theta_offset_rad);
        jt->q_min = r_to_double(cj->q_min_rad);
        jt->q_max = r_to_double(cj->q_max_rad);
        /* the Pucks saturate the arm's torques (sim/pucks.c); the world applies what it is given */
        jt->effort_max = INFINITY;
        jt->damping = cfg->damping_nms_rad[i];
        jt->coulomb = cfg->coulomb_nm[i];
        jt->rotor = r_to_double(cj->rotor_inertia_kgm2);
        jt->api = i;
        double I6[6];
        for (int c = 0; c < 6; c++) {
            I6[c] = r_to_double(cj->inertia_kgm2[c]);
        }
        for (int c = 0; c < 3; c++) {
            w->b[k].com[c] = r_to_double(cj->com_m.x[c]);
        }
        double mass = r_to_double(cj->mass_kg);
        if (mass <= 0) {
            /* ODE needs mass; a link the model calls massless gets a negligible one */
            mass = 1e-6;
            I6[0] = I6[1] = I6[2] = 1e-9;
            I6[3] = I6[4] = I6[5] = 0;
        }
        set_body_mass(w, k, mass, I6);
    }
    {
        xf_t t = xf_from_frame(&m->tool);
        w->tool = t;
    }
    /* Make the ODE joints at the middle of every range, so each stop lies within ±π of the zero. */
    double qc[SIM_MAX_JOINTS];
    for (int k = 0; k < w->n; k++) {
        sjoint_t *jt = &w->j[k];
        double span = jt->q_max - jt->q_min;
        qc[k] = (jt->type == J_HINGE && span > 2 * M_PI - 0.2) ? 0.0 : 0.5 * (jt->q_min + jt->q_max);
        jt->q_create = qc[k];
    }
    xf_t frames[SIM_MAX_BODIES];
    fk_bodies(w, qc, frames);
    place_bodies(w, frames);
    for (int k = 0; k < w->n; k++) {
        sjoint_t *jt = &w->j[k];
        xf_t pf = jt->parent < 0 ? xf_identity() : frames[jt->parent];
        xf_t jf = xf_mul(&pf, &jt->pre);
        dBodyID parent = jt->parent < 0 ? 0 : w->b[jt->parent].id;
        double span = jt->q_max - jt->q_min;
        int stops = !(jt->type == J_HINGE && span > 2 * M_PI - 0.2);
        if (jt->type == J_HINGE) {
            jt->id = dJointCreateHinge(w->world, 0);
            dJointAttach(jt->id, w->b[k].id, parent); /* child first: ODE's angle is then +q */
            dJointSetHingeAnchor(jt->id, jf.p[0], jf.p[1], jf.p[2]);
            dJointSetHingeAxis(jt->id, jf.R[2], jf.R[5], jf.R[8]);
            if (stops) {
                dJointSetHingeParam(jt->id, dParamLoStop, jt->q_min - qc[k]);
                dJointSetHingeParam(jt->id, dParamHiStop, jt->q_max - qc[k]);
                dJointSetHingeParam(jt->id, dParamBounce, 0);
            }
        } else {
            jt->id = dJointCreateSlider(w->world, 0);
            dJointAttach(jt->id, w->b[k].id, parent);
            dJointSetSliderAxis(jt->id, jf.R[2], jf.R[5], jf.R[8]);
            dJointSetSliderParam(jt->id, dParamLoStop, jt->q_min - qc[k]);
            dJointSetSliderParam(jt->id, dParamHiStop, jt->q_max - qc[k]);
            dJointSetSliderParam(jt->id, dParamBounce, 0);
        }
        dJointSetFeedback(jt->id, &jt->fb);
        apply_motor_params(w, k);
        w->q[k] = qc[k];
    }
    add_link_geoms(w, frames);
    double home[SIM_MAX_JOINTS];
    for (int i = 0; i < w->n_arm; i++) {
        home[i] = r_to_double(m->joint[i].home_rad);
    }
    for (int k = 0; k < w->n_pelvis; k++) {
        home[w->n_arm + k] = cfg->pelvis.home[k];
    }
    if (sim_world_set_q(w, home) != 0) {
        fail(err, errlen, "sim_world_create: home is outside the joint limits");
        sim_world_destroy(w);
        return NULL;
    }
    return w;
}

void sim_world_destroy(sim_world_t *w)
{
    if (!w) {
        return;
    }
    dJointGroupDestroy(w->contacts);
    dSpaceDestroy(w->space); /* destroys the geoms in it */
    dWorldDestroy(w->world);
    free(w);
    ode_release();
}

int sim_world_set_q(sim_world_t *w, const double *q)
{
    double qc[SIM_MAX_JOINTS];
    for (int a = 0; a < w->n; a++) {
        int k = chain_of_api(w, a);
        if (!(q[a] >= w->j[k].q_min - 1e-9 && q[a] <= w->j[k].q_max + 1e-9)) {
            return -1;
        }
        qc[k] = q[a];
    }
    xf_t frames[SIM_MAX_BODIES];
    fk_bodies(w, qc, frames);
    place_bodies(w, frames);
    for (int k = 0; k < w->n; k++) {
        w->q[k] = qc[k];
        w->qd[k] = 0;
        w->tau_meas[k] = 0;
        w->tau_ext[k] = 0;
        w->tau_fric[k] = 0;
        w->resid[k] = 0;
    }
    read_state(w);
    w->have_prev = 0;
    return 0;
}

void sim_world_set_torque(sim_world_t *w, const double *tau)
{
    for (int a = 0; a < w->n; a++) {
        int k = chain_of_api(w, a);
        double lim = w->j[k].effort_max;
        double t = isfinite(tau[a]) ? tau[a] : 0.0; /* a NaN command is no command */
        w->tau_cmd[k] = t;
        w->tau_sat[k] = t > lim ? lim : (t < -lim ? -lim : t);
    }
}

void sim_world_set_brake(sim_world_t *w, int j, double fmax)
{
    if (j < 0 || j >= w->n) {
        return;
    }
    int k = chain_of_api(w, j);
    double b = fmax > 0 ? fmax : 0;
    if (b != w->j[k].brake) {
        /* the residual learnt the brake's torque; start it afresh rather than let it decay */
        memset(w->resid, 0, sizeof w->resid);
        w->have_prev = 0;
    }
    w->j[k].brake = b;
    apply_motor_params(w, k);
}

/* ---- collisions ------------------------------------------------------------ */

static void near_callback(void *data, dGeomID o1, dGeomID o2)
{
    sim_world_t *w = data;
    dBodyID b1 = dGeomGetBody(o1), b2 = dGeomGetBody(o2);
    if ((!b1 || !dBodyIsEnabled(b1)) && (!b2 || !dBodyIsEnabled(b2))) {
        return; /* static or asleep on both sides */
    }
    if (b1 && b2 && dAreConnectedExcluding(b1, b2, dJointTypeContact)) {
        return;
    }
    const geom_tag_t *t1 = dGeomGetData(o1), *t2 = dGeomGetData(o2);
    if (t1->body >= 0 && t2->body >= 0 && abs(t1->body - t2->body) < 3) {
        return; /* neighbouring links overlap at their joints by construction */
    }
    if (!b1) { /* keep a (o1) a body so its force is the contact joint's f1 */
        dGeomID og = o1;
        o1 = o2;
        o2 = og;
        const geom_tag_t *tt = t1;
        t1 = t2;
        t2 = tt;
        dBodyID bb = b1;
        b1 = b2;
        b2 = bb;
    }
    dContact c[16];
    int maxc = w->cfg.contact_max_per_pair < 16 ? w->cfg.contact_max_per_pair : 16;
    int nc = dCollide(o1, o2, maxc, &c[0].geom, sizeof(dContact));
    /* an object with a contact compliance makes every contact on it that spring-damper (the softer
     * object's when both have one): ODE's soft constraint is exactly an implicit spring-damper with
     * ERP = h·k/(h·k + c), CFM = 1/(h·k + c) (ODE manual, "Joint error and ERP"/"Soft constraint
     * and CFM"), so the contact force no longer depends on the step (docs/sim.md, "Contacts") */
    double erp = w->cfg.contact_erp, cfm = w->cfg.contact_cfm, k = 0, cd = 0;
    const geom_tag_t *tt[2] = {t1, t2};
    for (int s = 0; s < 2; s++) {
        if (tt[s]->kind == SIM_TOUCH_OBJECT && w->obj_k[tt[s]->index] > 0 && (k == 0 || w->obj_k[tt[s]->index] < k)) {
            k = w->obj_k[tt[s]->index];
            cd = w->obj_c[tt[s]->index];
        }
    }
    if (k > 0) {
        double hk = w->cfg.dt_s * k;
        erp = hk / (hk + cd);
        cfm = 1.0 / (hk + cd);
    }
    for (int i = 0; i < nc && w->n_contacts < SIM_MAX_CONTACTS; i++) {
        const double depth_m = c[i].geom.depth;
        if (k > 0) {
            /* ODE corrects only the depth beyond the surface layer: inside it the contact has no spring,
             * only the damper h·k + c (λ = −v/CFM), which depends on the step and carries a link's approach
             * as an impact; a compliant object is its spring from the first overlap */
            c[i].geom.depth += SIM_CONTACT_SURFACE_LAYER_M;
        }
        c[i].surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
        c[i].surface.mu = w->cfg.contact_mu;
        c[i].surface.soft_erp = erp;
        c[i].surface.soft_cfm = cfm;
        c[i].surface.bounce = 0;
        dJointID cj = dJointCreateContact(w->world, w->contacts, &c[i]);
        dJointAttach(cj, b1, b2);
        int n = w->n_contacts++;
        memset(&w->cfb[n], 0, sizeof w->cfb[n]);
        dJointSetFeedback(cj, &w->cfb[n]);
        sim_contact_t *sc = &w->contact[n];
        for (int a = 0; a < 3; a++) {
            sc->pos_m[a] = c[i].geom.pos[a];
            sc->normal[a] = c[i].geom.normal[a];
            sc->force_n[a] = 0;
        }
        sc->depth_m = depth_m;
        sc->a_kind = t1->kind;
        sc->a_index = t1->index;
        sc->b_kind = t2->kind;
        sc->b_index = t2->index;
        w->cbody[n][0] = t1->body;
        w->cbody[n][1] = t2->body;
    }
}

/* τ_ext += J_kᵀ F at p for body k (chain order). */
static void add_ext(sim_world_t *w, const xf_t *jf, int k, const double *p, const double *F)
{
    for (int j = 0; j <= k; j++) {
        double axis[3] = {jf[j].R[2], jf[j].R[5], jf[j].R[8]};
        if (w->j[j].type == J_SLIDER) {
            w->tau_ext[j] += w_dot(axis, F);
        } else {
            double r[3] = {p[0] - jf[j].p[0], p[1] - jf[j].p[1], p[2] - jf[j].p[2]}, m[3];
            w_cross(r, F, m);
            w->tau_ext[j] += w_dot(axis, m);
        }
    }
}

static int one_step(sim_world_t *w)
{
    const int n = w->n;
    const double h = w->cfg.dt_s;
    double M[SIM_MAX_JOINTS * SIM_MAX_JOINTS], A[SIM_MAX_JOINTS * SIM_MAX_JOINTS];
    double tau_total[SIM_MAX_JOINTS], x[SIM_MAX_JOINTS];
    int any_rotor = 0;
    mass_matrix(w, M);
    /* β = −(gravity + everything else): gravity from the model now, the rest (contacts, stops,
     * friction, Coriolis) measured from past steps' accelerations and low-passed (docs/sim.md) */
    double Q[SIM_MAX_JOINTS];
    gravity_force(w, Q);
    if (w->have_prev) {
        for (int i = 0; i < n; i++) {
            double s = 0;
            for (int k = 0; k < n; k++) {
                s += w->M_prev[i * n + k] * (w->qd[k] - w->qd_prev[k]) / h;
            }
            double r = s - w->tau_eff[i] - w->Q_prev[i];
            w->resid[i] += SIM_RESID_GAIN * (r - w->resid[i]);
        }
    }
    for (int k = 0; k < n; k++) {
        w->beta[k] = -Q[k] - w->resid[k];
    }
    for (int k = 0; k < n; k++) {
        tau_total[k] = w->tau_sat[k] - w->j[k].damping * w->qd[k];
        any_rotor |= w->j[k].rotor > 0;
    }
    if (any_rotor) {
        /* armature: (M + D) q̈ = τ − β, realised by applying τ − D·q̈ to the rigid bodies */
        memcpy(A, M, sizeof(double) * (size_t)(n * n));
        for (int k = 0; k < n; k++) {
            A[k * n + k] += w->j[k].rotor;
            x[k] = tau_total[k] - w->beta[k];
        }
        if (spd_solve(A, n, x) != 0) {
            return -1;
        }
        for (int k = 0; k < n; k++) {
            w->tau_eff[k] = tau_total[k] - w->j[k].rotor * x[k];
        }
    } else {
        memcpy(w->tau_eff, tau_total, sizeof(double) * (size_t)n);
    }
    memcpy(w->M_prev, M, sizeof(double) * (size_t)(n * n));
    memcpy(w->qd_prev, w->qd, sizeof(double) * (size_t)n);
    memcpy(w->Q_prev, Q, sizeof(double) * (size_t)n);
    w->have_prev = 1;
    xf_t jf[SIM_MAX_JOINTS];
    double com0[SIM_MAX_BODIES][3];
    for (int k = 0; k < n; k++) {
        jf[k] = joint_frame(w, k);
        const dReal *c0 = dBodyGetPosition(w->b[k].id);
        com0[k][0] = c0[0], com0[k][1] = c0[1], com0[k][2] = c0[2];
        const sjoint_t *jt = &w->j[k];
        double axis[3] = {jf[k].R[2], jf[k].R[5], jf[k].R[8]};
        double t = w->tau_eff[k];
        if (jt->type == J_HINGE) {
            dBodyAddTorque(w->b[k].id, t * axis[0], t * axis[1], t * axis[2]);
            if (jt->parent >= 0) {
                dBodyAddTorque(w->b[jt->parent].id, -t * axis[0], -t * axis[1], -t * axis[2]);
            }
        } else {
            dBodyAddForce(w->b[k].id, t * axis[0], t * axis[1], t * axis[2]);
            if (jt->parent >= 0) {
                dBodyAddForce(w->b[jt->parent].id, -t * axis[0], -t * axis[1], -t * axis[2]);
            }
        }
    }
    dJointGroupEmpty(w->contacts);
    w->n_contacts = 0;
    dSpaceCollide(w->space, w, near_callback);
    if (!dWorldStep(w->world, h)) {
        return -1;
    }
    w->t_s += h;
    w->steps++;
    read_state(w);
    for (int k = 0; k < n; k++) {
        const sjoint_t *jt = &w->j[k];
        double axis[3] = {jf[k].R[2], jf[k].R[5], jf[k].R[8]};
        /* the child is body 1 of its joint: f1/t1 act on it at its COM */
        double f[3] = {jt->fb.f1[0], jt->fb.f1[1], jt->fb.f1[2]};
        if (jt->type == J_HINGE) {
            const double *c = com0[k];
            double r[3] = {c[0] - jf[k].p[0], c[1] - jf[k].p[1], c[2] - jf[k].p[2]}, mom[3];
            w_cross(r, f, mom);
            double t[3] = {jt->fb.t1[0] + mom[0], jt->fb.t1[1] + mom[1], jt->fb.t1[2] + mom[2]};
            w->tau_fric[k] = w_dot(axis, t);
            w->tau_meas[k] = w->tau_eff[k] + w->tau_fric[k];
        } else {
            w->tau_fric[k] = w_dot(axis, f);
            w->tau_meas[k] = w->tau_eff[k] + w->tau_fric[k];
        }
        w->tau_ext[k] = 0;
        if (!isfinite(w->q[k]) || !isfinite(w->qd[k])) {
            return -1;
        }
    }
    /* contact forces, through the Jacobian of the configuration they were computed at */
    for (int c = 0; c < w->n_contacts; c++) {
        sim_contact_t *sc = &w->contact[c];
        double F[3] = {w->cfb[c].f1[0], w->cfb[c].f1[1], w->cfb[c].f1[2]};
        memcpy(sc->force_n, F, sizeof F);
        if (w->cbody[c][0] >= 0) {
            add_ext(w, jf, w->cbody[c][0], sc->pos_m, F);
        }
        if (w->cbody[c][1] >= 0) {
            double mF[3] = {-F[0], -F[1], -F[2]};
            add_ext(w, jf, w->cbody[c][1], sc->pos_m, mF);
        }
    }
    return 0;
}

int sim_world_step(sim_world_t *w, double period_s)
{
    double ns = period_s / w->cfg.dt_s;
    long n = lround(ns);
    if (n < 1 || fabs(ns - (double)n) > 1e-6) {
        return -1;
    }
    for (long i = 0; i < n; i++) {
        if (one_step(w) != 0) {
            return -1;
        }
    }
    return 0;
}

/* ---- reading ---------------------------------------------------------------- */

void sim_world_get_state(const sim_world_t *w, double *q, double *qd)
{
    for (int a = 0; a < w->n; a++) {
        int k = chain_of_api(w, a);
        if (q) {
            q[a] = w->q[k];
        }
        if (qd) {
            qd[a] = w->qd[k];
        }
    }
}

void sim_world_tau_measured(const sim_world_t *w, double *tau)
{
    for (int a = 0; a < w->n; a++) {
        tau[a] = w->tau_meas[chain_of_api(w, a)];
    }
}

int sim_world_contacts(const sim_world_t *w, const sim_contact_t **out)
{
    *out = w->contact;
    return w->n_contacts;
}

void sim_world_tau_ext(const sim_world_t *w, double *tau)
{
    for (int a = 0; a < w->n; a++) {
        tau[a] = w->tau_ext[chain_of_api(w, a)];
    }
}

void sim_world_mass_matrix(const sim_world_t *w, int rotor, double *M)
{
    double Mc[SIM_MAX_JOINTS * SIM_MAX_JOINTS];
    mass_matrix(w, Mc);
    for (int a = 0; a < w->n; a++) {
        for (int b = 0; b < w->n; b++) {
            int ka = chain_of_api(w, a), kb = chain_of_api(w, b);
            M[a * w->n + b] = Mc[ka * w->n + kb] + (rotor && a == b ? w->j[ka].rotor : 0.0);
        }
    }
}

void sim_world_gravity(const sim_world_t *w, double *g)
{
    double Q[SIM_MAX_JOINTS];
    gravity_force(w, Q);
    for (int a = 0; a < w->n; a++) {
        g[a] = -Q[chain_of_api(w, a)];
    }
}

double sim_world_max_object_speed(const sim_world_t *w)
{
    double vmax = 0;
    for (int i = 0; i < w->n_objects; i++) {
        if (w->obj_body[i]) {
            const dReal *v = dBodyGetLinearVel(w->obj_body[i]);
            double s = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            vmax = s > vmax ? s : vmax;
        }
    }
    return vmax;
}

void sim_world_snapshot(const sim_world_t *w, sim_snapshot_t *s)
{
    memset(s, 0, sizeof *s);
    s->t_s = w->t_s;
    s->n_joints = w->n;
    sim_world_get_state(w, s->q, s->qd);
    sim_world_tau_measured(w, s->tau_measured);
    sim_world_tau_ext(w, s->tau_ext);
    for (int a = 0; a < w->n; a++) {
        int k = chain_of_api(w, a);
        s->tau_applied[a] = w->tau_sat[k];
        xf_t f = body_frame(w, k);
        memcpy(s->link_p_m[a], f.p, sizeof f.p);
        memcpy(s->link_R[a], f.R, sizeof f.R);
    }
    s->n_links = w->n;
    xf_t last = body_frame(w, w->n_pelvis + w->n_arm - 1);
    xf_t tf = xf_mul(&last, &w->tool);
    memcpy(s->tool_p_m, tf.p, sizeof tf.p);
    memcpy(s->tool_R, tf.R, sizeof tf.R);
    s->n_contacts = w->n_contacts;
    memcpy(s->contact, w->contact, sizeof(sim_contact_t) * (size_t)w->n_contacts);
    s->n_objects = w->n_objects;
    for (int i = 0; i < w->n_objects; i++) {
        const dReal *p = dGeomGetPosition(w->obj_geom[i]);
        s->object_p_m[i][0] = p[0], s->object_p_m[i][1] = p[1], s->object_p_m[i][2] = p[2];
        R_from_ode(dGeomGetRotation(w->obj_geom[i]), s->object_R[i]);
    }
}

static void dump_vec(FILE *f, const char *name, const double *v, int n)
{
    fprintf(f, "%s", name);
    for (int i = 0; i < n; i++) {
        fprintf(f, " %a", v[i]);
    }
    fputc('\n', f);
}

int sim_world_dump(const sim_world_t *w, FILE *f)
{
    sim_snapshot_t *sp = malloc(sizeof *sp);
    if (!sp) {
        return -1;
    }
    sim_world_snapshot(w, sp);
    const sim_snapshot_t s = *sp;
    free(sp);
    fprintf(f, "t %a\n", s.t_s);
    dump_vec(f, "q", s.q, s.n_joints);
    dump_vec(f, "qd", s.qd, s.n_joints);
    dump_vec(f, "tau_meas", s.tau_measured, s.n_joints);
    dump_vec(f, "tau_ext", s.tau_ext, s.n_joints);
    for (int i = 0; i < s.n_links; i++) {
        dump_vec(f, "link_p", s.link_p_m[i], 3);
        dump_vec(f, "link_R", s.link_R[i], 9);
    }
    dump_vec(f, "tool_p", s.tool_p_m, 3);
    fprintf(f, "contacts %d\n", s.n_contacts);
    for (int i = 0; i < s.n_contacts; i++) {
        const sim_contact_t *c = &s.contact[i];
        fprintf(f, "c %d %d %d %d %a", (int)c->a_kind, c->a_index, (int)c->b_kind, c->b_index, c->depth_m);
        dump_vec(f, "", c->pos_m, 3);
        dump_vec(f, " F", c->force_n, 3);
    }
    for (int i = 0; i < s.n_objects; i++) {
        dump_vec(f, "obj_p", s.object_p_m[i], 3);
        dump_vec(f, "obj_R", s.object_R[i], 9);
    }
    return ferror(f) ? -1 : 0;
}

/* ---- scene ------------------------------------------------------------------ */

int sim_world_add_ground(sim_world_t *w, double z_m)
{
    if (w->have_ground) {
        return -1;
    }
    dGeomID g = dCreatePlane(w->space, 0, 0, 1, z_m);
    if (add_geom(w, g, SIM_TOUCH_GROUND, 0, -1) != 0) {
        return -1;
    }
    w->have_ground = 1;
    return 0;
}

int sim_world_add_object(sim_world_t *w, const sim_object_t *o)
{
    if (w->n_objects >= SIM_MAX_OBJECTS || !(o->size_m[0] > 0) || o->mass_kg < 0) {
        return -1;
    }
    dGeomID g;
    dMass dm;
    switch (o->shape) {
    case SIM_SHAPE_BOX:
        if (!(o->size_m[1] > 0 && o->size_m[2] > 0)) {
            return -1;
        }
        g = dCreateBox(w->space, o->size_m[0], o->size_m[1], o->size_m[2]);
        dMassSetBoxTotal(&dm, o->mass_kg > 0 ? o->mass_kg : 1, o->size_m[0], o->size_m[1], o->size_m[2]);
        break;
    case SIM_SHAPE_CYLINDER:
        if (!(o->size_m[1] > 0)) {
            return -1;
        }
        g = dCreateCylinder(w->space, o->size_m[0], o->size_m[1]);
        dMassSetCylinderTotal(&dm, o->mass_kg > 0 ? o->mass_kg : 1, 3, o->size_m[0], o->size_m[1]);
        break;
    case SIM_SHAPE_SPHERE:
        g = dCreateSphere(w->space, o->size_m[0]);
        dMassSetSphereTotal(&dm, o->mass_kg > 0 ? o->mass_kg : 1, o->size_m[0]);
        break;
    default:
        return -1;
    }
    int idx = w->n_objects;
    if (add_geom(w, g, SIM_TOUCH_OBJECT, idx, -1) != 0) {
        return -1;
    }
    w->obj_k[idx] = o->contact_stiffness_n_m > 0 ? o->contact_stiffness_n_m : 0;
    w->obj_c[idx] = w->obj_k[idx] > 0 && o->contact_damping_ns_m > 0 ? o->contact_damping_ns_m : 0;
    xf_t x = xf_rpy(o->xyz_m, o->rpy_rad);
    dMatrix3 R = {0};
    R_to_ode(x.R, R);
    w->obj_body[idx] = 0;
    if (o->mass_kg > 0) {
        dBodyID b = dBodyCreate(w->world);
        dBodySetMass(b, &dm);
        /* resting objects sleep (leave the step and the collision pairs) until something moving
         * touches them: the debris costs nothing while it lies still (deterministic in ODE) */
        dBodySetAutoDisableFlag(b, 1);
        dBodySetAutoDisableLinearThreshold(b, 0.005);
        dBodySetAutoDisableAngularThreshold(b, 0.02);
        dBodySetAutoDisableSteps(b, 20);
        dBodySetAutoDisableTime(b, 0);
        dGeomSetBody(g, b);
        w->obj_body[idx] = b;
    }
    dGeomSetPosition(g, o->xyz_m[0], o->xyz_m[1], o->xyz_m[2]);
    dGeomSetRotation(g, R);
    w->obj_geom[idx] = g;
    w->n_objects++;
    return idx;
}

int sim_world_load_scene(sim_world_t *w, const sim_scene_t *s, char *err, size_t errlen)
{
    if (s->ground && sim_world_add_ground(w, s->ground_z_m) != 0) {
        fail(err, errlen, "sim_world_load_scene: ground added twice");
        return -1;
    }
    for (int i = 0; i < s->n_objects; i++) {
        if (sim_world_add_object(w, &s->object[i]) < 0) {
            if (err && errlen) {
                snprintf(err, errlen, "sim_world_load_scene: cannot add %s (too many objects or bad size)",
                         s->object[i].name);
            }
            return -1;
        }
    }
    if (!s->debris.enabled) {
        return 0;
    }
    sim_object_t boxes[SIM_MAX_OBJECTS];
    int nb = sim_debris_generate(&s->debris, boxes, SIM_MAX_OBJECTS - w->n_objects);
    if (nb < 0) {
        fail(err, errlen, "sim_world_load_scene: debris parameters not usable (too many boxes?)");
        return -1;
    }
    for (int i = 0; i < nb; i++) {
        if (sim_world_add_object(w, &boxes[i]) < 0) {
            fail(err, errlen, "sim_world_load_scene: cannot add a debris box");
            return -1;
        }
    }
    /* settle with the robot braked where it stands, then restart the clock */
    double q[SIM_MAX_JOINTS], zero[SIM_MAX_JOINTS] = {0};
    sim_world_get_state(w, q, NULL);
    for (int a = 0; a < w->n; a++) {
        sim_world_set_brake(w, a, 1e4);
    }
    sim_world_set_torque(w, zero);
    double settle = s->debris.settle_s;
    int ok = 0;
    for (double t = 0; t < settle + 1.0; t += 0.1) { /* up to 1 s more if still moving */
        if (sim_world_step(w, 0.1) != 0) {
            fail(err, errlen, "sim_world_load_scene: the world blew up while the debris settled");
            return -1;
        }
        if (t + 0.1 >= settle - 1e-9 && sim_world_max_object_speed(w) < s->debris.settle_v_max_m_s) {
            ok = 1;
            break;
        }
    }
    for (int a = 0; a < w->n; a++) {
        sim_world_set_brake(w, a, 0);
    }
    if (!ok) {
        if (err && errlen) {
            snprintf(err, errlen, "sim_world_load_scene: debris (seed %llu) still moving at %.4f m/s after settling",
                     (unsigned long long)s->debris.seed, sim_world_max_object_speed(w));
        }
        return -1;
    }
    (void)sim_world_set_q(w, q);
    w->t_s = 0;
    return 0;
}
