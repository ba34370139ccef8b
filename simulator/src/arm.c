/*
 * The arm: analytic kinematics and joint limits, the five-link ODE arm
 * (hinges as velocity motors with speed and force limits, link capsules for
 * self-collision), and its control: measurement, gravity feed-forward, PI
 * loops on the joint error and the brakes of an idle arm.
 */
#include "sim_internal.h"

/* ---- kinematics ------------------------------------------------------- */
/* q[0] base yaw (0 = arm pointing +y), q[1] shoulder elevation from the
 * horizontal, q[2] elbow, q[3] wrist pitch (tool vertical when
 * q1+q2+q3 = -pi/2), q[4] palm yaw relative to the arm plane. */
static void arm_points(const double q[NJ], double S[3], double E[3], double W[3], double P[3])
{
    const double th = q[0] + M_PI / 2, ux = cos(th), uy = sin(th);
    const double a1 = q[1], a2 = q[1] + q[2], a3 = a2 + q[3];
    S[0] = ARM_BX, S[1] = ARM_BY, S[2] = ARM_BZ + ARM_H0;
    E[0] = S[0] + ARM_L1 * cos(a1) * ux, E[1] = S[1] + ARM_L1 * cos(a1) * uy, E[2] = S[2] + ARM_L1 * sin(a1);
    W[0] = E[0] + ARM_L2 * cos(a2) * ux, W[1] = E[1] + ARM_L2 * cos(a2) * uy, W[2] = E[2] + ARM_L2 * sin(a2);
    P[0] = W[0] + ARM_L3 * cos(a3) * ux, P[1] = W[1] + ARM_L3 * cos(a3) * uy, P[2] = W[2] + ARM_L3 * sin(a3);
}

void sim_arm_fk(const double q[5], double p[3])
{
    double S[3], E[3], W[3];
    arm_points(q, S, E, W, p);
}

int sim_arm_ik(const double p[3], double roll, double q[5])
{
    const double W[3] = {p[0], p[1], p[2] + ARM_L3};
    const double dx = W[0] - ARM_BX, dy = W[1] - ARM_BY;
    const double r = hypot(dx, dy), h = W[2] - (ARM_BZ + ARM_H0);
    const double D2 = r * r + h * h, D = sqrt(D2);
    if (D > ARM_L1 + ARM_L2 - 0.01 || D < 0.15 || r < 0.05)
        return -1;
    const double c = clampd((D2 - ARM_L1 * ARM_L1 - ARM_L2 * ARM_L2) / (2 * ARM_L1 * ARM_L2), -1, 1);
    const double q2 = -acos(c); /* elbow up */
    const double q1 = atan2(h, r) - atan2(ARM_L2 * sin(q2), ARM_L1 + ARM_L2 * cos(q2));
    const double th = atan2(dy, dx);
    q[0] = wrap_pi(th - M_PI / 2);
    q[1] = q1;
    q[2] = q2;
    q[3] = -M_PI / 2 - (q1 + q2);
    q[4] = roll - th;
    return 0;
}

/* Joint position limits (rad): base yaw, shoulder, elbow (elbow up), wrist
 * pitch, and the palm's roll, which may turn a full turn and a half either
 * way (inspection turns alternate in direction, so it never winds up). The
 * hinges' own stops sit 0.1 rad outside, for what the controller overshoots. */
static const double Q_LO[NJ] = {-2.8, -0.3, -2.95, -2.2, -3 * M_PI};
static const double Q_HI[NJ] = {2.8, 2.7, -0.1, 1.4, 3 * M_PI};

static int within_limits(const double q[NJ])
{
    for (int j = 0; j < NJ; ++j)
        if (q[j] < Q_LO[j] || q[j] > Q_HI[j])
            return 0;
    return 1;
}

int arm_ik_near(const double p[3], double roll, const double qprev[NJ], double q[NJ])
{
    if (sim_arm_ik(p, roll, q) != 0)
        return -1;
    q[0] = qprev[0] + wrap_pi(q[0] - qprev[0]);
    q[4] = qprev[4] + wrap_pi(q[4] - qprev[4]);
    return within_limits(q) ? 0 : -1;
}

void arm_build(sim_t *s)
{
    arm_t *a = &s->arm;
    const double home[3] = {HOME_X, HOME_Y, HOME_Z};
    double q[NJ];
    sim_arm_ik(home, 0.0, q);
    double S[3], E[3], W[3], P[3];
    arm_points(q, S, E, W, P);
    const double th = q[0] + M_PI / 2;
    const double n[3] = {sin(th), -cos(th), 0.0}; /* u x z: positive pitch raises the link */
    const double masses[NJ] = {6.0, 3.0, 2.0, 0.6, 0.4};
    const double B[3] = {ARM_BX, ARM_BY, ARM_BZ};
    double centres[NJ][3];
    for (int k = 0; k < 3; ++k) {
        centres[0][k] = 0.5 * (B[k] + S[k]);
        centres[1][k] = 0.5 * (S[k] + E[k]);
        centres[2][k] = 0.5 * (E[k] + W[k]);
        centres[3][k] = W[k] + 0.4 * (P[k] - W[k]);
        centres[4][k] = P[k];
    }
    centres[4][2] += 0.5 * PALM_T;
    for (int i = 0; i < NJ; ++i) {
        a->body[i] = dBodyCreate(s->world);
        dBodySetPosition(a->body[i], centres[i][0], centres[i][1], centres[i][2]);
        world_sphere_mass(a->body[i], masses[i], 0.05);
        /* Gravity acts on the links: the velocity-controlled motors carry it
         * within their torque limits (dParamFMax), as a PD loop with gravity
         * feed-forward would; a load beyond them makes the joints lag. */
        a->q_init[i] = q[i];
        a->q[i] = q[i];
        a->raw_prev[i] = 0.0;
    }
    dMatrix3 R;
    dRFromAxisAndAngle(R, 0, 0, 1, 0.0);
    dBodySetRotation(a->body[4], R);
    const double *anchors[NJ] = {B, S, E, W, P};
    for (int i = 0; i < NJ; ++i) {
        a->joint[i] = dJointCreateHinge(s->world, 0);
        dJointAttach(a->joint[i], a->body[i], i == 0 ? 0 : a->body[i - 1]);
        dJointSetHingeAnchor(a->joint[i], anchors[i][0], anchors[i][1], anchors[i][2]);
        if (i == 0 || i == 4)
            dJointSetHingeAxis(a->joint[i], 0, 0, 1);
        else
            dJointSetHingeAxis(a->joint[i], n[0], n[1], n[2]);
        /* Hinge angles count from the pose at attachment (home). The palm's
         * roll turns more than a hinge stop can express: the planner's
         * limit alone bounds it. */
        if (i < 4) {
            dJointSetHingeParam(a->joint[i], dParamLoStop, Q_LO[i] - 0.1 - q[i]);
            dJointSetHingeParam(a->joint[i], dParamHiStop, Q_HI[i] + 0.1 - q[i]);
        }
    }
    const double vmax[NJ] = {1.0, 0.9, 1.1, 2.0, 3.0};
    const double force_max[NJ] = {400, 400, 250, 60, 20};
    for (int i = 0; i < NJ; ++i) {
        a->vmax[i] = vmax[i] * s->cfg.joint_speed_scale;
        a->fmax[i] = force_max[i];
        dJointSetHingeParam(a->joint[i], dParamFMax, a->fmax[i]);
        dJointSetHingeParam(a->joint[i], dParamVel, 0.0);
    }
    a->palm = dCreateBox(s->space, 2 * PALM_HX, 2 * PALM_HY, PALM_T);
    dGeomSetBody(a->palm, a->body[4]);
    dGeomSetCategoryBits(a->palm, CAT_PALM);
    dGeomSetCollideBits(a->palm, COLL_GRIPPER);
    /* Capsules on the upper arm, forearm and wrist link: the planner does
     * not plan around them, but whatever they touch is reported as a
     * collision instead of passing through. */
    const double *ends[3][2] = {{S, E}, {E, W}, {W, P}};
    const double radii[3] = {0.04, 0.035, 0.02};
    for (int k = 0; k < 3; ++k) {
        double d[3], len = 0;
        for (int c = 0; c < 3; ++c) {
            d[c] = ends[k][1][c] - ends[k][0][c];
            len += d[c] * d[c];
        }
        len = sqrt(len);
        /* The wrist link stops 5 cm above the palm, clear of a held onion. */
        const double body_len = k == 2 ? len - 0.05 : len;
        dGeomID g = dCreateCapsule(s->space, radii[k], fmax(0.01, body_len - 2 * radii[k]));
        dGeomSetBody(g, a->body[k + 1]);
        double mid[3];
        for (int c = 0; c < 3; ++c)
            mid[c] = ends[k][0][c] + 0.5 * body_len / len * d[c];
        dGeomSetOffsetWorldPosition(g, mid[0], mid[1], mid[2]);
        /* Capsules lie along their local z: rotate z onto the link. */
        const double zx = d[0] / len, zy = d[1] / len, zz = d[2] / len;
        const double ax = -zy, ay = zx; /* z x dir */
        const double sn = sqrt(ax * ax + ay * ay);
        dMatrix3 Rl;
        if (sn < 1e-9)
            dRSetIdentity(Rl);
        else
            dRFromAxisAndAngle(Rl, ax / sn, ay / sn, 0.0, atan2(sn, zz));
        dGeomSetOffsetWorldRotation(g, Rl);
        /* The upper arm also meets the palm, a held onion and the wrist link
         * (self-collision); the forearm is its neighbour (joint-excluded). */
        dGeomSetCategoryBits(g, k == 0 ? CAT_UPPER : CAT_PALM);
        dGeomSetCollideBits(g, k == 0 ? (COLL_ARM | CAT_PALM | CAT_HELD) : (COLL_ARM | CAT_UPPER));
        a->links[k] = g;
    }
    a->suction = 0;
    memcpy(s->pref, home, sizeof home);
    s->rollref = 0.0;
    memcpy(s->qref, q, sizeof q);
}

void arm_measure(sim_t *s)
{
    arm_t *a = &s->arm;
    for (int i = 0; i < NJ; ++i) {
        const double raw = dJointGetHingeAngle(a->joint[i]);
        a->q[i] += wrap_pi(raw - a->raw_prev[i]);
        a->raw_prev[i] = raw;
    }
}

void arm_hold(sim_t *s)
{
    /* Hold where the arm is now: the reference becomes the measured pose. */
    double p[3];
    sim_arm_fk(s->arm.q, p);
    memcpy(s->pref, p, sizeof p);
    memcpy(s->qref, s->arm.q, sizeof s->qref);
    s->rollref = s->arm.q[4] + s->arm.q[0] + M_PI / 2;
}

/* An idle arm that has settled holds on its brakes: its bodies leave the
 * dynamics until the next command (ODE pays per body per step). */
static void arm_brake_when_idle(sim_t *s)
{
    arm_t *a = &s->arm;
    if (!s->busy && s->held < 0) {
        if (!a->braked && ++a->idle_steps > 200) {
            for (int j = 0; j < NJ; ++j) {
                dBodySetLinearVel(a->body[j], 0, 0, 0);
                dBodySetAngularVel(a->body[j], 0, 0, 0);
                dBodyDisable(a->body[j]);
            }
            a->braked = 1;
        }
    } else {
        a->idle_steps = 0;
        if (a->braked) {
            for (int j = 0; j < NJ; ++j)
                dBodyEnable(a->body[j]);
            a->braked = 0;
        }
    }
}

void arm_drive(sim_t *s, const double qnext[NJ])
{
    const double dt = s->cfg.step;
    arm_t *a = &s->arm;
    arm_brake_when_idle(s);
    for (int j = 0; j < NJ; ++j) {
        /* PI on the position error: the integral takes up what the load
         * (gravity beyond the feed-forward, a held onion) leaves. */
        const double ff = (qnext[j] - s->qref[j]) / dt, e = qnext[j] - a->q[j];
        a->ierr[j] = a->braked ? 0.0 : clampd(a->ierr[j] + e * dt, -0.02, 0.02);
        const double v = clampd(ff + 20.0 * e + 100.0 * a->ierr[j], -a->vmax[j], a->vmax[j]);
        dJointSetHingeParam(a->joint[j], dParamVel, v);
    }
    memcpy(s->qref, qnext, sizeof s->qref);
}

/* Gravity feed-forward: every hinge gets the torque that holds the links
 * beyond it (and a held onion) against gravity, so the velocity loop only
 * tracks; the motors' torque limits still bound what they add. */
void arm_gravity_feed_forward(sim_t *s)
{
    arm_t *a = &s->arm;
    if (a->braked)
        return;
    const onion_t *held = s->held >= 0 ? find_onion(s, s->held) : NULL;
    for (int j = 0; j < NJ; ++j) {
        dVector3 anc, ax;
        dJointGetHingeAnchor(a->joint[j], anc);
        dJointGetHingeAxis(a->joint[j], ax);
        double tau = 0.0;
        for (int i = j; i <= NJ; ++i) {
            dBodyID b = i < NJ ? a->body[i] : (held && held->alive ? held->body : 0);
            if (!b)
                continue;
            dMass m;
            dBodyGetMass(b, &m);
            const dReal *p = dBodyGetPosition(b);
            /* (p - anchor) x (0, 0, m g), projected on the axis */
            const double rx = p[0] - anc[0], ry = p[1] - anc[1];
            tau += m.mass * 9.81 * (ry * ax[0] - rx * ax[1]);
        }
        dJointAddHingeTorque(a->joint[j], tau);
    }
}

void sim_arm_joint_angles(const sim_t *s, double q[5]) { memcpy(q, s->arm.q, sizeof s->arm.q); }
