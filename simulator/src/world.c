/*
 * The ODE world: a static belt box whose contacts carry a surface motion
 * (dContactMotion1) and rolling friction, so that resting onions travel at
 * belt speed; the table, the arm's pedestal, the bin and the catch tray;
 * optional foreign boxes; the sensor ray in a space of its own (it only
 * queries the dynamics space, so it never creates contacts); the contact
 * model; and a sim_t's life (create, reset, destroy).
 */
#include <stdlib.h>

#include "sim_internal.h"

static dGeomID add_static_box(sim_t *s, double cx, double cy, double cz, double sx, double sy,
                              double sz, unsigned cat)
{
    dGeomID g = dCreateBox(s->space, sx, sy, sz);
    dGeomSetPosition(g, cx, cy, cz);
    dGeomSetCategoryBits(g, cat);
    dGeomSetCollideBits(g, COLL_WORLD);
    if (s->nstatics < (int)(sizeof s->statics / sizeof s->statics[0]))
        s->statics[s->nstatics++] = g;
    return g;
}


void world_sphere_mass(dBodyID b, double m, double r)
{
    dMass mass;
    dMassSetSphereTotal(&mass, m, r);
    dBodySetMass(b, &mass);
}

static void destroy_world(sim_t *s)
{
    if (!s->world)
        return;
    dJointGroupDestroy(s->contacts);
    dSpaceDestroy(s->ray_space); /* destroys the ray geom too (cleanup on) */
    dSpaceDestroy(s->space);     /* and every geom in the dynamics space */
    dWorldDestroy(s->world);     /* and every body and joint */
    s->world = NULL;
}

static int build_world(sim_t *s, uint64_t seed)
{
    destroy_world(s);
    om_rng_seed(&s->rng, seed);
    om_rng_seed(&s->pick_rng, seed ^ 0x9e3779b97f4a7c15ull);
    s->ode_seed = (unsigned long)(om_rng_next(&s->rng) & 0xffffffffu);
    s->cfg.seed = seed;
    s->t = 0.0;
    s->steps = 0;
    s->finished = 0;
    s->batch_id = 0;
    s->resolved_id = 0;
    s->next_onion_id = 0;
    s->nonions = 0;
    s->nstatics = 0;
    s->nobst = 0;
    s->held = -1;
    s->focus = -1;
    s->list_focus = -1;
    s->gripper_loc = MEMTIRL_WORLD_STATE_T_GRIPPER_HOME;
    s->busy = 0;
    s->cmd_id = -1;
    s->next_ws_pub = 0.0;
    s->next_map = 0.0;
    s->map_valid = 0;
    memset(&s->counters, 0, sizeof s->counters);
    s->world = dWorldCreate();
    /* A simple space: with about twenty geoms it is as fast as a hash space
     * and its pair order, hence the simulation, is deterministic. */
    s->space = dSimpleSpaceCreate(0);
    s->ray_space = dSimpleSpaceCreate(0);
    s->contacts = dJointGroupCreate(0);
    if (!s->world || !s->space || !s->ray_space || !s->contacts)
        return -1;
    dWorldSetGravity(s->world, 0, 0, -9.81);
    dWorldSetERP(s->world, 0.2);
    dWorldSetCFM(s->world, 1e-6);
    dWorldSetQuickStepNumIterations(s->world, 10);
    dWorldSetContactMaxCorrectingVel(s->world, 0.5);
    dWorldSetContactSurfaceLayer(s->world, 0.0002);
    /* The belt runs from the feed upstream of the cell to its end at
     * SIM_BELT_X_MAX, where onions fall into the catch area. */
    s->belt = add_static_box(s, 0.5 * (SIM_FEED_X_MIN + SIM_BELT_X_MAX), 0.0,
                             SIM_BELT_TOP - 0.5 * BELT_THICK, SIM_BELT_X_MAX - SIM_FEED_X_MIN,
                             2 * SIM_BELT_HALF_WIDTH, BELT_THICK, CAT_BELT);
    /* Floor, the table under the arm and the bin, the arm's pedestal, and
     * the catch area: a tray below the belt's end with three walls. */
    dGeomID floor_plane = dCreatePlane(s->space, 0, 0, 1, 0);
    dGeomSetCategoryBits(floor_plane, CAT_STATIC);
    dGeomSetCollideBits(floor_plane, COLL_WORLD);
    add_static_box(s, -0.15, -0.53, TABLE_TOP - 0.02, 1.2, 0.62, 0.04, CAT_STATIC);
    add_static_box(s, ARM_BX, ARM_BY, 0.5 * (TABLE_TOP + ARM_BZ), 0.14, 0.14, ARM_BZ - TABLE_TOP - 0.002,
                   CAT_STATIC);
    add_static_box(s, CATCH_X0 + 0.5 * CATCH_LEN, 0.0, CATCH_FLOOR - 0.01, CATCH_LEN, 0.5, 0.02, CAT_STATIC);
    add_static_box(s, CATCH_X0 + CATCH_LEN + 0.005, 0.0, 0.5 * (CATCH_FLOOR + CATCH_TOP), 0.01, 0.5,
                   CATCH_TOP - CATCH_FLOOR, CAT_STATIC);
    add_static_box(s, CATCH_X0 + 0.5 * CATCH_LEN, -0.255, 0.5 * (CATCH_FLOOR + CATCH_TOP), CATCH_LEN, 0.01,
                   CATCH_TOP - CATCH_FLOOR, CAT_STATIC);
    add_static_box(s, CATCH_X0 + 0.5 * CATCH_LEN, 0.255, 0.5 * (CATCH_FLOOR + CATCH_TOP), CATCH_LEN, 0.01,
                   CATCH_TOP - CATCH_FLOOR, CAT_STATIC);
    const double wall = 0.01, hz = 0.5 * (BIN_TOP - BIN_FLOOR);
    add_static_box(s, BIN_X, BIN_Y, BIN_FLOOR - 0.01, 2 * BIN_HX + 2 * wall, 2 * BIN_HY + 2 * wall,
                   0.02, CAT_BIN);
    add_static_box(s, BIN_X - BIN_HX - 0.5 * wall, BIN_Y, BIN_FLOOR + hz, wall, 2 * BIN_HY, 2 * hz, CAT_BIN);
    add_static_box(s, BIN_X + BIN_HX + 0.5 * wall, BIN_Y, BIN_FLOOR + hz, wall, 2 * BIN_HY, 2 * hz, CAT_BIN);
    add_static_box(s, BIN_X, BIN_Y - BIN_HY - 0.5 * wall, BIN_FLOOR + hz, 2 * BIN_HX + 2 * wall, wall, 2 * hz, CAT_BIN);
    add_static_box(s, BIN_X, BIN_Y + BIN_HY + 0.5 * wall, BIN_FLOOR + hz, 2 * BIN_HX + 2 * wall, wall, 2 * hz, CAT_BIN);
    s->ray = dCreateRay(s->ray_space, 3.0);
    dGeomSetCategoryBits(s->ray, CAT_RAY);
    dGeomSetCollideBits(s->ray, COLL_RAY);
    dGeomRaySetClosestHit(s->ray, 1);
    arm_build(s);
    conveyor_layout(s);
    conveyor_spawn_batch(s, 1);
    return 0;
}

sim_t *sim_create(const sim_config_t *cfg)
{
    char err[128];
    if (!cfg || sim_config_validate(cfg, err, sizeof err) != 0)
        return NULL;
    sim_t *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    s->cfg = *cfg;
    s->map = sim_octomap_create(cfg->octomap_resolution);
    const int nx = (int)ceil((MAP_X1 - MAP_X0) / cfg->octomap_resolution) + 1;
    const int ny = (int)ceil((MAP_Y1 - MAP_Y0) / cfg->octomap_resolution) + 1;
    s->ray_hits_cap = nx * ny;
    s->ray_hits = malloc(sizeof(double) * 3 * (size_t)s->ray_hits_cap);
    s->map_bytes = malloc(MEMTIRL_WORKSPACE_OCTOMAP_T_MAX_BYTES);
    if (!s->map || !s->ray_hits || !s->map_bytes || build_world(s, cfg->seed) != 0) {
        sim_destroy(s);
        return NULL;
    }
    s->run_id = 1;
    sim_update_octomap(s);
    return s;
}

void sim_destroy(sim_t *s)
{
    if (!s)
        return;
    destroy_world(s);
    sim_octomap_destroy(s->map);
    free(s->ray_hits);
    free(s->map_bytes);
    free(s);
}

int sim_reset(sim_t *s, uint64_t seed)
{
    if (build_world(s, seed) != 0)
        return -1;
    s->run_id++;
    sim_update_octomap(s);
    return 0;
}

int sim_add_obstacle(sim_t *s, double x, double y, double sx, double sy, double sz)
{
    if (s->nobst >= SIM_MAX_OBSTACLES || !(sx > 0 && sy > 0 && sz > 0))
        return -1;
    dGeomID g = dCreateBox(s->space, sx, sy, sz);
    dGeomSetPosition(g, x, y, SIM_BELT_TOP + 0.5 * sz);
    dGeomSetCategoryBits(g, CAT_OBST);
    dGeomSetCollideBits(g, COLL_WORLD);
    s->obst[s->nobst++].geom = g;
    return 0;
}

/* ---- contacts ------------------------------------------------------------ */
static void near_cb(void *data, dGeomID g1, dGeomID g2)
{
    sim_t *s = data;
    dBodyID b1 = dGeomGetBody(g1), b2 = dGeomGetBody(g2);
    if (b1 && b2 && dAreConnectedExcluding(b1, b2, dJointTypeContact))
        return;
    /* A sleeping onion needs no contact with the static world or another
     * sleeper: it is not integrated. */
    if ((!b1 || !dBodyIsEnabled(b1)) && (!b2 || !dBodyIsEnabled(b2)))
        return;
    const unsigned long c1 = dGeomGetCategoryBits(g1), c2 = dGeomGetCategoryBits(g2);
    const unsigned long both = c1 | c2;
    dContact con[4];
    memset(con, 0, sizeof con);
    const int n = dCollide(g1, g2, 4, &con[0].geom, sizeof(dContact));
    if (n <= 0)
        return;
    const unsigned long world_cats = CAT_BELT | CAT_STATIC | CAT_BIN | CAT_OBST;
    /* A held onion may touch the belt (grasp, place); anything else the
     * gripper or its load touches is a collision. */
    if (((both & CAT_PALM) && (both & world_cats)) ||
        ((both & CAT_HELD) && (both & (world_cats & ~(unsigned long)CAT_BELT))))
        s->arm_hit = 1;
    if ((both & CAT_UPPER) && (both & (CAT_PALM | CAT_HELD)))
        s->arm_hit = 2; /* the arm folded into itself */
    for (int i = 0; i < n; ++i) {
        dSurfaceParameters *sp = &con[i].surface;
        if ((both & CAT_BELT) && (both & (CAT_ONION | CAT_HELD))) {
            /* The belt is a static box whose surface moves: contact motion
             * along +x, and rolling friction so that the onion is carried
             * rather than spun (without it a sphere rolls at 2/7 belt speed). */
            sp->mode = dContactFDir1 | dContactMotion1 | dContactRolling | dContactApprox1;
            sp->mu = 1.0;
            sp->motion1 = (g1 == s->belt) ? -s->cfg.belt_speed : s->cfg.belt_speed;
            sp->rho = sp->rho2 = 0.02;
            sp->rhoN = 0.01;
            con[i].fdir1[0] = 1, con[i].fdir1[1] = 0, con[i].fdir1[2] = 0;
        } else if ((both & CAT_PALM) && (both & CAT_HELD)) {
            /* The cup's rim under suction: stiff (k = 20 kN/m, c = 40 N s/m)
             * and grippy, so that the pull holds the onion by friction. */
            const double h = s->cfg.step, kp = 20000.0, kd = 40.0;
            sp->mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
            sp->mu = 1.5;
            sp->soft_erp = h * kp / (h * kp + kd);
            sp->soft_cfm = 1.0 / (h * kp + kd);
        } else if ((both & CAT_PALM) && (both & CAT_ONION)) {
            /* The palm's rubber pad: soft (k = 400 N/m, c = 8 N s/m) so that
             * pressing an onion a few millimetres gives a gentle, grippy force. */
            const double h = s->cfg.step, kp = 400.0, kd = 8.0;
            sp->mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
            sp->mu = 1.5;
            sp->soft_erp = h * kp / (h * kp + kd);
            sp->soft_cfm = 1.0 / (h * kp + kd);
        } else {
            sp->mode = dContactApprox1;
            sp->mu = 0.6;
        }
        dJointID j = dJointCreateContact(s->world, s->contacts, &con[i]);
        dJointAttach(j, b1, b2);
    }
}

void world_collide(sim_t *s)
{
    s->arm_hit = 0;
    dSpaceCollide(s->space, s, near_cb);
}

void world_advance(sim_t *s)
{
    /* QuickStep shuffles constraint rows with ODE's global generator: give
     * every world its own stream so that a seed fixes the run even with
     * several worlds in one process. */
    dRandSetSeed(s->ode_seed);
    dWorldQuickStep(s->world, s->cfg.step);
    s->ode_seed = dRandGetSeed();
    dJointGroupEmpty(s->contacts);
}
