/**
 * @file executor.h
 * @brief The pure parts of memtirl-executor: mapping the simulator's world to
 *        the onion MDP, resolving action targets, validating and holding
 *        policy tables, recording demonstrations, and sorting outcomes.
 *
 * Nothing here talks to LCM or keeps hidden state; every buffer is a fixed
 * size taken from the message maxima, so the daemon's memory is bounded.
 * docs/executor.md describes the mapping and every choice made here.
 */
#ifndef MEMTIRL_EXECUTOR_H
#define MEMTIRL_EXECUTOR_H

#include <stddef.h>
#include <stdint.h>

#include "memtirl/onion_mdp.h"
#include "memtirl/trajectory.h"
#include "memtirl_batch_result_t.h"
#include "memtirl_learned_model_t.h"
#include "memtirl_world_state_t.h"
#include "memtirl/wire_check.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EX_MAX_ONIONS 64       /* world_state_t.MAX_ONIONS */
#define EX_MAX_BEHAVIOURS 16   /* learned_model_t.MAX_BEHAVIOURS */
#define EX_MAX_STEPS 1000      /* demonstration_t.MAX_STEPS */
#define EX_NAME_MAX 64
#define EX_LOCATION_GONE 5     /* onion_t.LOCATION_GONE */

/** One onion of a world snapshot. */
typedef struct ex_onion {
    int32_t id;
    int8_t location;   /* onion_t.LOCATION_* */
    int8_t prediction; /* onion_t.PREDICTION_* */
} ex_onion_t;

/** A validated, fixed-size copy of one WORLD_STATE message. */
typedef struct ex_world {
    int64_t utime;
    int64_t seq;
    int64_t sim_utime;
    int64_t run_id;
    int32_t batch_id;
    int8_t paused;
    int8_t arm_busy;
    int64_t active_command_id;
    int8_t gripper;    /* GRIPPER_* */
    int32_t held_onion;
    int8_t list_status; /* LIST_* */
    int32_t list_length;
    int32_t blemished_list[EX_MAX_ONIONS];
    int32_t num_onions;
    ex_onion_t onions[EX_MAX_ONIONS];
} ex_world_t;

/**
 * Checks a decoded WORLD_STATE (sizes within maxima, every factor in range,
 * onion ids unique, list ids present, held onion consistent) and copies it
 * into @p out. Returns 0, or -1 with the reason in @p err.
 */
int ex_world_from_msg(const memtirl_world_state_t *msg, ex_world_t *out, char *err, size_t errlen);

/** Index of onion @p id in @p w, or -1 when absent. */
int ex_world_find(const ex_world_t *w, int32_t id);

/**
 * Onions whose prediction came from a close inspection (InspectAfterPicking)
 * rather than from a roll. A ring of the most recent EX_MAX_INSPECTED ids:
 * ids are never reused and a batch holds far fewer onions.
 */
#define EX_MAX_INSPECTED 256
typedef struct ex_inspected {
    int count;
    int next;
    int32_t ids[EX_MAX_INSPECTED];
} ex_inspected_t;

void ex_inspected_clear(ex_inspected_t *in);
void ex_inspected_add(ex_inspected_t *in, int32_t id);
int ex_inspected_has(const ex_inspected_t *in, int32_t id);

/**
 * The prediction factor the MDP sees for onion @p id with reported prediction
 * @p pred. A close inspection's prediction is what it is. A roll's exist for
 * the MDP only as the blemishes of its list: with the list unavailable an
 * onion judged only by a roll is unknown again (the MDP forgets the list when
 * ClaimNextInList finds it empty), and one the roll found unblemished is
 * unknown (a roll that lists nothing leaves the focus unknown).
 * @p in may be NULL (every prediction then counts as a close inspection's).
 */
int ex_effective_prediction(int pred, int32_t id, int list_status, const ex_inspected_t *in);

/** The onion in focus, as the executor tracks it between world states. */
typedef struct ex_focus {
    int32_t id;          /* onion id, -1 none */
    int last_location;   /* last location seen (onion_t.LOCATION_*), -1 unknown */
    int last_prediction; /* last reported prediction, -1 unknown */
    int from_list;       /* 1 if it came from a roll's list (roll or ClaimNextInList) */
} ex_focus_t;

/** Focus on onion @p id with nothing known yet. */
void ex_focus_set(ex_focus_t *f, int32_t id, int from_list);

/** Records the focus's location and prediction from @p w, if it is there. */
void ex_focus_update(ex_focus_t *f, const ex_world_t *w);

/**
 * The MDP's list factor. UNAVAILABLE when the world has no list; otherwise
 * NOT_EMPTY while a listed onion other than the focus is on the belt or the
 * focus came from the list and is not yet in the bin, else EMPTY. The MDP's
 * roll makes the head of its list the onion in focus without a claim, so the
 * focus is counted here rather than through the simulator's own notion of
 * the claimed list onion.
 */
int ex_list_status(const ex_world_t *w, const ex_focus_t *f);

/* Results of ex_map_state(). */
enum ex_map_status {
    EX_MAP_OK = 0,
    EX_MAP_NO_FOCUS = -1,     /* no onion is in focus */
    EX_MAP_FOCUS_GONE = -2,   /* the onion in focus left the world */
    EX_MAP_INCONSISTENT = -3  /* the factors form no MDP state (e.g. held onion, gripper elsewhere) */
};

/**
 * Maps the world to the MDP state of the onion in focus: onion location and
 * prediction from that onion's entry (prediction through
 * ex_effective_prediction()), gripper from the world, list through
 * ex_list_status(). An onion that has left the world after it went into the
 * bin is still in the bin for the MDP (the bin is absorbing until the next
 * claim), using the focus's last known location and prediction.
 * Returns EX_MAP_OK and writes @p state, or a negative enum ex_map_status.
 */
int ex_map_state(const ex_world_t *w, const ex_focus_t *f, const ex_inspected_t *in, int *state);

/**
 * Target of ClaimNewOnion (and of ClaimNextInList on an empty list): an onion
 * on the conveyor (location ON_CONVEYOR) whose prediction is unknown to the
 * MDP once the list is unavailable (see ex_effective_prediction()), drawn
 * uniformly with @p rng. Returns its id, or -1 when there is none.
 */
int32_t ex_pick_new_onion(const ex_world_t *w, const ex_inspected_t *in, om_rng_t *rng);

/** Target of ClaimNextInList: the first listed onion still on the belt other
 *  than @p exclude (the onion in focus), or -1. */
int32_t ex_next_in_list(const ex_world_t *w, int32_t exclude);

/**
 * The onion an action acts on, as sent in arm_command_t.target_onion:
 * the claimed onion for the claims (resolved by the caller), -1 for a roll,
 * the focus for everything else.
 */
int32_t ex_command_target(int action, int32_t focus, int32_t claimed);

/** One behaviour of a validated model. */
typedef struct ex_behaviour {
    char name[EX_NAME_MAX];
    int num_features;
    double weights[64];
    double mixture_weight;
    int8_t policy[OM_NUM_STATES];
} ex_behaviour_t;

/** A validated policy model (LEARNED_MODEL or a policy file). */
typedef struct ex_model {
    int64_t model_id;
    char method[EX_NAME_MAX];
    int num_behaviours;
    ex_behaviour_t behaviours[EX_MAX_BEHAVIOURS];
} ex_model_t;

/**
 * Validates a decoded LEARNED_MODEL: status OK, 1..MAX_BEHAVIOURS behaviours,
 * each with exactly OM_NUM_STATES policy entries, each entry -1 or an action
 * index, feature counts within MAX_FEATURES, every weight and mixture weight
 * finite, demo arrays within MAX_DEMOS. On success copies it into @p out
 * (empty names become "behaviour-<i>") and returns 0; else returns -1 with
 * the first problem in @p err and leaves @p out untouched.
 */
int ex_model_from_msg(const memtirl_learned_model_t *msg, ex_model_t *out, char *err, size_t errlen);

/**
 * Runs a generated wire check (memtirl/wire_check.h) over received bytes:
 * 0 when @p buf is one valid encoding that lcm-gen's C decoder can decode
 * safely; else -1 with the reason in @p err. @p reason (if not NULL) gets the
 * wire reason, MEMTIRL_WIRE_OK when only the C decoder's empty-array defect
 * (see wire.c) refused it.
 */
int ex_wire_check(memtirl_wire_check_fn check, const void *buf, size_t len,
                  memtirl_wire_reason_t *reason, char *err, size_t errlen);

/** ex_wire_check() for learned_model_t, world_state_t, batch_result_t, arm_result_t. */
int ex_model_check_encoding(const void *buf, size_t len, char *err, size_t errlen);
int ex_world_check_encoding(const void *buf, size_t len, char *err, size_t errlen);
int ex_batch_check_encoding(const void *buf, size_t len, char *err, size_t errlen);
int ex_arm_result_check_encoding(const void *buf, size_t len, char *err, size_t errlen);

/**
 * Checks, decodes and validates learned_model_t bytes (a LEARNED_MODEL
 * message or a file written by memtirl-solve --model-out). Returns 0 or -1.
 */
int ex_model_from_bytes(const void *buf, size_t len, ex_model_t *out, char *err, size_t errlen);

/** Reads a model file with the shared reader (memtirl/msg_file.h: at most
 *  MEMTIRL_MODEL_FILE_MAX_BYTES, wire-checked), then ex_model_from_bytes().
 *  Returns 0 or -1; @p err names the file and what was wrong. */
int ex_model_load_file(const char *path, ex_model_t *out, char *err, size_t errlen);

/**
 * The action a behaviour takes in @p state. If the table's entry is missing
 * (-1) or not admissible in @p state, a seeded uniform choice among the
 * admissible actions replaces it and *@p replaced is set to 1.
 * Returns the action, or -1 if @p state is out of range.
 */
int ex_policy_action(const ex_behaviour_t *b, int state, om_rng_t *rng, int *replaced);

/** A demonstration being recorded: states[0..n] and actions[0..n-1]. */
typedef struct ex_demo {
    int n;
    int16_t states[EX_MAX_STEPS + 1];
    int8_t actions[EX_MAX_STEPS];
} ex_demo_t;

/** Starts a demonstration in @p state. Returns 0, or -1 if out of range. */
int ex_demo_start(ex_demo_t *d, int state);

/**
 * Appends the step (last state, @p action, @p next). Returns 0; -1 if the
 * action is not admissible in the last state or the MDP gives the transition
 * probability 0 (the demonstration is unchanged); -2 if it is full.
 */
int ex_demo_append(ex_demo_t *d, int action, int next);

/** Sorting outcome of one behaviour, accumulated over batches. */
typedef struct ex_outcome {
    int batches;
    int tp, fp, fn, tn;
    int onions_seen;
    int failed_actions;
    int pick_place_cycles;
    int onions_elsewhere; /* onions neither in the bin nor on the conveyor at batch end */
} ex_outcome_t;

/**
 * Adds one BATCH_RESULT: TP = blemished in the bin, FP = good in the bin,
 * FN = blemished not in the bin, TN = good not in the bin (an onion left in
 * the gripper counts as not binned and in onions_elsewhere).
 * Returns 0, or -1 if the message is inconsistent (nothing is added).
 */
int ex_outcome_add_batch(ex_outcome_t *o, const memtirl_batch_result_t *b);

/** Precision in percent, NaN when nothing was binned. */
double ex_outcome_precision(const ex_outcome_t *o);
/** Recall in percent, NaN when no onion was blemished. */
double ex_outcome_recall(const ex_outcome_t *o);

#ifdef __cplusplus
}
#endif
#endif
