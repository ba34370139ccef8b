/*
 * memtirl-sim: the workcell simulator as an LCM process.
 *
 * One thread, one loop. Each turn it advances the simulation as the clock
 * allows (clock.c: in lockstep while a command runs or a STEP grant is open;
 * in real time a chunk of steps when running as fast as possible, or as many
 * steps as the wall clock asks for at a finite speed), publishes what the
 * steps reported, then polls
 * LCM's file descriptor with a timeout until the next step is due (never 0
 * unless it is behind), handles at most what arrived, and publishes the 1 Hz
 * status and the low-rate map on wall-clock deadlines. Signals only set a
 * flag; the loop then tears down in reverse order of construction.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "memtirl/bus_lcm.h"
#include "memtirl/proc.h"
#include "memtirl/sim/sim.h"
#include "memtirl_arm_command_t.h"
#include "memtirl_sim_control_t.h"
#include "memtirl_sim_status_t.h"
#include "memtirl/wire_check.h"

#include "clock.h"

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_world_state_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_arm_result_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_ground_truth_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_batch_result_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_workspace_octomap_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_sim_status_t)

#define PROG "memtirl-sim"

typedef struct app {
    lcm_t *lcm;
    memtirl_bus_auth_t *auth; /* signs every message sent, verifies every one received */
    memtirl_bus_local_t local;
    sim_t *sim;
    sim_clock_t clock; /* when simulated time advances: lockstep or real time */
    int paused;
    const char *octomap_file;
    double map_publish_period;
    int map_dirty;
    double start_wall;
    double next_status, last_status_wall, last_status_sim;
    double next_map_pub;
    double last_ws_wall;
    int ws_stale;        /* steps were taken since the last WORLD_STATE */
    double next_repeat;  /* lockstep: wall time of the next repeat of the held WORLD_STATE */
    int64_t seq_ws, seq_result, seq_batch, seq_truth, seq_status, seq_map;
    int64_t decode_errors, control_rejected;
    int64_t wire_rejected[MEMTIRL_WIRE_NUM_COUNTERS]; /* by memtirl_wire_reason_t - 1 */
    mt_log_t log; /* one line a second at most; keeps the last error for SIM_STATUS */
} app_t;

#define app_error(a, ...) mt_log_error(&(a)->log, __VA_ARGS__)

static void publish_world_state(app_t *a)
{
    memtirl_world_state_t ws;
    sim_world_state(a->sim, &ws);
    ws.utime = mt_wall_us();
    ws.seq = a->seq_ws++;
    ws.paused = (int8_t)a->paused;
    ws.lockstep = (int8_t)a->clock.lockstep;
    memtirl_world_state_t_publish_signed(a->auth, a->lcm, "WORLD_STATE", &ws);
    a->last_ws_wall = mt_monotonic_s();
    a->ws_stale = 0;
    a->next_repeat = a->last_ws_wall + 0.5;
}

/* Lockstep, clock held: the state is what was last published, so the same
 * message (same seq) goes out again. Receivers take it as a heartbeat, and
 * one that lost the original gets it now. */
static void repeat_world_state(app_t *a)
{
    memtirl_world_state_t ws;
    sim_world_state(a->sim, &ws);
    ws.utime = mt_wall_us();
    ws.seq = a->seq_ws - 1;
    ws.paused = (int8_t)a->paused;
    ws.lockstep = 1;
    memtirl_world_state_t_publish_signed(a->auth, a->lcm, "WORLD_STATE", &ws);
    a->next_repeat = mt_monotonic_s() + 0.5;
}

static void publish_result(app_t *a, const memtirl_arm_result_t *r)
{
    memtirl_arm_result_t m = *r;
    m.utime = mt_wall_us();
    m.seq = a->seq_result++;
    if (!m.detail)
        m.detail = "";
    memtirl_arm_result_t_publish_signed(a->auth, a->lcm, "ARM_RESULT", &m);
}

static void publish_truth(app_t *a)
{
    memtirl_ground_truth_t m = *sim_ground_truth(a->sim);
    m.utime = mt_wall_us();
    m.seq = a->seq_truth++;
    m.run_id = sim_run_id(a->sim);
    memtirl_ground_truth_t_publish_signed(a->auth, a->lcm, "GROUND_TRUTH", &m);
}

static void publish_batch(app_t *a)
{
    memtirl_batch_result_t m = *sim_last_batch_result(a->sim);
    m.utime = mt_wall_us();
    m.seq = a->seq_batch++;
    memtirl_batch_result_t_publish_signed(a->auth, a->lcm, "BATCH_RESULT", &m);
}

static void publish_map(app_t *a)
{
    const memtirl_workspace_octomap_t *src = sim_octomap_message(a->sim);
    if (!src) {
        app_error(a, "workspace map exceeds %d bytes; not published", MEMTIRL_WORKSPACE_OCTOMAP_T_MAX_BYTES);
        return;
    }
    memtirl_workspace_octomap_t m = *src;
    m.utime = mt_wall_us();
    m.seq = a->seq_map++;
    memtirl_workspace_octomap_t_publish_signed(a->auth, a->lcm, "WORKSPACE_OCTOMAP", &m);
    if (a->octomap_file && sim_write_octomap_file(a->sim, a->octomap_file) != 0)
        app_error(a, "cannot write %s", a->octomap_file);
    a->map_dirty = 0;
}

static void publish_status(app_t *a, double now)
{
    const sim_counters_t *c = sim_counters(a->sim);
    memtirl_sim_status_t m;
    memset(&m, 0, sizeof m);
    m.utime = mt_wall_us();
    m.seq = a->seq_status++;
    m.run_id = sim_run_id(a->sim);
    m.seed = (int64_t)sim_seed(a->sim);
    m.uptime = now - a->start_wall;
    m.sim_time = sim_time(a->sim);
    const double dw = now - a->last_status_wall;
    m.real_time_factor = dw > 0 ? (m.sim_time - a->last_status_sim) / dw : 0.0;
    if (m.real_time_factor < 0)
        m.real_time_factor = 0; /* across a reset */
    m.speed = a->clock.speed;
    m.lockstep = (int8_t)a->clock.lockstep;
    m.steps_granted = a->clock.steps_granted;
    m.paused = (int8_t)a->paused;
    m.batch_id = sim_batch_id(a->sim);
    m.commands_received = c->commands_received + a->decode_errors;
    m.commands_rejected = c->commands_rejected + a->decode_errors + a->control_rejected;
    m.actions_succeeded = c->actions_succeeded;
    m.actions_failed = c->actions_failed;
    m.batches_completed = c->batches_completed;
    m.octomap_updates = c->octomap_updates;
    m.last_error = a->log.last;
    memcpy(m.wire_rejected, a->wire_rejected, sizeof m.wire_rejected);
    const memtirl_auth_counters_t ac = memtirl_bus_auth_counters(a->auth);
    m.auth_accepted = ac.accepted;
    m.auth_unsigned = ac.unsigned_msgs;
    m.auth_bad_mac = ac.bad_mac;
    m.auth_replayed = ac.replayed;
    m.auth_unknown_version = ac.unknown_version;
    m.local_only_dropped = memtirl_bus_local_dropped(&a->local);
    memtirl_sim_status_t_publish_signed(a->auth, a->lcm, "SIM_STATUS", &m);
    a->last_status_wall = now;
    a->last_status_sim = m.sim_time;
}

static void reanchor(app_t *a) { sim_clock_reanchor(&a->clock, a->sim); }
static void settle(app_t *a) { sim_clock_settle(&a->clock); }

/* The one receive gate: every datagram passes here before anything decodes
 * it (LCM's generated decoders trust length fields and ignore trailing
 * bytes). A refusal is counted by reason and as a decode error. Returns 0
 * when the bytes may be decoded. */
static int accept_msg(app_t *a, const char *channel, const lcm_recv_buf_t *rbuf,
                      memtirl_wire_check_fn check)
{
    memtirl_wire_error_t err;
    memtirl_wire_reason_t r = check(rbuf->data, rbuf->data_size, &err);
    if (r == MEMTIRL_WIRE_OK)
        return 0;
    memtirl_wire_count(a->wire_rejected, r);
    a->decode_errors++;
    app_error(a, "%s dropped: %s", channel, err.message);
    return -1;
}

static void on_arm_command(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    app_t *a = user;
    if (accept_msg(a, "ARM_COMMAND", rbuf, memtirl_wire_check_arm_command_t) != 0)
        return;
    memtirl_arm_command_t cmd;
    if (memtirl_arm_command_t_decode(rbuf->data, 0, (int)rbuf->data_size, &cmd) < 0) {
        a->decode_errors++;
        app_error(a, "malformed ARM_COMMAND (%u bytes) dropped", rbuf->data_size);
        return;
    }
    memtirl_arm_result_t res;
    settle(a);
    if (sim_command(a->sim, cmd.command_id, cmd.action, cmd.target_onion, &res) == 1) {
        publish_result(a, &res);
        if (res.status == MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND)
            app_error(a, "command %lld rejected: %s", (long long)cmd.command_id, res.detail);
        /* Bookkeeping actions change the list and focus; and a controller
         * waits for the world after every result (in lockstep nothing else
         * would come). */
        publish_world_state(a);
    } else {
        publish_world_state(a); /* arm_busy is now 1 */
    }
    memtirl_arm_command_t_decode_cleanup(&cmd);
}

static void on_sim_control(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    app_t *a = user;
    if (accept_msg(a, "SIM_CONTROL", rbuf, memtirl_wire_check_sim_control_t) != 0)
        return;
    memtirl_sim_control_t c;
    if (memtirl_sim_control_t_decode(rbuf->data, 0, (int)rbuf->data_size, &c) < 0) {
        a->decode_errors++;
        app_error(a, "malformed SIM_CONTROL (%u bytes) dropped", rbuf->data_size);
        return;
    }
    switch (c.command) {
    case MEMTIRL_SIM_CONTROL_T_COMMAND_RESET:
        if (c.seed < 0 || sim_reset(a->sim, (uint64_t)c.seed) != 0) {
            a->control_rejected++;
            app_error(a, "reset with seed %lld refused", (long long)c.seed);
            break;
        }
        sim_clock_reset(&a->clock, a->sim);
        a->map_dirty = 1;
        publish_truth(a);
        publish_world_state(a);
        break;
    case MEMTIRL_SIM_CONTROL_T_COMMAND_PAUSE:
        a->paused = 1;
        publish_world_state(a);
        break;
    case MEMTIRL_SIM_CONTROL_T_COMMAND_RESUME:
        a->paused = 0;
        reanchor(a);
        publish_world_state(a);
        break;
    case MEMTIRL_SIM_CONTROL_T_COMMAND_SET_SPEED:
        if (a->clock.lockstep) {
            /* In lockstep the controller sets the pace; a speed would be ignored. */
            a->control_rejected++;
            app_error(a, "speed %g refused: the simulator runs in lockstep (--lockstep)", c.speed);
            break;
        }
        if (!isfinite(c.speed) || c.speed < 0 || c.speed > 1000) {
            a->control_rejected++;
            app_error(a, "speed %g refused (0 = as fast as possible, else (0, 1000])", c.speed);
            break;
        }
        a->clock.speed = c.speed;
        reanchor(a);
        break;
    case MEMTIRL_SIM_CONTROL_T_COMMAND_STEP:
        if (!a->clock.lockstep) {
            a->control_rejected++;
            app_error(a, "STEP refused: the simulator runs in real time (start it with --lockstep)");
            break;
        }
        sim_clock_grant(&a->clock, a->sim, c.until_sim_utime);
        break;
    case MEMTIRL_SIM_CONTROL_T_COMMAND_NEW_BATCH:
        if (sim_new_batch(a->sim) != 0) {
            a->control_rejected++;
            app_error(a, "new batch refused: every batch is fed, or the feed still holds the last one");
            break;
        }
        /* The batch is fed upstream; its result follows when it is resolved. */
        publish_truth(a);
        settle(a);
        publish_world_state(a);
        break;
    default:
        a->control_rejected++;
        app_error(a, "unknown SIM_CONTROL command %d", c.command);
        break;
    }
    memtirl_sim_control_t_decode_cleanup(&c);
}

/* Publishes what one step reported. */
static void handle_events(app_t *a, int ev)
{
    if (ev & SIM_EV_BATCH_END)
        publish_batch(a);
    if (ev & SIM_EV_BATCH_START)
        publish_truth(a);
    if (ev & SIM_EV_RESULT)
        publish_result(a, sim_last_result(a->sim));
    if (ev & SIM_EV_OCTOMAP)
        a->map_dirty = 1;
    a->ws_stale = 1;
    if (ev & (SIM_EV_RESULT | SIM_EV_BATCH_START))
        settle(a);
    /* WORLD_STATE follows the simulated rate, but at most 100 Hz of wall
     * time when running faster than real time (receivers would drown);
     * results and batch changes always get one at once. */
    if ((ev & (SIM_EV_RESULT | SIM_EV_BATCH_END | SIM_EV_BATCH_START)) ||
        ((ev & SIM_EV_WORLD_STATE) && mt_monotonic_s() - a->last_ws_wall >= 0.01))
        publish_world_state(a);
}

static void on_step_events(void *user, int ev) { handle_events(user, ev); }

static void on_slip(void *user, double speed)
{
    app_error((app_t *)user, "cannot keep up with speed %g; simulated time slips", speed);
}

static void usage(FILE *f)
{
    sim_config_t d;
    sim_config_default(&d);
    fprintf(f,
            "usage: memtirl-sim [options]\n"
            "Headless ODE simulator of the onion-sorting workcell (conveyor, onions, bin,\n"
            "five-joint arm, cameras, workspace OctoMap), driven over LCM.\n"
            "\n"
            "Options:\n"
            "  --lcm-url URL              LCM provider (default: $LCM_DEFAULT_URL or LCM's default;\n"
            "                             use ttl=0, e.g. udpm://239.255.76.67:7667?ttl=0)\n"
            "  --seed N                   seed of the run, 0..2^63-1 (default %llu)\n"
            "  --speed S                  1 = real time, 0 = as fast as possible, else S x real time,\n"
            "                             at most 1000 (default 1)\n"
            "  --lockstep                 simulated time advances only while a command runs or a\n"
            "                             SIM_CONTROL STEP grant is open; otherwise the clock holds\n"
            "                             until the controller acts, so runs do not depend on the\n"
            "                             machine's speed or load (--speed is then unused)\n"
            "  --idle-realtime SEC        real time at speed 0: after a result, a command, a new batch or\n"
            "                             a reset, an idle arm's clock runs at real time for SEC wall seconds, so a\n"
            "                             controller's latency costs what it would on a workcell, not the\n"
            "                             real-time factor times more (default 0.5; 0 = never; at most 60)\n"
            "  --paused                   start paused (SIM_CONTROL RESUME starts the clock)\n"
            "  --onions N                 onions per batch, 1..%d (default %d)\n"
            "  --blemished-ratio R        share of blemished onions in a batch, [0, 1] (default %.2f)\n"
            "  --batch-window S           simulated seconds between batches fed upstream, [1, 3600]\n"
            "                             (default %.1f; longer if a batch is longer than the belt carries)\n"
            "  --batches N                number of batches fed, 0..10^9, 0 = unlimited (default 0); the\n"
            "                             run ends when the last one's BATCH_RESULT is out\n"
            "  --belt-speed V             belt speed, m/s, [0.001, 0.05] (default %.3f)\n"
            "  --bin-capacity N           onions the bin holds; a bin that might not take the next batch\n"
            "                             is swapped for an empty one when that batch is fed, 1..64 (default %d)\n"
            "  --step S                   physics step, s, [0.0001, 0.01] (default %.3f)\n"
            "  --joint-speed-scale K      multiplies every joint velocity limit, [0.1, 5] (default %.1f)\n"
            "  --cartesian-speed V        gripper speed limit along paths, m/s, [0.02, 2] (default %.2f)\n"
            "  --blemish-min-deg A        smallest blemish cap half-angle, [5, 90] (default %.0f)\n"
            "  --blemish-max-deg A        largest blemish cap half-angle, [min, 90] (default %.0f)\n"
            "  --roll-view-cos C          overhead camera sees a surface point if n.view >= C, [-1, 1]\n"
            "                             (default %.2f)\n"
            "  --roll-min-visible F       share of the cap to see for a detection, (0, 1] (default %.2f)\n"
            "  --roll-miss-rate P         a visible blemish is missed, [0, 1] (default %.2f)\n"
            "  --roll-false-positive-rate P  dirt/shadow read as a blemish, per roll, [0, 1] (default %.2f)\n"
            "  --inspect-error-rate P     close inspection answers wrongly, [0, 0.5] (default %.2f)\n"
            "  --pick-position-sigma M    std. dev. (m, per horizontal axis) of the depth camera's\n"
            "                             estimate of the onion centre a pick aims at, [0, 0.02]\n"
            "                             (default %.3f)\n"
            "  --octomap-resolution R     leaf size of the workspace map, m, [0.005, 0.1] (default %.3f)\n"
            "  --octomap-period S         simulated seconds between map rebuilds, [0.1, 86400] (default %.1f)\n"
            "  --octomap-publish-period S wall seconds between WORKSPACE_OCTOMAP messages, [0.1, 86400]\n"
            "                             (default 2)\n"
            "  --write-octomap FILE       also write each published map to FILE (.bt, for octovis)\n"
            "  --no-octomap-planning      plan clearance from the known table only (tests)\n"
            MEMTIRL_BUS_OPTIONS_HELP
            "  --help                     this text\n"
            "\n"
            "Channels:\n"
            "  subscribes ARM_COMMAND (memtirl.arm_command_t), SIM_CONTROL (memtirl.sim_control_t:\n"
            "             RESET, PAUSE, RESUME, SET_SPEED (real time only), NEW_BATCH, STEP (lockstep only))\n"
            "  publishes  WORLD_STATE (world_state_t, every 0.05 simulated s, at most 100 Hz wall, and\n"
            "             at every command start/finish; in lockstep also when the clock stops, and\n"
            "             repeated with the same seq twice a wall second while it holds),\n"
            "             ARM_RESULT (arm_result_t, one per command),\n"
            "             BATCH_RESULT (batch_result_t, each batch end), GROUND_TRUTH (ground_truth_t,\n"
            "             each batch start; evaluators only), SIM_STATUS (sim_status_t, 1 Hz wall),\n"
            "             WORKSPACE_OCTOMAP (workspace_octomap_t, OcTree::writeBinary bytes)\n"
            "\n"
            "Exit codes:\n"
            "  0   stopped by SIGINT/SIGTERM\n"
            "  64  bad command line (unknown option, malformed or out-of-range value;\n"
            "      also a ttl above 0 without --multi-host)\n"
            "  69  LCM could not be created or its UDP port bound\n"
            "  70  ODE or the simulated world could not be built\n"
            "  71  poll() failed\n"
            "  78  no bus key given, or the key file was refused (docs/security.md)\n"
            MT_EXIT_SEE_README "\n",
            (unsigned long long)d.seed, SIM_MAX_ONIONS_PER_BATCH, d.onions_per_batch, d.blemished_ratio,
            d.batch_window, d.belt_speed, d.bin_capacity, d.step, d.joint_speed_scale, d.cartesian_speed, d.blemish_min_deg,
            d.blemish_max_deg, d.roll_view_cos, d.roll_min_visible, d.roll_miss_rate,
            d.roll_false_positive_rate, d.inspect_error_rate, d.pick_position_sigma, d.octomap_resolution, d.octomap_period);
}

enum {
    O_URL = 256, O_SEED, O_SPEED, O_PAUSED, O_ONIONS, O_RATIO, O_WINDOW, O_BATCHES, O_BELT, O_BIN, O_STEP,
    O_JSCALE, O_CSPEED, O_BMIN, O_BMAX, O_VCOS, O_VMIN, O_MISS, O_FP, O_IERR, O_PSIG, O_RES, O_MPER,
    O_MPUB, O_WRITE, O_NOPLAN, O_IDLE_RT, O_HELP, O_KEY, O_NOAUTH, O_MULTI, O_LOCKSTEP
};

/* What the options set besides the app itself. */
typedef struct run_opts {
    sim_config_t cfg;
    double speed, idle_realtime;
    int lockstep;
    const char *url, *key_file;
    int no_auth, multi_host;
} run_opts_t;

/* Parses the command line into *o and *a; returns -1 to go on, or the exit
 * code (--help, a bad option or configuration). */
static int parse_options(int argc, char **argv, app_t *a, run_opts_t *o)
{
    static const struct option opts[] = {
        {"lcm-url", required_argument, 0, O_URL},
        {"seed", required_argument, 0, O_SEED},
        {"speed", required_argument, 0, O_SPEED},
        {"paused", no_argument, 0, O_PAUSED},
        {"onions", required_argument, 0, O_ONIONS},
        {"blemished-ratio", required_argument, 0, O_RATIO},
        {"batch-window", required_argument, 0, O_WINDOW},
        {"batches", required_argument, 0, O_BATCHES},
        {"belt-speed", required_argument, 0, O_BELT},
        {"bin-capacity", required_argument, 0, O_BIN},
        {"step", required_argument, 0, O_STEP},
        {"joint-speed-scale", required_argument, 0, O_JSCALE},
        {"cartesian-speed", required_argument, 0, O_CSPEED},
        {"blemish-min-deg", required_argument, 0, O_BMIN},
        {"blemish-max-deg", required_argument, 0, O_BMAX},
        {"roll-view-cos", required_argument, 0, O_VCOS},
        {"roll-min-visible", required_argument, 0, O_VMIN},
        {"roll-miss-rate", required_argument, 0, O_MISS},
        {"roll-false-positive-rate", required_argument, 0, O_FP},
        {"inspect-error-rate", required_argument, 0, O_IERR},
        {"pick-position-sigma", required_argument, 0, O_PSIG},
        {"octomap-resolution", required_argument, 0, O_RES},
        {"octomap-period", required_argument, 0, O_MPER},
        {"octomap-publish-period", required_argument, 0, O_MPUB},
        {"write-octomap", required_argument, 0, O_WRITE},
        {"no-octomap-planning", no_argument, 0, O_NOPLAN},
        {"idle-realtime", required_argument, 0, O_IDLE_RT},
        {"lockstep", no_argument, 0, O_LOCKSTEP},
        {"help", no_argument, 0, O_HELP},
        {"key-file", required_argument, 0, O_KEY},
        {"no-auth", no_argument, 0, O_NOAUTH},
        {"multi-host", no_argument, 0, O_MULTI},
        {0, 0, 0, 0}};
    memset(o, 0, sizeof *o);
    sim_config_default(&o->cfg);
    o->speed = 1.0, o->idle_realtime = 0.5;
    a->map_publish_period = 2.0;
    int c, li = -1;
    while ((c = getopt_long(argc, argv, "", opts, &li)) != -1) {
        /* The option as the user wrote it, for the error message. */
        char name[40];
        snprintf(name, sizeof name, "--%s", li >= 0 ? opts[li].name : "?");
        li = -1;
        const char *v = optarg;
        int bad = 0;
        switch (c) {
        case O_URL: o->url = v; break;
        case O_SEED: bad = mt_opt_uint64(PROG, name, v, 0, INT64_MAX, &o->cfg.seed); break;
        case O_SPEED: bad = mt_opt_double(PROG, name, v, 0, 1000, 0, &o->speed); break;
        case O_LOCKSTEP: o->lockstep = 1; break;
        case O_PAUSED: a->paused = 1; break;
        case O_IDLE_RT: bad = mt_opt_double(PROG, name, v, 0, 60, 0, &o->idle_realtime); break;
        case O_ONIONS: bad = mt_opt_int(PROG, name, v, 1, SIM_MAX_ONIONS_PER_BATCH, &o->cfg.onions_per_batch); break;
        case O_RATIO: bad = mt_opt_double(PROG, name, v, 0, 1, 0, &o->cfg.blemished_ratio); break;
        case O_WINDOW: bad = mt_opt_double(PROG, name, v, 1, 3600, 0, &o->cfg.batch_window); break;
        case O_BATCHES: bad = mt_opt_int(PROG, name, v, 0, 1000000000, &o->cfg.num_batches); break;
        case O_BELT: bad = mt_opt_double(PROG, name, v, 0.001, 0.05, 0, &o->cfg.belt_speed); break;
        case O_BIN: bad = mt_opt_int(PROG, name, v, 1, SIM_MAX_ONIONS, &o->cfg.bin_capacity); break;
        case O_STEP: bad = mt_opt_double(PROG, name, v, 1e-4, 0.01, 0, &o->cfg.step); break;
        case O_JSCALE: bad = mt_opt_double(PROG, name, v, 0.1, 5, 0, &o->cfg.joint_speed_scale); break;
        case O_CSPEED: bad = mt_opt_double(PROG, name, v, 0.02, 2, 0, &o->cfg.cartesian_speed); break;
        case O_BMIN: bad = mt_opt_double(PROG, name, v, 5, 90, 0, &o->cfg.blemish_min_deg); break;
        case O_BMAX: bad = mt_opt_double(PROG, name, v, 5, 90, 0, &o->cfg.blemish_max_deg); break;
        case O_VCOS: bad = mt_opt_double(PROG, name, v, -1, 1, 0, &o->cfg.roll_view_cos); break;
        case O_VMIN: bad = mt_opt_double(PROG, name, v, 0, 1, MT_PARSE_LO_OPEN, &o->cfg.roll_min_visible); break;
        case O_MISS: bad = mt_opt_double(PROG, name, v, 0, 1, 0, &o->cfg.roll_miss_rate); break;
        case O_FP: bad = mt_opt_double(PROG, name, v, 0, 1, 0, &o->cfg.roll_false_positive_rate); break;
        case O_IERR: bad = mt_opt_double(PROG, name, v, 0, 0.5, 0, &o->cfg.inspect_error_rate); break;
        case O_PSIG: bad = mt_opt_double(PROG, name, v, 0, 0.02, 0, &o->cfg.pick_position_sigma); break;
        case O_RES: bad = mt_opt_double(PROG, name, v, 0.005, 0.1, 0, &o->cfg.octomap_resolution); break;
        case O_MPER: bad = mt_opt_double(PROG, name, v, 0.1, 86400, 0, &o->cfg.octomap_period); break;
        case O_MPUB: bad = mt_opt_double(PROG, name, v, 0.1, 86400, 0, &a->map_publish_period); break;
        case O_WRITE: a->octomap_file = v; break;
        case O_NOPLAN: o->cfg.plan_with_octomap = 0; break;
        case O_HELP: usage(stdout); return MT_EXIT_OK;
        case O_KEY: o->key_file = optarg; break;
        case O_NOAUTH: o->no_auth = 1; break;
        case O_MULTI: o->multi_host = 1; break;
        default: usage(stderr); return MT_EXIT_USAGE;
        }
        if (bad)
            return MT_EXIT_USAGE;
    }
    if (optind < argc) {
        fprintf(stderr, "memtirl-sim: unexpected argument '%s'\n", argv[optind]);
        return MT_EXIT_USAGE;
    }
    char err[160];
    if (sim_config_validate(&o->cfg, err, sizeof err) != 0) {
        fprintf(stderr, "memtirl-sim: %s\n", err);
        return MT_EXIT_USAGE;
    }
    return -1;
}

/* The bus: URL check, authentication, LCM and its bound socket. Returns
 * MT_EXIT_OK, or an exit code with nothing left open. */
static int open_bus(app_t *a, const run_opts_t *o)
{
    char berr[512];
    if (memtirl_bus_url_check(o->url, o->multi_host, berr, sizeof berr) != 0) {
        fprintf(stderr, "memtirl-sim: %s\n", berr);
        return MT_EXIT_USAGE;
    }
    a->auth = memtirl_bus_auth_from_options(o->key_file, o->no_auth, berr, sizeof berr);
    if (!a->auth) {
        fprintf(stderr, "memtirl-sim: %s\n", berr);
        return MT_EXIT_CONFIG;
    }
    memtirl_bus_auth_set_name(a->auth, "memtirl-sim");
    if (o->no_auth)
        fprintf(stderr, "memtirl-sim: --no-auth: any process on the bus may command the arm\n");
    a->lcm = lcm_create(o->url);
    if (!a->lcm) {
        memtirl_bus_auth_destroy(a->auth);
        fprintf(stderr, "memtirl-sim: cannot create LCM for '%s'\n", o->url ? o->url : "(default)");
        return MT_EXIT_UNAVAILABLE;
    }
    /* udpm binds its receive socket only now; a port held by another
     * program's socket would otherwise leave the simulator running deaf. */
    if (lcm_get_fileno(a->lcm) < 0) {
        fprintf(stderr, "memtirl-sim: cannot receive on '%s': LCM could not bind its UDP port\n",
                o->url ? o->url : "(default)");
        lcm_destroy(a->lcm);
        memtirl_bus_auth_destroy(a->auth);
        return MT_EXIT_UNAVAILABLE;
    }
    return MT_EXIT_OK;
}

/* ODE, the world and the subscriptions, on an open bus. Returns MT_EXIT_OK,
 * or an exit code with everything (the bus too) closed. */
static int open_sim(app_t *a, const run_opts_t *o, lcm_subscription_t **sub_cmd, lcm_subscription_t **sub_ctl)
{
    if (sim_global_init() != 0) {
        fprintf(stderr, "memtirl-sim: ODE initialisation failed\n");
        lcm_destroy(a->lcm);
        memtirl_bus_auth_destroy(a->auth);
        return MT_EXIT_SOFTWARE;
    }
    a->sim = sim_create(&o->cfg);
    if (!a->sim) {
        fprintf(stderr, "memtirl-sim: cannot build the simulated world\n");
        sim_global_shutdown();
        lcm_destroy(a->lcm);
        memtirl_bus_auth_destroy(a->auth);
        return MT_EXIT_SOFTWARE;
    }
    *sub_cmd = memtirl_bus_subscribe(a->auth, a->lcm, "ARM_COMMAND", on_arm_command, a);
    *sub_ctl = memtirl_bus_subscribe(a->auth, a->lcm, "SIM_CONTROL", on_sim_control, a);
    char berr[512];
    if (!o->multi_host && memtirl_bus_local_only(o->url, &a->local, berr, sizeof berr) != 0) {
        fprintf(stderr, "memtirl-sim: %s\n", berr);
        sim_destroy(a->sim);
        sim_global_shutdown();
        lcm_destroy(a->lcm);
        memtirl_bus_auth_destroy(a->auth);
        return MT_EXIT_UNAVAILABLE;
    }
    return MT_EXIT_OK;
}

/* Publishes what is due (the held WORLD_STATE, the status, the map) and
 * returns the poll timeout, shortened to the next of those deadlines. */
static int publish_due(app_t *a, int timeout_ms)
{
    double now = mt_monotonic_s();
    if (a->clock.held) {
        /* The controller decides on what it saw when the clock stopped. */
        if (a->ws_stale)
            publish_world_state(a);
        else if (now >= a->next_repeat)
            repeat_world_state(a);
        const double to_repeat = a->next_repeat - now;
        if (to_repeat * 1e3 < timeout_ms)
            timeout_ms = to_repeat <= 0 ? 0 : (int)ceil(to_repeat * 1e3);
    }
    now = mt_monotonic_s();
    if (now >= a->next_status) {
        publish_status(a, now);
        a->next_status += 1.0;
        if (a->next_status < now)
            a->next_status = now + 1.0;
    }
    if (a->map_dirty && now >= a->next_map_pub) {
        publish_map(a);
        a->next_map_pub = now + a->map_publish_period;
    }
    const double to_status = a->next_status - now;
    if (to_status * 1e3 < timeout_ms)
        timeout_ms = to_status <= 0 ? 0 : (int)ceil(to_status * 1e3);
    return timeout_ms;
}

/* One turn of the loop: step, publish, wait for LCM or a signal, handle
 * what arrived. Returns MT_EXIT_OK, or MT_EXIT_OSERR when poll fails. */
static int loop_turn(app_t *a, int fd)
{
    int timeout_ms = sim_clock_advance(&a->clock, a->sim, a->paused, on_step_events, a, on_slip);
    timeout_ms = publish_due(a, timeout_ms);
    struct pollfd pfd[2] = {{fd, POLLIN, 0}, {mt_signals_fd(), POLLIN, 0}};
    const int pr = poll(pfd, 2, timeout_ms);
    if (pr < 0 && errno != EINTR) {
        fprintf(stderr, "memtirl-sim: poll: %s\n", strerror(errno));
        return MT_EXIT_OSERR;
    }
    if (pr > 0 && (pfd[0].revents & POLLIN)) {
        /* Drain what is queued, but bounded so that a flood of commands
         * cannot starve the simulation. */
        for (int k = 0; k < 64; ++k) {
            if (lcm_handle(a->lcm) != 0) {
                app_error(a, "lcm_handle failed");
                break;
            }
            struct pollfd again = {fd, POLLIN, 0};
            if (poll(&again, 1, 0) <= 0)
                break;
        }
    }
    return MT_EXIT_OK;
}

int main(int argc, char **argv)
{
    app_t a;
    memset(&a, 0, sizeof a);
    run_opts_t o;
    int rc = parse_options(argc, argv, &a, &o);
    if (rc >= 0)
        return rc;
    mt_log_init(&a.log, PROG, 1.0);
    sim_clock_init(&a.clock, o.lockstep, o.speed, o.idle_realtime, o.cfg.step);
    lcm_subscription_t *sub_cmd = NULL, *sub_ctl = NULL;
    if ((rc = open_bus(&a, &o)) != MT_EXIT_OK || (rc = open_sim(&a, &o, &sub_cmd, &sub_ctl)) != MT_EXIT_OK)
        return rc;

    if (mt_signals_install() != 0) {
        fprintf(stderr, "memtirl-sim: cannot install signal handlers: %s\n", strerror(errno));
        rc = MT_EXIT_OSERR;
    }

    const int fd = lcm_get_fileno(a.lcm);
    a.start_wall = mt_monotonic_s();
    a.last_status_wall = a.start_wall;
    a.next_status = a.start_wall; /* first status at once: fixtures wait for it */
    a.next_map_pub = a.start_wall;
    a.map_dirty = 1;
    reanchor(&a);
    publish_truth(&a);
    publish_world_state(&a);

    while (rc == MT_EXIT_OK && !mt_signals_received())
        rc = loop_turn(&a, fd);

    mt_log_flush(&a.log);
    lcm_unsubscribe(a.lcm, sub_ctl);
    lcm_unsubscribe(a.lcm, sub_cmd);
    if (a.octomap_file)
        sim_write_octomap_file(a.sim, a.octomap_file);
    sim_destroy(a.sim);
    sim_global_shutdown();
    lcm_destroy(a.lcm);
    memtirl_bus_auth_destroy(a.auth);
    return rc;
}
