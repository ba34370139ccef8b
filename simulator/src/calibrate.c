/*
 * memtirl-sim-calibrate: runs the two expert behaviours as scripted
 * macro-action sequences directly on the simulator library (no LCM) and
 * prints the sorting outcomes (TP, FP, FN, TN, precision, recall) per seed,
 * their mean and standard deviation, and the mean duration of each
 * macro-action. docs/simulator.md quotes its output.
 */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "memtirl/proc.h"
#include "memtirl/sim/sim.h"

#define NSTATUS 7 /* arm_result_t.STATUS_OK .. STATUS_BUSY */

typedef struct outcome {
    int tp, fp, fn, tn;
} outcome_t;

typedef struct driver {
    sim_t *sim;
    outcome_t out;
    double dur_sum[MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS];
    int dur_n[MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS];
    int64_t next_id;
    int verbose;
    int roll_flag[2], roll_n[2]; /* [true quality]: predicted blemished / looked at */
    /* outcomes of the macro-actions that move the arm, by ARM_RESULT status */
    long status_n[MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS][NSTATUS];
} driver_t;

static const char *action_names[] = {"inspect", "roll", "pick", "place-conveyor", "place-bin",
                                     "claim-new", "claim-next"};
/* As om_action_name() spells them: the failure file's keys. */
static const char *mdp_action_names[] = {"InspectAfterPicking", "InspectWithoutPicking", "Pick",
                                         "PlaceOnConveyor", "PlaceInBin", "ClaimNewOnion",
                                         "ClaimNextInList"};

static void collect(driver_t *d, int ev)
{
    if (!(ev & SIM_EV_BATCH_END))
        return;
    const memtirl_batch_result_t *b = sim_last_batch_result(d->sim);
    for (int i = 0; i < b->num_onions; ++i) {
        const int binned = b->final_location[i] == MEMTIRL_ONION_T_LOCATION_IN_BIN;
        if (b->blemished[i])
            binned ? d->out.tp++ : d->out.fn++;
        else
            binned ? d->out.fp++ : d->out.tn++;
    }
}

/* Runs one macro-action to its end; returns its status (-1: run finished). */
static int run(driver_t *d, int action, int32_t target, int32_t *acted_on)
{
    memtirl_arm_result_t res;
    if (sim_finished(d->sim))
        return -1;
    if (sim_command(d->sim, d->next_id++, action, target, &res) == 0) {
        for (;;) {
            const int ev = sim_step(d->sim);
            collect(d, ev);
            if (ev & SIM_EV_RESULT) {
                res = *sim_last_result(d->sim);
                break;
            }
        }
    }
    if (res.status >= 0 && res.status < NSTATUS)
        d->status_n[action][res.status]++;
    if (res.status == MEMTIRL_ARM_RESULT_T_STATUS_OK) {
        d->dur_sum[action] += res.duration;
        d->dur_n[action]++;
    }
    if (d->verbose)
        fprintf(stderr, "t=%7.2f batch %d %-14s onion %3d -> status %d %.2fs %s\n",
                sim_time(d->sim), sim_batch_id(d->sim), action_names[action], res.target_onion,
                res.status, res.duration, res.detail);
    if (acted_on)
        *acted_on = res.target_onion;
    if (action == MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING &&
        res.status == MEMTIRL_ARM_RESULT_T_STATUS_OK) {
        memtirl_world_state_t ws;
        sim_world_state(d->sim, &ws);
        for (int i = 0; i < ws.num_onions; ++i) {
            const memtirl_onion_t *o = &ws.onions[i];
            if (o->location != MEMTIRL_ONION_T_LOCATION_ON_CONVEYOR &&
                o->location != MEMTIRL_ONION_T_LOCATION_PLACED)
                continue;
            const int b = sim_onion_blemished(d->sim, o->id) == 1;
            d->roll_n[b]++;
            d->roll_flag[b] += o->prediction == MEMTIRL_ONION_T_PREDICTION_BLEMISHED;
        }
    }
    return res.status;
}

/* Nothing to do now: let the belt bring more onions for a second. */
static void idle_a_second(driver_t *d)
{
    const double t_end = sim_time(d->sim) + 1.0;
    while (!sim_finished(d->sim) && sim_time(d->sim) < t_end)
        collect(d, sim_step(d->sim));
}

static int32_t prediction_of(sim_t *sim, int32_t id)
{
    memtirl_world_state_t ws;
    sim_world_state(sim, &ws);
    for (int i = 0; i < ws.num_onions; ++i)
        if (ws.onions[i].id == id)
            return ws.onions[i].prediction;
    return -1;
}

static void pick_inspect_place(driver_t *d)
{
    while (!sim_finished(d->sim)) {
        int32_t id = -1;
        int st = run(d, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION, -1, &id);
        if (st < 0)
            break;
        if (st != MEMTIRL_ARM_RESULT_T_STATUS_OK) {
            idle_a_second(d);
            continue;
        }
        if (run(d, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id, NULL) != MEMTIRL_ARM_RESULT_T_STATUS_OK)
            continue;
        if (run(d, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING, -1, NULL) !=
            MEMTIRL_ARM_RESULT_T_STATUS_OK)
            continue;
        const int pred = prediction_of(d->sim, id);
        run(d, pred == MEMTIRL_ONION_T_PREDICTION_BLEMISHED ? MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN
                                                           : MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_ON_CONVEYOR,
            -1, NULL);
    }
}

static void roll_pick_place(driver_t *d)
{
    while (!sim_finished(d->sim)) {
        int st = run(d, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_WITHOUT_PICKING, -1, NULL);
        if (st < 0)
            break;
        if (st != MEMTIRL_ARM_RESULT_T_STATUS_OK) {
            idle_a_second(d);
            continue;
        }
        while (!sim_finished(d->sim)) {
            int32_t id = -1;
            st = run(d, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEXT_IN_LIST, -1, &id);
            if (st != MEMTIRL_ARM_RESULT_T_STATUS_OK || id < 0)
                break; /* list empty (and discarded): roll again */
            if (run(d, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id, NULL) != MEMTIRL_ARM_RESULT_T_STATUS_OK)
                continue;
            run(d, MEMTIRL_ARM_COMMAND_T_ACTION_PLACE_IN_BIN, -1, NULL);
        }
    }
}

static const char *status_names[NSTATUS] = {"ok", "unreachable", "onion-gone", "collision",
                                            "timeout", "invalid", "busy"};

/* Per action: attempts, the share that failed, and the outcome distribution,
 * next to the MDP's assumed failure probability. Bookkeeping claims (which
 * move nothing) are listed too; INVALID and BUSY are the controller's
 * mistakes, not physical failures, and are left out of the rate. */
static void print_failures(long n[MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS][NSTATUS], FILE *fail_out)
{
    printf("  physical failure rate per macro-action (MDP assumes 5.0%%):\n");
    for (int a = 0; a < MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS; ++a) {
        long tried = 0, failed = 0;
        for (int k = 0; k < MEMTIRL_ARM_RESULT_T_STATUS_INVALID_COMMAND; ++k)
            tried += n[a][k];
        failed = tried - n[a][MEMTIRL_ARM_RESULT_T_STATUS_OK];
        if (tried == 0)
            continue;
        if (a == MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION || a == MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEXT_IN_LIST) {
            /* A claim moves nothing: onion-gone means nothing to claim yet. */
            printf("    %-14s %6ld tries, bookkeeping:", action_names[a], tried);
            for (int k = 0; k < NSTATUS; ++k)
                if (n[a][k])
                    printf(" %s %ld", status_names[k], n[a][k]);
            printf("\n");
            continue;
        }
        printf("    %-14s %6ld tries, %5.1f%% failed:", action_names[a], tried, 100.0 * failed / tried);
        for (int k = 0; k < NSTATUS; ++k)
            if (n[a][k])
                printf(" %s %ld", status_names[k], n[a][k]);
        printf("\n");
        if (fail_out)
            fprintf(fail_out, "%s %.6f %ld\n", mdp_action_names[a], (double)failed / tried, tried);
    }
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: memtirl-sim-calibrate [options]\n"
            "Scripts pick-inspect-place and roll-pick-place on the simulator library and\n"
            "prints the sorting outcomes over several seeds.\n"
            "  --seeds N          number of seeds (default 10)\n"
            "  --first-seed S     first seed (default 1)\n"
            "  --batches N        batches per run (default 3)\n"
            "  --onions N         onions per batch (default 8)\n"
            "  --batch-window S   simulated seconds between batches (default: simulator default)\n"
            "  --belt-speed V     belt speed, m/s (default: simulator default)\n"
            "  --pick-position-sigma M  std. dev. (m, per horizontal axis) of the depth camera's\n"
            "                     onion-centre estimate a pick aims at, [0, 0.02] (default:\n"
            "                     simulator default)\n"
            "  --behaviour B      pip, rpp or both (default both)\n"
            "  --failures-out F   write each action's measured failure probability (both\n"
            "                     behaviours pooled) to F, one 'ActionName p tries' per line\n"
            "                     (the learner's --failure-probs reads it)\n"
            "  --verbose          print every macro-action\n"
            "  --help             this text\n"
            "Exit codes: 0 ok, 64 bad option, 70 simulator failure, 73 --failures-out not writable.\n"
            MT_EXIT_SEE_README "\n");
}

typedef struct calib_opts {
    int seeds, verbose, which; /* which: 1 pick-inspect-place, 2 roll-pick-place, 3 both */
    const char *failures_path;
    int64_t first;
    sim_config_t cfg;
} calib_opts_t;

/* Returns -1 to go on, or the exit code (--help, a bad option). */
static int parse_options(int argc, char **argv, calib_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->seeds = 10, o->which = 3, o->first = 1;
    sim_config_default(&o->cfg);
    o->cfg.num_batches = 3;
    static const struct option opts[] = {{"seeds", required_argument, 0, 's'},
                                         {"first-seed", required_argument, 0, 'f'},
                                         {"batches", required_argument, 0, 'b'},
                                         {"onions", required_argument, 0, 'n'},
                                         {"batch-window", required_argument, 0, 'w'},
                                         {"belt-speed", required_argument, 0, 'V'},
                                         {"pick-position-sigma", required_argument, 0, 'P'},
                                         {"behaviour", required_argument, 0, 'B'},
                                         {"verbose", no_argument, 0, 'v'},
                                         {"failures-out", required_argument, 0, 'F'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    int c, bad = 0;
    const char *prog = "memtirl-sim-calibrate";
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 's': bad = mt_opt_int(prog, "--seeds", optarg, 1, 1000000, &o->seeds); break;
        case 'f': bad = mt_opt_int64(prog, "--first-seed", optarg, 0, INT64_MAX - 1000000, &o->first); break;
        case 'b': bad = mt_opt_int(prog, "--batches", optarg, 1, 1000000, &o->cfg.num_batches); break;
        case 'n': bad = mt_opt_int(prog, "--onions", optarg, 1, SIM_MAX_ONIONS_PER_BATCH, &o->cfg.onions_per_batch); break;
        case 'w': bad = mt_opt_double(prog, "--batch-window", optarg, 1, 3600, 0, &o->cfg.batch_window); break;
        case 'V': bad = mt_opt_double(prog, "--belt-speed", optarg, 0.001, 0.05, 0, &o->cfg.belt_speed); break;
        case 'P': bad = mt_opt_double(prog, "--pick-position-sigma", optarg, 0, 0.02, 0, &o->cfg.pick_position_sigma); break;
        case 'B':
            o->which = !strcmp(optarg, "pip") ? 1 : !strcmp(optarg, "rpp") ? 2 : !strcmp(optarg, "both") ? 3 : 0;
            if (!o->which) {
                usage(stderr);
                return MT_EXIT_USAGE;
            }
            break;
        case 'v': o->verbose = 1; break;
        case 'F': o->failures_path = optarg; break;
        case 'h': usage(stdout); return MT_EXIT_OK;
        default: usage(stderr); return MT_EXIT_USAGE;
        }
        if (bad)
            return MT_EXIT_USAGE;
    }
    char err[128];
    if (sim_config_validate(&o->cfg, err, sizeof err) != 0) {
        fprintf(stderr, "memtirl-sim-calibrate: %s\n", err);
        return MT_EXIT_USAGE;
    }
    return -1;
}

/* Runs behaviour @p b (1 or 2) over the seeds and prints its outcomes;
 * adds its action statuses to all_n. 0, or MT_EXIT_SOFTWARE. */
static int run_behaviour(const calib_opts_t *opt, int b, long all_n[][NSTATUS])
{
    sim_config_t cfg = opt->cfg;
    double sum[6] = {0}, sq[6] = {0};
    double dsum[MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS] = {0};
    int rf[2] = {0, 0}, rn[2] = {0, 0};
    int dn[MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS] = {0};
    long bn[MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS][NSTATUS];
    long caught = 0, dropped = 0, slipped = 0, swaps = 0, impossible = 0;
    memset(bn, 0, sizeof bn);
    printf("%s, %d batches of %d onions, window %.1f s, belt %.3f m/s\n",
           b == 1 ? "pick-inspect-place" : "roll-pick-place", cfg.num_batches, cfg.onions_per_batch,
           cfg.batch_window, cfg.belt_speed);
    printf("  seed   TP  FP  FN  TN  precision  recall\n");
    for (int k = 0; k < opt->seeds; ++k) {
        cfg.seed = (uint64_t)(opt->first + k);
        driver_t d;
        memset(&d, 0, sizeof d);
        d.verbose = opt->verbose;
        d.sim = sim_create(&cfg);
        if (!d.sim) {
            fprintf(stderr, "memtirl-sim-calibrate: cannot create the simulator\n");
            return MT_EXIT_SOFTWARE;
        }
        if (b == 1)
            pick_inspect_place(&d);
        else
            roll_pick_place(&d);
        const outcome_t o = d.out;
        const double prec = o.tp + o.fp ? 100.0 * o.tp / (o.tp + o.fp) : 100.0;
        const double rec = o.tp + o.fn ? 100.0 * o.tp / (o.tp + o.fn) : 0.0;
        printf("  %4llu  %3d %3d %3d %3d  %8.1f%%  %5.1f%%\n", (unsigned long long)cfg.seed, o.tp,
               o.fp, o.fn, o.tn, prec, rec);
        const double v[6] = {o.tp, o.fp, o.fn, o.tn, prec, rec};
        for (int i = 0; i < 6; ++i)
            sum[i] += v[i], sq[i] += v[i] * v[i];
        for (int a = 0; a < MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS; ++a)
            dsum[a] += d.dur_sum[a], dn[a] += d.dur_n[a];
        for (int q = 0; q < 2; ++q)
            rf[q] += d.roll_flag[q], rn[q] += d.roll_n[q];
        const sim_counters_t *sc = sim_counters(d.sim);
        caught += sc->onions_caught, dropped += sc->onions_dropped, slipped += sc->onions_slipped;
        swaps += sc->bin_swaps, impossible += sc->onions_impossible;
        for (int a = 0; a < MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS; ++a)
            for (int k = 0; k < NSTATUS; ++k)
                bn[a][k] += d.status_n[a][k], all_n[a][k] += d.status_n[a][k];
        sim_destroy(d.sim);
    }
    printf("  mean  ");
    for (int i = 0; i < 6; ++i)
        printf(i < 4 ? "%4.1f " : "%8.1f%% ", sum[i] / opt->seeds);
    printf("\n  sd    ");
    for (int i = 0; i < 6; ++i) {
        const double m = sum[i] / opt->seeds;
        printf(i < 4 ? "%4.1f " : "%8.1f%% ", sqrt(fmax(0.0, sq[i] / opt->seeds - m * m)));
    }
    printf("\n  mean action durations (s):");
    for (int a = 0; a < MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS; ++a)
        if (dn[a])
            printf(" %s %.2f (n=%d)", action_names[a], dsum[a] / dn[a], dn[a]);
    printf("\n");
    if (rn[0] + rn[1])
        printf("  after a roll: %.1f%% of blemished (n=%d) and %.1f%% of good onions (n=%d) "
               "predicted blemished\n",
               rn[1] ? 100.0 * rf[1] / rn[1] : 0.0, rn[1], rn[0] ? 100.0 * rf[0] / rn[0] : 0.0, rn[0]);
    print_failures(bn, NULL);
    printf("  onions caught at the belt's end %ld, dropped elsewhere %ld, slipped off the cup %ld; "
           "bin swaps %ld; in an impossible pose (inside the belt, under the floor) %ld\n",
           caught, dropped, slipped, swaps, impossible);
    printf("\n");
    return 0;
}

/* Both behaviours' action statuses, and the failure file. 0, or
 * MT_EXIT_CANTCREAT. */
static int print_pooled(const calib_opts_t *o, long all_n[][NSTATUS])
{
    printf("both behaviours pooled\n");
    FILE *fo = NULL;
    if (o->failures_path && !(fo = fopen(o->failures_path, "w"))) {
        fprintf(stderr, "memtirl-sim-calibrate: cannot write %s\n", o->failures_path);
        return MT_EXIT_CANTCREAT;
    }
    if (fo)
        fprintf(fo, "# memtirl-sim-calibrate --seeds %d --first-seed %lld --batches %d: action failure-probability tries\n",
                o->seeds, (long long)o->first, o->cfg.num_batches);
    print_failures(all_n, fo);
    if (fo && fclose(fo) != 0) {
        fprintf(stderr, "memtirl-sim-calibrate: cannot write %s\n", o->failures_path);
        return MT_EXIT_CANTCREAT;
    }
    return 0;
}

int main(int argc, char **argv)
{
    static long all_n[MEMTIRL_ARM_COMMAND_T_NUM_ACTIONS][NSTATUS];
    calib_opts_t o;
    int rc = parse_options(argc, argv, &o);
    if (rc >= 0)
        return rc;
    if (sim_global_init() != 0)
        return MT_EXIT_SOFTWARE;
    for (int b = 1; b <= 2 && rc < 0; ++b)
        if ((o.which & b) && run_behaviour(&o, b, all_n) != 0)
            rc = MT_EXIT_SOFTWARE;
    if (rc < 0 && o.which == 3 && print_pooled(&o, all_n) != 0)
        rc = MT_EXIT_CANTCREAT;
    sim_global_shutdown();
    return rc < 0 ? 0 : rc;
}
