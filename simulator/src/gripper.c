/*
 * The suction gripper: a cup at the palm's bottom centre that seals on an
 * onion under it, pulls it (and turns it with the palm) while the seal
 * holds, and lets go on release or when the seal is lost.
 */
#include "sim_internal.h"

int gripper_grasp(sim_t *s, onion_t *o, const char **why)
{
    if (!o || !on_conveyor(o)) {
        *why = "onion gone before the grasp";
        return MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE;
    }
    /* The cup seals only on an onion under its centre and touching it. */
    const dReal *pp = dBodyGetPosition(s->arm.body[NJ - 1]);
    const dReal *po = dBodyGetPosition(o->body);
    const double gap = pp[2] - 0.5 * PALM_T - (po[2] + SIM_ONION_RADIUS);
    if (hypot(pp[0] - po[0], pp[1] - po[1]) > SEAL_GRASP_R || gap > SEAL_GAP) {
        *why = "grasp missed: the suction cup found no seal";
        return MEMTIRL_ARM_RESULT_T_STATUS_UNREACHABLE;
    }
    s->arm.suction = 1;
    dBodyEnable(o->body);
    o->sleeping = 0;
    dGeomSetCategoryBits(o->geom, CAT_HELD);
    dGeomSetCollideBits(o->geom, COLL_HELD);
    o->pick_xy[0] = po[0], o->pick_xy[1] = po[1];
    o->pick_time = s->t;
    s->held = o->id;
    o->location = MEMTIRL_ONION_T_LOCATION_HELD_HOME;
    return 0;
}

int gripper_release(sim_t *s, onion_t *o, int place, const char **why)
{
    if (!o || !o->alive || s->held != o->id) {
        *why = "held onion gone";
        return MEMTIRL_ARM_RESULT_T_STATUS_ONION_GONE;
    }
    s->arm.suction = 0;
    dGeomSetCategoryBits(o->geom, CAT_ONION);
    dGeomSetCollideBits(o->geom, COLL_ONION);
    /* The onion leaves with the velocity the gripper gave it. */
    s->held = -1;
    if (place)
        o->location = MEMTIRL_ONION_T_LOCATION_PLACED;
    return 0;
}

/* The suction cup: pulls the held onion towards the cup (and the palm the
 * other way) while the seal holds; a lost seal drops the onion where it is,
 * and the macro-action carrying it fails. */
void gripper_apply_suction(sim_t *s)
{
    onion_t *o = s->held >= 0 && s->arm.suction ? find_onion(s, s->held) : NULL;
    if (!o || !o->alive)
        return;
    dBodyID palm = s->arm.body[NJ - 1];
    const dReal *pp = dBodyGetPosition(palm), *po = dBodyGetPosition(o->body);
    const double cup[3] = {pp[0], pp[1], pp[2] - 0.5 * PALM_T};
    const double v[3] = {cup[0] - po[0], cup[1] - po[1], cup[2] - po[2]};
    const double dist = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double lateral = hypot(v[0], v[1]);
    if (dist - SIM_ONION_RADIUS > SEAL_GAP || lateral > SEAL_R || v[2] <= 0) {
        s->arm.suction = 0;
        s->held = -1;
        dGeomSetCategoryBits(o->geom, CAT_ONION);
        dGeomSetCollideBits(o->geom, COLL_ONION);
        /* It was picked: back on the belt it counts as placed back (conveyor_check_onions
         * makes it GONE if it misses the belt). */
        o->location = MEMTIRL_ONION_T_LOCATION_PLACED;
        s->counters.onions_slipped++;
        if (s->busy && s->cmd_target == o->id)
            command_fail(s, MEMTIRL_ARM_RESULT_T_STATUS_COLLISION, "the onion slipped off the suction cup");
        return;
    }
    const double pull = SUCTION_N * (1.0 - (lateral / SEAL_R) * (lateral / SEAL_R));
    const double f = pull / dist;
    dBodyAddForce(o->body, f * v[0], f * v[1], f * v[2]);
    dBodyAddForceAtPos(palm, -f * v[0], -f * v[1], -f * v[2], cup[0], cup[1], cup[2]);
    /* The cup's rim is a ring, not a point: its friction turns the onion
     * with the palm (a point contact carries no torque about its normal),
     * up to mu * pull * rim radius. */
    const dReal *wp = dBodyGetAngularVel(palm), *wo = dBodyGetAngularVel(o->body);
    double tq[3], n2 = 0;
    for (int k = 0; k < 3; ++k) {
        tq[k] = 0.01 * (wp[k] - wo[k]);
        n2 += tq[k] * tq[k];
    }
    const double tmax = 1.5 * pull * 0.015, tn = sqrt(n2);
    const double sc = tn > tmax ? tmax / tn : 1.0;
    dBodyAddTorque(o->body, sc * tq[0], sc * tq[1], sc * tq[2]);
    dBodyAddTorque(palm, -sc * tq[0], -sc * tq[1], -sc * tq[2]);
}

void sim_gripper_position(const sim_t *s, double p[3])
{
    const dReal *pp = dBodyGetPosition(s->arm.body[NJ - 1]);
    p[0] = pp[0], p[1] = pp[1], p[2] = pp[2] - 0.5 * PALM_T;
}
