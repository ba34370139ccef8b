/* The onion-sorting MDP: state encoding, admissible actions, outcome
 * distributions and features. The tables are derived on first principles at
 * each call (126 states, 7 actions: cheaper to recompute than to cache, and it
 * keeps the library free of global state). */
#include "memtirl/onion_mdp.h"

#include <stdio.h>
#include <string.h>

static int onion_gripper_consistent(int onion, int gripper)
{
    /* A held onion is where the gripper is: in front means gripper in front,
     * at home means gripper at home. */
    if (onion == OM_ONION_IN_FRONT)
        return gripper == OM_GRIPPER_IN_FRONT;
    if (onion == OM_ONION_HOME)
        return gripper == OM_GRIPPER_HOME;
    return 1;
}

static int factors_in_range(const om_state_t *f)
{
    return f->onion >= 0 && f->onion < OM_NUM_ONION_LOCATIONS && f->prediction >= 0 &&
           f->prediction < OM_NUM_PREDICTIONS && f->gripper >= 0 &&
           f->gripper < OM_NUM_GRIPPER_LOCATIONS && f->list >= 0 && f->list < OM_NUM_LIST_STATUSES;
}

/* Number of valid states whose onion factor is below @p onion. Each free onion
 * location has 3*4*3 = 36 states, each held one 3*1*3 = 9. */
static int states_before_onion(int onion)
{
    static const int per_onion[OM_NUM_ONION_LOCATIONS] = {36, 9, 36, 9, 36};
    int n = 0;
    for (int o = 0; o < onion; ++o)
        n += per_onion[o];
    return n;
}

static int is_held(int onion)
{
    return onion == OM_ONION_IN_FRONT || onion == OM_ONION_HOME;
}

int om_state_encode(const om_state_t *f)
{
    if (!f || !factors_in_range(f) || !onion_gripper_consistent(f->onion, f->gripper))
        return -1;
    int base = states_before_onion(f->onion);
    if (is_held(f->onion))
        return base + f->prediction * OM_NUM_LIST_STATUSES + f->list;
    return base + (f->prediction * OM_NUM_GRIPPER_LOCATIONS + f->gripper) * OM_NUM_LIST_STATUSES +
           f->list;
}

int om_state_decode(int s, om_state_t *f)
{
    if (s < 0 || s >= OM_NUM_STATES || !f)
        return -1;
    int onion = OM_NUM_ONION_LOCATIONS - 1;
    while (states_before_onion(onion) > s)
        --onion;
    int r = s - states_before_onion(onion);
    f->onion = onion;
    f->list = r % OM_NUM_LIST_STATUSES;
    r /= OM_NUM_LIST_STATUSES;
    if (is_held(onion)) {
        f->prediction = r;
        f->gripper = onion == OM_ONION_IN_FRONT ? OM_GRIPPER_IN_FRONT : OM_GRIPPER_HOME;
    } else {
        f->gripper = r % OM_NUM_GRIPPER_LOCATIONS;
        f->prediction = r / OM_NUM_GRIPPER_LOCATIONS;
    }
    return 0;
}

/* A roll produced a list (possibly emptied since): list actions apply. */
static int has_list(int list)
{
    return list == OM_LIST_EMPTY || list == OM_LIST_NOT_EMPTY;
}

int om_action_admissible(int s, int a)
{
    om_state_t f;
    if (om_state_decode(s, &f) != 0 || a < 0 || a >= OM_NUM_ACTIONS)
        return 0;
    if (is_held(f.onion)) {
        if (has_list(f.list))
            return a == OM_ACT_PLACE_IN_BIN;
        if (f.onion == OM_ONION_IN_FRONT)
            return a == OM_ACT_PLACE_ON_CONVEYOR || a == OM_ACT_PLACE_IN_BIN;
        return a == OM_ACT_INSPECT_AFTER_PICKING || a == OM_ACT_PLACE_IN_BIN;
    }
    if (f.onion == OM_ONION_IN_BIN) {
        if (has_list(f.list))
            return a == OM_ACT_CLAIM_NEXT_IN_LIST;
        return a == OM_ACT_CLAIM_NEW_ONION || a == OM_ACT_INSPECT_WITHOUT_PICKING;
    }
    /* on the conveyor, fresh or placed back */
    if (has_list(f.list))
        return a == OM_ACT_PICK || a == OM_ACT_CLAIM_NEXT_IN_LIST;
    return a == OM_ACT_PICK || a == OM_ACT_CLAIM_NEW_ONION || a == OM_ACT_INSPECT_WITHOUT_PICKING;
}

int om_admissible_actions(int s, int out[OM_NUM_ACTIONS])
{
    if (s < 0 || s >= OM_NUM_STATES)
        return -1;
    int n = 0;
    for (int a = 0; a < OM_NUM_ACTIONS; ++a)
        if (om_action_admissible(s, a))
            out[n++] = a;
    return n;
}

/* Adds probability mass to an outcome list, merging equal next states so that
 * every next state appears once. */
static void add_outcome(om_outcome_t *out, int *n, const om_state_t *f, double p)
{
    int s = om_state_encode(f);
    for (int i = 0; i < *n; ++i) {
        if (out[i].next_state == s) {
            out[i].prob += p;
            return;
        }
    }
    out[*n].next_state = s;
    out[*n].prob = p;
    ++*n;
}

void om_params_default(om_params_t *p)
{
    for (int a = 0; a < OM_NUM_ACTIONS; ++a)
        p->fail[a] = 1.0 - OM_P_SUCCESS;
}

int om_params_read(const char *path, om_params_t *p, char *err, unsigned long errlen)
{
    om_params_default(p);
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open", path);
        return -1;
    }
    char line[256];
    int lineno = 0, rc = 0;
    while (rc == 0 && fgets(line, sizeof line, f)) {
        ++lineno;
        char *c = strchr(line, '#');
        if (c)
            *c = 0;
        char name[64];
        double prob;
        long tries;
        char extra;
        int n = sscanf(line, " %63s %lf %ld %c", name, &prob, &tries, &extra);
        if (n == EOF)
            continue; /* blank or comment */
        int a = n >= 1 ? om_action_from_name(name) : -1;
        if (n < 2 || n > 3 || a < 0 || !(prob >= 0.0 && prob <= 1.0)) {
            snprintf(err, errlen, "%s:%d: expected 'ActionName probability [tries]' with a known action and "
                                  "a probability in [0, 1]", path, lineno);
            rc = -1;
            break;
        }
        p->fail[a] = prob < OM_FAIL_MIN ? OM_FAIL_MIN : (prob > OM_FAIL_MAX ? OM_FAIL_MAX : prob);
    }
    if (rc == 0 && ferror(f)) {
        snprintf(err, errlen, "%s: read error", path);
        rc = -1;
    }
    fclose(f);
    return rc;
}

int om_transition(int s, int a, om_outcome_t out[OM_MAX_OUTCOMES])
{
    return om_transition_with(NULL, s, a, out);
}

int om_transition_with(const om_params_t *p, int s, int a, om_outcome_t out[OM_MAX_OUTCOMES])
{
    om_state_t f;
    if (!om_action_admissible(s, a) || om_state_decode(s, &f) != 0)
        return -1;
    const double ok = p ? 1.0 - p->fail[a] : OM_P_SUCCESS;
    int n = 0;
    om_state_t g = f;
    switch (a) {
    case OM_ACT_PICK:
        g.onion = OM_ONION_HOME;
        g.gripper = OM_GRIPPER_HOME;
        add_outcome(out, &n, &g, ok);
        break;
    case OM_ACT_INSPECT_AFTER_PICKING:
        g.onion = OM_ONION_IN_FRONT;
        g.gripper = OM_GRIPPER_IN_FRONT;
        if (f.prediction == OM_PRED_UNKNOWN) {
            g.prediction = OM_PRED_BLEMISHED;
            add_outcome(out, &n, &g, ok * OM_P_INSPECT_BLEMISHED);
            g.prediction = OM_PRED_UNBLEMISHED;
            add_outcome(out, &n, &g, ok * (1.0 - OM_P_INSPECT_BLEMISHED));
        } else {
            add_outcome(out, &n, &g, ok);
        }
        break;
    case OM_ACT_INSPECT_WITHOUT_PICKING:
        g.onion = OM_ONION_CONVEYOR;
        g.prediction = OM_PRED_BLEMISHED;
        g.list = OM_LIST_NOT_EMPTY;
        add_outcome(out, &n, &g, ok * (1.0 - OM_P_ROLL_FINDS_NONE));
        g.prediction = OM_PRED_UNKNOWN;
        g.list = OM_LIST_EMPTY;
        add_outcome(out, &n, &g, ok * OM_P_ROLL_FINDS_NONE);
        break;
    case OM_ACT_PLACE_ON_CONVEYOR:
        g.onion = OM_ONION_PLACED;
        g.gripper = OM_GRIPPER_CONVEYOR;
        add_outcome(out, &n, &g, ok);
        break;
    case OM_ACT_PLACE_IN_BIN:
        g.onion = OM_ONION_IN_BIN;
        g.gripper = OM_GRIPPER_BIN;
        if (f.list == OM_LIST_NOT_EMPTY) {
            add_outcome(out, &n, &g, ok * OM_P_LIST_STAYS);
            g.list = OM_LIST_EMPTY;
            add_outcome(out, &n, &g, ok * (1.0 - OM_P_LIST_STAYS));
        } else {
            add_outcome(out, &n, &g, ok);
        }
        break;
    case OM_ACT_CLAIM_NEW_ONION:
        g.onion = OM_ONION_CONVEYOR;
        g.prediction = OM_PRED_UNKNOWN;
        add_outcome(out, &n, &g, ok);
        break;
    case OM_ACT_CLAIM_NEXT_IN_LIST:
        g.onion = OM_ONION_CONVEYOR;
        if (f.list == OM_LIST_NOT_EMPTY) {
            g.prediction = OM_PRED_BLEMISHED;
        } else {
            g.prediction = OM_PRED_UNKNOWN;
            g.list = OM_LIST_UNAVAILABLE;
        }
        add_outcome(out, &n, &g, ok);
        break;
    default:
        return -1;
    }
    add_outcome(out, &n, &f, 1.0 - ok);
    return n;
}

double om_transition_prob(int s, int a, int s_next)
{
    om_outcome_t out[OM_MAX_OUTCOMES];
    int n = om_transition(s, a, out);
    for (int i = 0; i < n; ++i)
        if (out[i].next_state == s_next)
            return out[i].prob;
    return 0.0;
}

int om_features(int s, int a, int s_next, double phi[OM_NUM_FEATURES])
{
    om_state_t f, g;
    if (om_state_decode(s, &f) != 0 || om_state_decode(s_next, &g) != 0 || a < 0 ||
        a >= OM_NUM_ACTIONS)
        return -1;
    memset(phi, 0, sizeof(double) * OM_NUM_FEATURES);
    /* A failed action (s' == s) earns only the no-op feature: the placement
     * and inspection features describe what actually happened. */
    if (s_next == s) {
        phi[OM_F_NO_OP] = 1.0;
        return 0;
    }
    if (a == OM_ACT_PLACE_ON_CONVEYOR && g.onion == OM_ONION_PLACED) {
        if (g.prediction == OM_PRED_UNBLEMISHED)
            phi[OM_F_GOOD_ON_CONVEYOR] = 1.0;
        else if (g.prediction == OM_PRED_BLEMISHED)
            phi[OM_F_BLEMISHED_ON_CONVEYOR] = 1.0;
    }
    if (a == OM_ACT_PLACE_IN_BIN && g.onion == OM_ONION_IN_BIN) {
        if (g.prediction == OM_PRED_UNBLEMISHED)
            phi[OM_F_GOOD_IN_BIN] = 1.0;
        else if (g.prediction == OM_PRED_BLEMISHED)
            phi[OM_F_BLEMISHED_IN_BIN] = 1.0;
    }
    /* Only a close inspection counts as inspecting the onion: a roll's
     * predictions are rewarded by MakeMultiplePredictions instead. */
    if (a == OM_ACT_INSPECT_AFTER_PICKING && f.prediction == OM_PRED_UNKNOWN &&
        g.prediction != OM_PRED_UNKNOWN)
        phi[OM_F_INSPECT_NEW_ONION] = 1.0;
    if (a == OM_ACT_INSPECT_WITHOUT_PICKING && g.list != OM_LIST_UNAVAILABLE)
        phi[OM_F_MAKE_MULTIPLE_PREDICTIONS] = 1.0;
    if (a == OM_ACT_PICK && f.onion == OM_ONION_PLACED)
        phi[OM_F_PICK_ALREADY_PLACED] = 1.0;
    return 0;
}

static const char *const action_names[OM_NUM_ACTIONS] = {
    "InspectAfterPicking", "InspectWithoutPicking", "Pick",           "PlaceOnConveyor",
    "PlaceInBin",          "ClaimNewOnion",         "ClaimNextInList"};
static const char *const feature_names[OM_NUM_FEATURES] = {
    "GoodOnConveyor", "BlemishedOnConveyor", "GoodInBin",
    "BlemishedInBin", "NoOp",                "InspectNewOnion",
    "MakeMultiplePredictions", "PickAlreadyPlaced"};
static const char *const onion_names[OM_NUM_ONION_LOCATIONS] = {"conveyor", "in-front", "bin",
                                                                 "home", "placed"};
static const char *const prediction_names[OM_NUM_PREDICTIONS] = {"blemished", "unblemished",
                                                                  "unknown"};
static const char *const gripper_names[OM_NUM_GRIPPER_LOCATIONS] = {"conveyor", "in-front", "bin",
                                                                     "home"};
static const char *const list_names[OM_NUM_LIST_STATUSES] = {"empty", "not-empty", "unavailable"};
static const char *const start_names[OM_NUM_START_MODES] = {"single", "conveyor-empty-list",
                                                             "conveyor", "uniform"};

#define NAME_OR_NULL(table, n, i) ((i) >= 0 && (i) < (n) ? (table)[i] : NULL)

const char *om_action_name(int a) { return NAME_OR_NULL(action_names, OM_NUM_ACTIONS, a); }
const char *om_feature_name(int k) { return NAME_OR_NULL(feature_names, OM_NUM_FEATURES, k); }
const char *om_onion_name(int v) { return NAME_OR_NULL(onion_names, OM_NUM_ONION_LOCATIONS, v); }
const char *om_prediction_name(int v)
{
    return NAME_OR_NULL(prediction_names, OM_NUM_PREDICTIONS, v);
}
const char *om_gripper_name(int v)
{
    return NAME_OR_NULL(gripper_names, OM_NUM_GRIPPER_LOCATIONS, v);
}
const char *om_list_name(int v) { return NAME_OR_NULL(list_names, OM_NUM_LIST_STATUSES, v); }
const char *om_start_mode_name(int m) { return NAME_OR_NULL(start_names, OM_NUM_START_MODES, m); }

int om_action_from_name(const char *name)
{
    for (int a = 0; name && a < OM_NUM_ACTIONS; ++a)
        if (strcmp(name, action_names[a]) == 0)
            return a;
    return -1;
}

int om_start_mode_from_name(const char *name)
{
    for (int m = 0; name && m < OM_NUM_START_MODES; ++m)
        if (strcmp(name, start_names[m]) == 0)
            return m;
    return -1;
}

const char *om_state_name(int s, char *buf, unsigned long len)
{
    om_state_t f;
    if (!buf || om_state_decode(s, &f) != 0)
        return NULL;
    snprintf(buf, len, "onion=%s pred=%s gripper=%s list=%s", onion_names[f.onion],
             prediction_names[f.prediction], gripper_names[f.gripper], list_names[f.list]);
    return buf;
}

int om_start_state(void)
{
    om_state_t f = {OM_ONION_CONVEYOR, OM_PRED_UNKNOWN, OM_GRIPPER_HOME, OM_LIST_UNAVAILABLE};
    return om_state_encode(&f);
}

int om_start_distribution(int mode, double p[OM_NUM_STATES])
{
    if (mode < 0 || mode >= OM_NUM_START_MODES || !p)
        return -1;
    int count = 0;
    for (int s = 0; s < OM_NUM_STATES; ++s) {
        om_state_t f;
        om_state_decode(s, &f);
        int in = 0;
        switch (mode) {
        case OM_START_SINGLE: in = s == om_start_state(); break;
        case OM_START_CONVEYOR_EMPTY_LIST:
            in = f.onion == OM_ONION_CONVEYOR && f.list == OM_LIST_EMPTY;
            break;
        case OM_START_CONVEYOR: in = f.onion == OM_ONION_CONVEYOR; break;
        default: in = 1; break;
        }
        p[s] = in ? 1.0 : 0.0;
        count += in;
    }
    for (int s = 0; s < OM_NUM_STATES; ++s)
        p[s] /= count;
    return 0;
}
