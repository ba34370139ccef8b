/* executor-probe: the test side of the executor's integration tests.
 *
 *   executor-probe wait CHANNEL TIMEOUT
 *       exits 0 at the first message on CHANNEL, 1 after TIMEOUT seconds
 *   executor-probe demos N TIMEOUT
 *       collects N DEMONSTRATION messages and their DEMONSTRATION_LABELs;
 *       checks each is a trajectory the MDP allows (om_trajectory_check) and
 *       is labelled; prints one summary line; exit 0 only if all hold
 *   executor-probe bad-models
 *       publishes malformed LEARNED_MODELs (wrong state count, NaN weight,
 *       unknown action, too many behaviours, truncated bytes, garbage), 1.2 s
 *       apart so that each rejection is logged, then one valid model with
 *       model_id 777; then waits for an EXECUTOR_STATUS that shows model 777
 *       and prints its models_rejected; exit 0 if it is at least 6
 *   executor-probe outcomes N TIMEOUT
 *       prints "NAME TP FP FN TN" for each of N SORT_OUTCOME messages
 *   executor-probe spoil-model IN OUT
 *       copies the model file IN to OUT with behaviour 0's table replaced by
 *       an action that is not admissible, in every state that has one
 *   executor-probe status FIELD TIMEOUT
 *       prints FIELD (sim_restarts, demonstrations_published, models_rejected,
 *       unmodelled_transitions) of the next EXECUTOR_STATUS
 *
 * LCM comes from LCM_DEFAULT_URL (each test sets its own port, ttl=0). */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "memtirl/onion_mdp.h"
#include "memtirl/trajectory.h"
#include "memtirl_demonstration_label_t.h"
#include "memtirl_demonstration_t.h"
#include "memtirl/bus_lcm.h"
#include "memtirl_executor_status_t.h"
#include "memtirl_learned_model_t.h"
#include "memtirl_sort_outcome_t.h"
#include "memtirl/wire_check.h"

#define MAX_DEMOS 1000


typedef struct probe {
    lcm_t *lcm;
    memtirl_bus_auth_t *auth; /* $MEMTIRL_KEY_FILE, like the processes under test */
    int got_any;
    int ndemos, nvalid, nlabels, nlabel_matched;
    int64_t ids[MAX_DEMOS];
    int label_of[MAX_DEMOS];
    int steps_total;
    int behaviour_count[16];
    int have_status;
    memtirl_executor_status_t status; /* scalar fields only */
} probe_t;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec / 1e9;
}

static int pump(probe_t *p, double seconds)
{
    double end = now_s() + seconds;
    int fd = lcm_get_fileno(p->lcm);
    while (now_s() < end) {
        struct pollfd pf = {.fd = fd, .events = POLLIN};
        if (poll(&pf, 1, 50) > 0)
            lcm_handle(p->lcm);
    }
    return 0;
}

static void on_any(const lcm_recv_buf_t *rbuf, const char *ch, void *user)
{
    (void)rbuf;
    (void)ch;
    ((probe_t *)user)->got_any = 1;
}

static void on_demo(const lcm_recv_buf_t *rbuf, const char *ch, const memtirl_demonstration_t *d,
                    void *user)
{
    probe_t *p = user;
    (void)rbuf;
    (void)ch;
    if (p->ndemos >= MAX_DEMOS)
        return;
    int ok = d->mdp_num_states == OM_NUM_STATES && d->num_states == d->num_actions + 1 &&
             d->num_actions >= 1 && d->num_actions <= MEMTIRL_DEMONSTRATION_T_MAX_STEPS;
    if (ok) {
        int32_t states[MEMTIRL_DEMONSTRATION_T_MAX_STEPS + 1], actions[MEMTIRL_DEMONSTRATION_T_MAX_STEPS];
        for (int i = 0; i < d->num_states; ++i)
            states[i] = d->states[i];
        for (int i = 0; i < d->num_actions; ++i)
            actions[i] = d->actions[i];
        int bad = om_trajectory_check(states, actions, d->num_actions);
        if (bad != 0) {
            ok = 0;
            fprintf(stderr, "demo %" PRId64 ": step %d is not an MDP transition\n", d->demo_id, bad);
        }
    }
    p->nvalid += ok;
    p->steps_total += d->num_actions;
    p->ids[p->ndemos] = d->demo_id;
    p->label_of[p->ndemos] = -1;
    p->ndemos++;
}

static void on_label(const lcm_recv_buf_t *rbuf, const char *ch,
                     const memtirl_demonstration_label_t *l, void *user)
{
    probe_t *p = user;
    (void)rbuf;
    (void)ch;
    p->nlabels++;
    for (int i = 0; i < p->ndemos; ++i)
        if (p->ids[i] == l->demo_id && p->label_of[i] < 0) {
            p->label_of[i] = l->behaviour;
            p->nlabel_matched++;
            if (l->behaviour >= 0 && l->behaviour < 16)
                p->behaviour_count[l->behaviour]++;
        }
}

static int g_outcomes;

static void on_outcome(const lcm_recv_buf_t *rbuf, const char *ch, const memtirl_sort_outcome_t *o,
                       void *user)
{
    (void)rbuf;
    (void)ch;
    (void)user;
    printf("%s %d %d %d %d\n", o->behaviour_name, o->tp, o->fp, o->fn, o->tn);
    fflush(stdout);
    g_outcomes++;
}

static void on_status(const lcm_recv_buf_t *rbuf, const char *ch, const memtirl_executor_status_t *s,
                      void *user)
{
    probe_t *p = user;
    (void)rbuf;
    (void)ch;
    p->status = *s;
    p->status.last_error = NULL;
    p->have_status = 1;
}

/* A model every field of which is valid: first admissible action per state. */
static void publish_model(probe_t *p, int kind)
{
    enum { NB = 2 };
    int8_t policy[NB][OM_NUM_STATES + 10];
    double weights[NB][OM_NUM_FEATURES];
    memtirl_learned_behaviour_t b[17];
    memset(b, 0, sizeof b);
    for (int k = 0; k < NB; ++k) {
        for (int s = 0; s < OM_NUM_STATES + 10; ++s) {
            int adm[OM_NUM_ACTIONS];
            int n = s < OM_NUM_STATES ? om_admissible_actions(s, adm) : 0;
            policy[k][s] = (int8_t)(n > 0 ? adm[0] : -1);
        }
        for (int f = 0; f < OM_NUM_FEATURES; ++f)
            weights[k][f] = 0.1;
    }
    for (int k = 0; k < 17; ++k) {
        b[k].name = (char *)"probe";
        b[k].num_features = OM_NUM_FEATURES;
        b[k].weights = weights[k % NB];
        b[k].mixture_weight = 0.5;
        b[k].num_states = OM_NUM_STATES;
        b[k].policy = policy[k % NB];
    }
    memtirl_learned_model_t m;
    memset(&m, 0, sizeof m);
    m.model_id = 100 + kind;
    m.method = (char *)"probe";
    m.error = (char *)"";
    m.num_behaviours = NB;
    m.behaviours = b;
    const char *what = "valid";
    switch (kind) {
    case 0: what = "wrong state count"; b[1].num_states = 100; break;
    case 1: what = "NaN weight"; weights[0][2] = NAN; break;
    case 2: what = "unknown action"; policy[1][40] = 9; break;
    case 3: what = "too many behaviours"; m.num_behaviours = 17; break;
    case 4: what = "truncated"; break;
    case 5: what = "garbage"; break;
    default: m.model_id = 777; break;
    }
    int size = memtirl_learned_model_t_encoded_size(&m);
    unsigned char *buf = malloc((size_t)size);
    memtirl_learned_model_t_encode(buf, 0, size, &m);
    if (kind == 4)
        size /= 2;
    if (kind == 5)
        for (int i = 8; i < size; ++i)
            buf[i] = (unsigned char)(i * 37 + 11);
    /* Signed: these must reach the executor's own checks. */
    memtirl_bus_auth_publish(p->auth, p->lcm, "LEARNED_MODEL", buf, (size_t)size);
    free(buf);
    fprintf(stderr, "probe: published %s model\n", what);
}

/* The probe's receive gate: the generated wire check before LCM's decoder
 * (which trusts length fields), then the typed handler. */
#define PROBE_CHECKED(type, handler)                                                      \
    static void checked_##handler(const lcm_recv_buf_t *rbuf, const char *ch, void *user) \
    {                                                                                     \
        memtirl_wire_error_t err;                                                         \
        memtirl_##type m;                                                                 \
        if (memtirl_wire_check_##type(rbuf->data, rbuf->data_size, &err) != MEMTIRL_WIRE_OK || \
            err.empty_byte_array ||                                                       \
            memtirl_##type##_decode(rbuf->data, 0, (int)rbuf->data_size, &m) < 0) {         \
            fprintf(stderr, "probe: malformed %s dropped\\n", ch);                         \
            return;                                                                       \
        }                                                                                 \
        handler(rbuf, ch, &m, user);                                                      \
        memtirl_##type##_decode_cleanup(&m);                                              \
    }
PROBE_CHECKED(demonstration_t, on_demo)
PROBE_CHECKED(demonstration_label_t, on_label)
PROBE_CHECKED(executor_status_t, on_status)
PROBE_CHECKED(sort_outcome_t, on_outcome)

static probe_t *g_probe;
/* Every exit path of main returns directly; LeakSanitizer wants the key freed. */
static void destroy_auth(void)
{
    if (g_probe)
        memtirl_bus_auth_destroy(g_probe->auth);
}

/* wait the first message on CHANNEL within TIMEOUT */
static int probe_wait(probe_t *p, char **argv)
{
    lcm_subscription_t *sub = memtirl_bus_subscribe(p->auth, p->lcm, argv[2], on_any, p);
    double end = now_s() + atof(argv[3]);
    while (!p->got_any && now_s() < end)
        pump(p, 0.05);
    lcm_unsubscribe(p->lcm, sub);
    lcm_destroy(p->lcm);
    return p->got_any ? 0 : 1;
}

/* demos N labelled, admissible demonstrations within TIMEOUT */
static int probe_demos(probe_t *p, char **argv)
{
    int want = atoi(argv[2]);
    lcm_subscription_t *s1 =
        memtirl_bus_subscribe(p->auth, p->lcm, "DEMONSTRATION", checked_on_demo, p);
    lcm_subscription_t *s2 =
        memtirl_bus_subscribe(p->auth, p->lcm, "DEMONSTRATION_LABEL", checked_on_label, p);
    double end = now_s() + atof(argv[3]);
    while ((p->ndemos < want || p->nlabel_matched < p->ndemos) && now_s() < end)
        pump(p, 0.1);
    printf("demos %d valid %d labelled %d steps %d behaviours", p->ndemos, p->nvalid,
           p->nlabel_matched, p->steps_total);
    for (int k = 0; k < 16; ++k)
        if (p->behaviour_count[k])
            printf(" %d:%d", k, p->behaviour_count[k]);
    printf("\n");
    lcm_unsubscribe(p->lcm, s1);
    lcm_unsubscribe(p->lcm, s2);
    lcm_destroy(p->lcm);
    return p->ndemos >= want && p->nvalid == p->ndemos && p->nlabel_matched == p->ndemos ? 0 : 1;
}

/* bad-models malformed models refused, counted by reason; the valid one taken */
static int probe_bad_models(probe_t *p, char **argv)
{
    (void)argv;
    lcm_subscription_t *sub =
        memtirl_bus_subscribe(p->auth, p->lcm, "EXECUTOR_STATUS", checked_on_status, p);
    for (int kind = 0; kind <= 6; ++kind) {
        publish_model(p, kind);
        pump(p, 1.2);
    }
    p->have_status = 0;
    double end = now_s() + 5;
    while ((!p->have_status || p->status.model_id != 777) && now_s() < end)
        pump(p, 0.1);
    lcm_unsubscribe(p->lcm, sub);
    lcm_destroy(p->lcm);
    if (!p->have_status) {
        printf("no EXECUTOR_STATUS\n");
        return 1;
    }
    const int64_t *w = p->status.wire_rejected;
    printf("model_id %" PRId64 " models_rejected %" PRId64 " wire: short %" PRId64
           " size_field %" PRId64 " string %" PRId64 "\n",
           p->status.model_id, p->status.models_rejected, w[MEMTIRL_WIRE_SHORT - 1],
           w[MEMTIRL_WIRE_SIZE_FIELD - 1], w[MEMTIRL_WIRE_STRING - 1]);
    /* too many behaviours, truncated, garbage behind a real fingerprint: counted by reason */
    return p->status.model_id == 777 && p->status.models_rejected >= 6 &&
                   w[MEMTIRL_WIRE_SHORT - 1] >= 1 && w[MEMTIRL_WIRE_SIZE_FIELD - 1] >= 1 &&
                   w[MEMTIRL_WIRE_SHORT - 1] + w[MEMTIRL_WIRE_SIZE_FIELD - 1] +
                           w[MEMTIRL_WIRE_STRING - 1] + w[MEMTIRL_WIRE_FINGERPRINT - 1] +
                           w[MEMTIRL_WIRE_TRAILING - 1] + w[MEMTIRL_WIRE_OVERSIZE - 1] >= 3
               ? 0
               : 1;
}

/* outcomes N SORT_OUTCOMEs within TIMEOUT */
static int probe_outcomes(probe_t *p, char **argv)
{
    lcm_subscription_t *sub =
        memtirl_bus_subscribe(p->auth, p->lcm, "SORT_OUTCOME", checked_on_outcome, p);
    double end = now_s() + atof(argv[3]);
    while (g_outcomes < atoi(argv[2]) && now_s() < end)
        pump(p, 0.1);
    lcm_unsubscribe(p->lcm, sub);
    lcm_destroy(p->lcm);
    return g_outcomes >= atoi(argv[2]) ? 0 : 1;
}

/* spoil-model IN copied to OUT with inadmissible actions in behaviour 0 */
static int probe_spoil_model(probe_t *p, char **argv)
{
    lcm_destroy(p->lcm);
    static unsigned char buf[1 << 20];
    FILE *f = fopen(argv[2], "rb");
    if (!f)
        return 2;
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    memtirl_learned_model_t m;
    memtirl_wire_error_t err;
    if (memtirl_wire_check_learned_model_t(buf, n, &err) != MEMTIRL_WIRE_OK || err.empty_byte_array ||
        memtirl_learned_model_t_decode(buf, 0, (int)n, &m) < 0 || m.num_behaviours < 1)
        return 2;
    int spoiled = 0;
    for (int s = 0; s < m.behaviours[0].num_states && s < OM_NUM_STATES; ++s)
        for (int a = 0; a < OM_NUM_ACTIONS; ++a)
            if (!om_action_admissible(s, a)) {
                m.behaviours[0].policy[s] = (int8_t)a;
                spoiled++;
                break;
            }
    int size = memtirl_learned_model_t_encoded_size(&m);
    unsigned char *out = malloc((size_t)size);
    memtirl_learned_model_t_encode(out, 0, size, &m);
    memtirl_learned_model_t_decode_cleanup(&m);
    f = fopen(argv[3], "wb");
    int ok = f && fwrite(out, 1, (size_t)size, f) == (size_t)size;
    if (f)
        fclose(f);
    free(out);
    printf("spoiled %d states\n", spoiled);
    return ok ? 0 : 2;
}

/* status one field of the next EXECUTOR_STATUS */
static int probe_status(probe_t *p, char **argv)
{
    lcm_subscription_t *sub =
        memtirl_bus_subscribe(p->auth, p->lcm, "EXECUTOR_STATUS", checked_on_status, p);
    double end = now_s() + atof(argv[3]);
    while (!p->have_status && now_s() < end)
        pump(p, 0.1);
    lcm_unsubscribe(p->lcm, sub);
    lcm_destroy(p->lcm);
    if (!p->have_status)
        return 1;
    const memtirl_executor_status_t *s = &p->status;
    const char *f = argv[2];
    int64_t v = !strcmp(f, "sim_restarts")               ? s->sim_restarts
                : !strcmp(f, "demonstrations_published") ? s->demonstrations_published
                : !strcmp(f, "models_rejected")          ? s->models_rejected
                : !strcmp(f, "unmodelled_transitions")   ? s->unmodelled_transitions
                : !strcmp(f, "commands_sent")            ? s->commands_sent
                : !strcmp(f, "model_id")                 ? s->model_id
                : !strcmp(f, "auth_accepted")            ? s->auth_accepted
                : !strcmp(f, "auth_unsigned")            ? s->auth_unsigned
                : !strcmp(f, "auth_bad_mac")             ? s->auth_bad_mac
                : !strcmp(f, "auth_replayed")            ? s->auth_replayed
                                                         : -1;
    printf("%" PRId64 "\n", v);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: executor-probe wait|demos|bad-models|status ...\n");
        return 2;
    }
    static probe_t p;
    g_probe = &p;
    char berr[512];
    p.auth = memtirl_bus_auth_from_options(NULL, 0, berr, sizeof berr);
    atexit(destroy_auth);
    if (!p.auth) {
        fprintf(stderr, "executor-probe: %s\n", berr);
        return 2;
    }
    p.lcm = lcm_create(NULL);
    if (!p.lcm)
        return 2;
    const char *cmd = argv[1];
    if (!strcmp(cmd, "wait") && argc == 4)
        return probe_wait(&p, argv);
    if (!strcmp(cmd, "demos") && argc == 4)
        return probe_demos(&p, argv);
    if (!strcmp(cmd, "bad-models") && argc == 2)
        return probe_bad_models(&p, argv);
    if (!strcmp(cmd, "outcomes") && argc == 4)
        return probe_outcomes(&p, argv);
    if (!strcmp(cmd, "spoil-model") && argc == 4)
        return probe_spoil_model(&p, argv);
    if (!strcmp(cmd, "status") && argc == 4)
        return probe_status(&p, argv);
    fprintf(stderr, "executor-probe: bad arguments\n");
    lcm_destroy(p.lcm);
    return 2;
}
