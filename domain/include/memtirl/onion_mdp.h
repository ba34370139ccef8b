/**
 * @file onion_mdp.h
 * @brief The onion-sorting MDP of ME-MTIRL (Arora, Banerjee, Doshi), shared by
 *        the simulator, the learner and the executor.
 *
 * State = (onion location, prediction, gripper location, list status) of the
 * onion in focus. Of the 5*3*4*3 = 180 factor combinations, those where a held
 * onion and the gripper disagree are impossible, leaving OM_NUM_STATES = 126
 * states, indexed densely in lexicographic order of the factors.
 *
 * Every function here is pure (no hidden state) and reentrant. Transitions are
 * given as full outcome distributions, never sampled; sampling lives in
 * trajectory.h. docs/mdp.md states the model and every modelling choice.
 */
#ifndef MEMTIRL_ONION_MDP_H
#define MEMTIRL_ONION_MDP_H

#ifdef __cplusplus
extern "C" {
#endif

/* Onion location factor (values equal memtirl.onion_t.LOCATION_*). */
enum om_onion {
    OM_ONION_CONVEYOR = 0,
    OM_ONION_IN_FRONT = 1, /* held at the inspection pose */
    OM_ONION_IN_BIN = 2,
    OM_ONION_HOME = 3,     /* picked, held at home */
    OM_ONION_PLACED = 4,   /* put back on the conveyor */
    OM_NUM_ONION_LOCATIONS = 5
};

/* Prediction factor (values equal memtirl.onion_t.PREDICTION_*). */
enum om_prediction {
    OM_PRED_BLEMISHED = 0,
    OM_PRED_UNBLEMISHED = 1,
    OM_PRED_UNKNOWN = 2,
    OM_NUM_PREDICTIONS = 3
};

/* Gripper location factor (values equal memtirl.world_state_t.GRIPPER_*). */
enum om_gripper {
    OM_GRIPPER_CONVEYOR = 0,
    OM_GRIPPER_IN_FRONT = 1,
    OM_GRIPPER_BIN = 2,
    OM_GRIPPER_HOME = 3,
    OM_NUM_GRIPPER_LOCATIONS = 4
};

/* List factor: predictions of many onions from a roll (values equal
 * memtirl.world_state_t.LIST_*). EMPTY means a roll produced a list that has
 * no blemished onion left; UNAVAILABLE means no roll has been made. */
enum om_list {
    OM_LIST_EMPTY = 0,
    OM_LIST_NOT_EMPTY = 1,
    OM_LIST_UNAVAILABLE = 2,
    OM_NUM_LIST_STATUSES = 3
};

/* Actions (values equal memtirl.arm_command_t.ACTION_*). */
enum om_action {
    OM_ACT_INSPECT_AFTER_PICKING = 0,
    OM_ACT_INSPECT_WITHOUT_PICKING = 1, /* roll */
    OM_ACT_PICK = 2,
    OM_ACT_PLACE_ON_CONVEYOR = 3,
    OM_ACT_PLACE_IN_BIN = 4,
    OM_ACT_CLAIM_NEW_ONION = 5,
    OM_ACT_CLAIM_NEXT_IN_LIST = 6,
    OM_NUM_ACTIONS = 7
};

/* Features phi(s, a, s'), in the order the expert weight vectors use. */
enum om_feature {
    OM_F_GOOD_ON_CONVEYOR = 0,      /* unblemished placed on conveyor */
    OM_F_BLEMISHED_ON_CONVEYOR = 1, /* blemished placed on conveyor */
    OM_F_GOOD_IN_BIN = 2,           /* unblemished placed in bin */
    OM_F_BLEMISHED_IN_BIN = 3,      /* blemished placed in bin */
    OM_F_NO_OP = 4,                 /* s' == s */
    OM_F_INSPECT_NEW_ONION = 5,     /* prediction becomes known by inspection */
    OM_F_MAKE_MULTIPLE_PREDICTIONS = 6, /* a roll produced a list */
    OM_F_PICK_ALREADY_PLACED = 7,   /* picked an onion already placed back */
    OM_NUM_FEATURES = 8
};

#define OM_NUM_STATES 126
/** Most outcomes any (state, action) pair has, including "unchanged". */
#define OM_MAX_OUTCOMES 4
/** Probability that an action reaches its intended outcome. */
#define OM_P_SUCCESS 0.95
/** Probability that a roll misses every blemish (0.3 per onion, 4 onions). */
#define OM_P_ROLL_FINDS_NONE (0.3 * 0.3 * 0.3 * 0.3)
/** Probability that inspecting an unknown onion finds it blemished. */
#define OM_P_INSPECT_BLEMISHED 0.475
/** Probability that a non-empty list stays non-empty after binning. */
#define OM_P_LIST_STAYS 0.75

/**
 * Per-action failure probabilities: action a leaves the state unchanged
 * with fail[a] (the paper's model: 1 - OM_P_SUCCESS = 0.05 for every
 * action). memtirl-sim-calibrate measures them in the simulated work cell
 * (docs/simulator.md, "Physical failure rates").
 */
typedef struct om_params {
    double fail[OM_NUM_ACTIONS];
} om_params_t;

/** Smallest and largest failure probability a parameter set may hold: an
 *  observed failure must stay possible, an action must mostly work. */
#define OM_FAIL_MIN 0.001
#define OM_FAIL_MAX 0.5

/** The paper's parameters: every action fails with 1 - OM_P_SUCCESS. */
void om_params_default(om_params_t *p);

/**
 * Reads failure probabilities from a text file (memtirl-sim-calibrate
 * --failures-out): one "ActionName probability [tries]" per line, '#'
 * comments; actions not named keep the paper's 0.05, probabilities are
 * clamped to [OM_FAIL_MIN, OM_FAIL_MAX]. Returns 0, or -1 with the file and
 * line of the first problem in @p err.
 */
int om_params_read(const char *path, om_params_t *p, char *err, unsigned long errlen);

typedef struct om_state {
    int onion;      /* enum om_onion */
    int prediction; /* enum om_prediction */
    int gripper;    /* enum om_gripper */
    int list;       /* enum om_list */
} om_state_t;

typedef struct om_outcome {
    int next_state; /* dense state index */
    double prob;
} om_outcome_t;

/** Dense index of a factor combination, or -1 if it is not a valid state. */
int om_state_encode(const om_state_t *factors);

/** Factors of dense index @p s. Returns 0, or -1 if @p s is out of range. */
int om_state_decode(int s, om_state_t *factors);

/** 1 if @p a is admissible in state @p s, 0 if not (or out of range). */
int om_action_admissible(int s, int a);

/** Writes the admissible actions of @p s in increasing order into @p out
 *  (room for OM_NUM_ACTIONS). Returns their count, or -1 if @p s is out of range. */
int om_admissible_actions(int s, int out[OM_NUM_ACTIONS]);

/**
 * The full outcome distribution of taking @p a in @p s: distinct next states
 * with probabilities summing to 1, written to @p out (room for
 * OM_MAX_OUTCOMES). Returns the number of outcomes, or -1 if the state is out
 * of range or the action is not admissible there.
 */
int om_transition(int s, int a, om_outcome_t out[OM_MAX_OUTCOMES]);

/** om_transition() with the failure probabilities of @p p (NULL: the paper's). */
int om_transition_with(const om_params_t *p, int s, int a, om_outcome_t out[OM_MAX_OUTCOMES]);

/** Probability of reaching @p s_next from @p s by @p a (0 if impossible or inadmissible). */
double om_transition_prob(int s, int a, int s_next);

/**
 * Binary features of the transition s -a-> s_next, written to @p phi.
 * Returns 0, or -1 if any index is out of range.
 */
int om_features(int s, int a, int s_next, double phi[OM_NUM_FEATURES]);

/** Short stable names ("Pick", "BlemishedInBin", ...); NULL when out of range. */
const char *om_action_name(int a);
const char *om_feature_name(int k);
const char *om_onion_name(int v);
const char *om_prediction_name(int v);
const char *om_gripper_name(int v);
const char *om_list_name(int v);

/** Action index for a name as om_action_name() spells it, or -1. */
int om_action_from_name(const char *name);

/** Readable name of a state, e.g. "onion=conveyor pred=unknown gripper=home list=unavailable".
 *  Returns @p buf, or NULL if @p s is out of range. */
const char *om_state_name(int s, char *buf, unsigned long len);

/* Start distributions over states, see docs/mdp.md for why each exists. */
enum om_start_mode {
    OM_START_SINGLE = 0,   /* onion on conveyor, unknown, gripper home, list unavailable */
    OM_START_CONVEYOR_EMPTY_LIST = 1, /* uniform over the 12 states: onion on conveyor, empty list (the authors' front end) */
    OM_START_CONVEYOR = 2, /* uniform over the 36 states with the onion on the conveyor */
    OM_START_UNIFORM = 3,  /* uniform over all 126 states */
    OM_NUM_START_MODES = 4
};

/** The default start distribution of demonstrations and of the ILE. */
#define OM_START_DEFAULT OM_START_CONVEYOR_EMPTY_LIST

/** Fills p[OM_NUM_STATES] with the start distribution @p mode. Returns 0 or -1. */
int om_start_distribution(int mode, double p[OM_NUM_STATES]);

/** Name of a start mode ("single", "conveyor-empty-list", "conveyor", "uniform") or NULL. */
const char *om_start_mode_name(int mode);

/** Start mode for a name, or -1. */
int om_start_mode_from_name(const char *name);

/** Dense index of the single start state. */
int om_start_state(void);

#ifdef __cplusplus
}
#endif
#endif
