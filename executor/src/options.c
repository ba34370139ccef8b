/* memtirl-executor: the command line (defaults, parsing, --help) and the
 * match of the model's behaviours to the --experts file. */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "daemon.h"
#include "memtirl/behaviours.h"

void exd_options_default(options_t *o)
{
    memset(o, 0, sizeof *o);
    o->mode = MEMTIRL_EXECUTOR_STATUS_T_MODE_EXPERT;
    o->episodes = 10;
    o->steps = 50;
    o->min_steps = 4;
    o->batches = 3;
    o->seed = 1;
    o->reset_expert = 1;
    o->sim_speed = -1;
    o->result_timeout = 60;
    o->world_timeout = 10;
    o->sim_timeout = 3;
    o->startup_timeout = 30;
    o->recover_timeout = 60;
    o->model_timeout = 60;
    o->idle_timeout = 120;
    o->max_interruptions = 5;
    o->max_failures = 10;
    o->demo_id_base = -1;
    o->follow_models = -1;
}

void exd_usage(FILE *f)
{
    fprintf(f,
"Usage: memtirl-executor [options]\n"
"Runs policy tables of the onion-sorting MDP on memtirl-sim's arm.\n"
"\n"
"Modes:\n"
"  expert    run the behaviours of the model (the experts' optimal policies from\n"
"            memtirl-solve --model-out), switching behaviour at random per episode;\n"
"            publish each episode on DEMONSTRATION and its behaviour on\n"
"            DEMONSTRATION_LABEL\n"
"  evaluate  run each behaviour of the model on freshly reset, seeded simulator\n"
"            batches and publish SORT_OUTCOME per behaviour; print the table\n"
"\n"
"Options:\n"
"  --lcm-url URL          LCM provider (default: $LCM_DEFAULT_URL or LCM's default);\n"
"                         keep ttl=0\n"
"  --mode expert|evaluate default expert\n"
"  --model FILE           policy tables: LCM-encoded learned_model_t bytes (as written\n"
"                         by memtirl-solve --model-out). Without it the first valid\n"
"                         LEARNED_MODEL message is used\n"
"  --experts FILE         expert behaviours file (config/experts.ini format); labels\n"
"                         then carry each behaviour's index in this file, matched by\n"
"                         name. Default: the model's own behaviour order\n"
"  --episodes N           expert: demonstrations to publish, 0..10^8 (default 10; 0 =\n"
"                         until SIGINT/SIGTERM)\n"
"  --steps N              expert: steps per demonstration (default 50, at most 1000)\n"
"  --min-steps N          expert: shortest segment published when the world breaks an\n"
"                         episode early (default 4); shorter ones are dropped\n"
"  --batches N            evaluate: simulator batches per behaviour, 1..100000 (default 3)\n"
"  --follow [N]           evaluate: after each table wait for a newer LEARNED_MODEL\n"
"                         (a learner in incremental mode publishes one per update)\n"
"                         and evaluate it too, the newest heard, until N models are\n"
"                         done (1..10^6; default: until SIGINT/SIGTERM); not with --model\n"
"  --seed N               seed of targets, behaviour switching and the simulator reset,\n"
"                         0..2^63-1 (default 1)\n"
"  --no-reset             expert: run in the simulator's current run instead of\n"
"                         resetting it with --seed first\n"
"  --sim-speed X          send SET_SPEED X, [0, 1000], after each reset (default: leave it)\n"
"  Timeouts below are seconds in [0.01, 1000000]. Against a simulator in lockstep\n"
"  (memtirl-sim --lockstep) the executor grants the simulated time it waits for,\n"
"  so the wall-clock ones only detect a lost simulator and never change a run.\n"
"  --result-timeout S     wall seconds to wait for an ARM_RESULT (default 60; in lockstep,\n"
"                         wall seconds in which the action's simulated time does not move)\n"
"  --world-timeout S      wall seconds to wait for a WORLD_STATE after a result or\n"
"                         for the arm to become idle (default 10)\n"
"  --sim-timeout S        wall seconds without WORLD_STATE before the simulator is\n"
"                         considered lost (default 3)\n"
"  --startup-timeout S    wall seconds to wait for the simulator at start (default 30)\n"
"  --recover-timeout S    wall seconds to wait for a lost simulator (default 60)\n"
"  --model-timeout S      wall seconds to wait for a LEARNED_MODEL (default 60)\n"
"  --idle-timeout S       seconds to wait for an onion to claim (default 120): simulated\n"
"                         seconds against a simulator in lockstep, else wall seconds\n"
"  --max-interruptions N  simulator losses or restarts tolerated, 0..1000000 (default 5)\n"
"  --max-failures N       consecutive failed actions before the segment ends and the\n"
"                         executor waits for the next batch, 1..1000000 (default 10)\n"
"  --demo-id-base N       first demo_id, 0..2^63-1 (default: wall-clock microseconds\n"
"                         at start)\n"
"  --verbose              log every demonstration, batch, failed command and error\n"
"                         (errors are otherwise printed at most once a second)\n"
MEMTIRL_BUS_OPTIONS_HELP
"  --help                 this text\n"
"\n"
"Channels:\n"
"  subscribes WORLD_STATE, ARM_RESULT, BATCH_RESULT, LEARNED_MODEL (without --model)\n"
"  publishes  ARM_COMMAND, SIM_CONTROL (reset, speed; step grants in lockstep),\n"
"             DEMONSTRATION,\n"
"             DEMONSTRATION_LABEL, SORT_OUTCOME, EXECUTOR_STATUS (1 Hz)\n"
"\n"
"Exit codes:\n"
"  0   finished, or stopped by SIGINT/SIGTERM\n"
"  64  bad command line (unknown option, malformed or out-of-range value;\n"
"      also a ttl above 0 without --multi-host)\n"
"  65  the --model file is not a valid learned_model_t\n"
"  66  the --model or --experts file cannot be read\n"
"  69  LCM could not be created, its UDP port bound, or a channel subscribed\n"
"  75  no valid LEARNED_MODEL within --model-timeout, or no WORLD_STATE within\n"
"      --startup-timeout\n"
"  78  the --experts file is invalid or lacks a behaviour of the model; no bus\n"
"      key given, or the key file was refused (docs/security.md)\n"
"  79  the simulator was lost beyond --recover-timeout, did not answer a reset, or\n"
"      was interrupted more than --max-interruptions times\n"
MT_EXIT_SEE_README "\n");
}
int exd_parse_options(int argc, char **argv, options_t *o)
{
    enum { O_MODEL = 256, O_EXPERTS, O_EPISODES, O_STEPS, O_MIN_STEPS, O_BATCHES, O_SEED,
           O_NO_RESET, O_SIM_SPEED, O_RESULT_TO, O_WORLD_TO, O_SIM_TO, O_STARTUP_TO,
           O_RECOVER_TO, O_MODEL_TO, O_IDLE_TO, O_MAX_INT, O_MAX_FAIL, O_DEMO_BASE, O_LCM, O_MODE,
           O_KEY, O_NOAUTH, O_MULTI, O_FOLLOW };
    static const struct option longopts[] = {
        {"help", no_argument, NULL, 'h'},
        {"verbose", no_argument, NULL, 'v'},
        {"lcm-url", required_argument, NULL, O_LCM},
        {"mode", required_argument, NULL, O_MODE},
        {"model", required_argument, NULL, O_MODEL},
        {"experts", required_argument, NULL, O_EXPERTS},
        {"episodes", required_argument, NULL, O_EPISODES},
        {"steps", required_argument, NULL, O_STEPS},
        {"min-steps", required_argument, NULL, O_MIN_STEPS},
        {"batches", required_argument, NULL, O_BATCHES},
        {"seed", required_argument, NULL, O_SEED},
        {"no-reset", no_argument, NULL, O_NO_RESET},
        {"sim-speed", required_argument, NULL, O_SIM_SPEED},
        {"result-timeout", required_argument, NULL, O_RESULT_TO},
        {"world-timeout", required_argument, NULL, O_WORLD_TO},
        {"sim-timeout", required_argument, NULL, O_SIM_TO},
        {"startup-timeout", required_argument, NULL, O_STARTUP_TO},
        {"recover-timeout", required_argument, NULL, O_RECOVER_TO},
        {"model-timeout", required_argument, NULL, O_MODEL_TO},
        {"idle-timeout", required_argument, NULL, O_IDLE_TO},
        {"max-interruptions", required_argument, NULL, O_MAX_INT},
        {"max-failures", required_argument, NULL, O_MAX_FAIL},
        {"demo-id-base", required_argument, NULL, O_DEMO_BASE},
        {"key-file", required_argument, NULL, O_KEY},
        {"no-auth", no_argument, NULL, O_NOAUTH},
        {"multi-host", no_argument, NULL, O_MULTI},
        {"follow", optional_argument, NULL, O_FOLLOW},
        {NULL, 0, NULL, 0}};
    int c, bad = 0, li = -1;
    while ((c = getopt_long(argc, argv, "hv", longopts, &li)) != -1) {
        const char *a = optarg;
        char n[40]; /* the option as written, for the error message */
        snprintf(n, sizeof n, "--%s", li >= 0 ? longopts[li].name : "?");
        li = -1;
        switch (c) {
        case 'h': exd_usage(stdout); exit(MT_EXIT_OK);
        case 'v': o->verbose = 1; break;
        case O_LCM: o->lcm_url = a; break;
        case O_MODE:
            if (!strcmp(a, "expert"))
                o->mode = MEMTIRL_EXECUTOR_STATUS_T_MODE_EXPERT;
            else if (!strcmp(a, "evaluate"))
                o->mode = MEMTIRL_EXECUTOR_STATUS_T_MODE_EVALUATE;
            else
                bad = fprintf(stderr, "memtirl-executor: --mode is expert or evaluate\n");
            break;
        case O_MODEL: o->model_file = a; break;
        case O_KEY: o->key_file = a; break;
        case O_NOAUTH: o->no_auth = 1; break;
        case O_MULTI: o->multi_host = 1; break;
        case O_FOLLOW:
            o->follow_models = 0;
            // getopt attaches an optional argument only as --follow=N; the help's
            // "--follow N" form is taken here when the next word is a number.
            if (!a && optind < argc && argv[optind][0] >= '0' && argv[optind][0] <= '9')
                a = argv[optind++];
            if (a)
                bad |= mt_opt_int(PROG, n, a, 1, 1000000, &o->follow_models);
            break;
        case O_EXPERTS: o->experts_file = a; break;
        case O_EPISODES: bad |= mt_opt_int(PROG, n, a, 0, 100000000, &o->episodes); break;
        case O_STEPS: bad |= mt_opt_int(PROG, n, a, 1, EX_MAX_STEPS, &o->steps); break;
        case O_MIN_STEPS: bad |= mt_opt_int(PROG, n, a, 1, EX_MAX_STEPS, &o->min_steps); break;
        case O_BATCHES: bad |= mt_opt_int(PROG, n, a, 1, 100000, &o->batches); break;
        /* SIM_CONTROL carries the seed as int64 and the simulator refuses negative ones. */
        case O_SEED: bad |= mt_opt_uint64(PROG, n, a, 0, INT64_MAX, &o->seed); break;
        case O_NO_RESET: o->reset_expert = 0; break;
        case O_SIM_SPEED: bad |= mt_opt_double(PROG, n, a, 0.0, 1000.0, 0, &o->sim_speed); break;
        case O_RESULT_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->result_timeout); break;
        case O_WORLD_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->world_timeout); break;
        case O_SIM_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->sim_timeout); break;
        case O_STARTUP_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->startup_timeout); break;
        case O_RECOVER_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->recover_timeout); break;
        case O_MODEL_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->model_timeout); break;
        case O_IDLE_TO: bad |= mt_opt_double(PROG, n, a, 0.01, MAX_TIMEOUT_S, 0, &o->idle_timeout); break;
        case O_MAX_INT: bad |= mt_opt_int(PROG, n, a, 0, 1000000, &o->max_interruptions); break;
        case O_MAX_FAIL: bad |= mt_opt_int(PROG, n, a, 1, 1000000, &o->max_failures); break;
        case O_DEMO_BASE: bad |= mt_opt_int64(PROG, n, a, 0, INT64_MAX, &o->demo_id_base); break;
        default: exd_usage(stderr); return -1;
        }
        if (bad)
            return -1; /* the message is printed */
    }
    if (optind < argc) {
        fprintf(stderr, "memtirl-executor: unexpected argument '%s'\n", argv[optind]);
        return -1;
    }
    if (o->min_steps > o->steps)
        o->min_steps = o->steps;
    if (o->follow_models >= 0 && (o->mode != MEMTIRL_EXECUTOR_STATUS_T_MODE_EVALUATE || o->model_file)) {
        fprintf(stderr, "memtirl-executor: --follow needs --mode evaluate and no --model\n");
        return -1;
    }
    return 0;
}

/* Labels carry the index of each behaviour in the experts file. Returns 0
 * or an exit code. */
int exd_match_experts(executor_t *st)
{
    for (int b = 0; b < st->model.num_behaviours; ++b)
        st->behaviour_index[b] = b;
    if (!st->opt.experts_file)
        return 0;
    if (mt_input_readable(PROG, "--experts", st->opt.experts_file) != MT_EXIT_OK)
        return MT_EXIT_NOINPUT;
    om_behaviour_set_t set;
    char err[256];
    if (om_behaviours_load(st->opt.experts_file, &set, err, sizeof err) != 0) {
        fprintf(stderr, "memtirl-executor: %s\n", err);
        return MT_EXIT_CONFIG;
    }
    for (int b = 0; b < st->model.num_behaviours; ++b) {
        int found = -1;
        for (int k = 0; k < set.count; ++k)
            if (!strcmp(set.items[k].name, st->model.behaviours[b].name))
                found = k;
        if (found < 0) {
            fprintf(stderr, "memtirl-executor: model behaviour '%s' is not in %s\n",
                    st->model.behaviours[b].name, st->opt.experts_file);
            return MT_EXIT_CONFIG;
        }
        st->behaviour_index[b] = found;
    }
    return 0;
}

