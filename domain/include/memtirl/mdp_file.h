/**
 * @file mdp_file.h
 * @brief A generic tabular MDP and trajectory set in a language-neutral JSON
 *        format (docs/mdp.md, "Export format"), with a reader and a writer.
 *
 * The reader accepts any MDP in the format (not only the onion MDP), so the
 * learner can load MDPs made elsewhere. Numbers are written with 17
 * significant digits so that a round trip reproduces every double exactly.
 */
#ifndef MEMTIRL_MDP_FILE_H
#define MEMTIRL_MDP_FILE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** One (state, action) row: its outcomes are outcome_*[first .. first+count). */
typedef struct mdp_file_row {
    int32_t state;
    int32_t action;
    int32_t first_outcome;
    int32_t num_outcomes;
} mdp_file_row_t;

typedef struct mdp_file {
    int32_t num_states;
    int32_t num_actions;
    int32_t num_features;
    double discount;
    int32_t horizon;
    double *start;          /* num_states */
    int32_t num_rows;       /* admissible (state, action) pairs, sorted by state then action */
    mdp_file_row_t *rows;
    int32_t num_outcomes;
    int32_t *outcome_next;  /* num_outcomes */
    double *outcome_prob;   /* num_outcomes */
    double *outcome_phi;    /* num_outcomes x num_features, phi(s, a, s') */
    char **state_names;     /* num_states, may be NULL */
    char **action_names;    /* num_actions, may be NULL */
    char **feature_names;   /* num_features, may be NULL */
} mdp_file_t;

typedef struct mdp_trajectory {
    int64_t id;
    int32_t label;      /* behaviour index, -1 when unlabeled */
    int32_t num_steps;
    int32_t *states;    /* num_steps + 1, or num_steps when ends_on_action */
    int32_t *actions;   /* num_steps */
    int32_t ends_on_action; /* 1: the last action has no recorded next state */
    int32_t line;       /* line of the trajectory's object in the file read, 0 otherwise */
} mdp_trajectory_t;

typedef struct mdp_trajectory_set {
    int32_t count;
    mdp_trajectory_t *items;
} mdp_trajectory_set_t;

/** Builds the onion MDP with start distribution @p start (OM_NUM_STATES). Returns 0 or -1. */
int mdp_file_from_onion(mdp_file_t *out, const double *start, double discount, int32_t horizon);
struct om_params; /* memtirl/onion_mdp.h */
/** mdp_file_from_onion() with the failure probabilities of @p params (NULL: the paper's). */
int mdp_file_from_onion_with(mdp_file_t *out, const double *start, double discount, int32_t horizon,
                             const struct om_params *params);

/** Writes @p mdp as JSON. Returns 0, or -1 with a message in @p err. */
int mdp_file_write(const char *path, const mdp_file_t *mdp, char *err, size_t errlen);

/**
 * Reads and validates a JSON MDP (probabilities in [0,1] summing to 1 per row
 * within 1e-9, indices in range, finite numbers). Returns 0, or -1 with
 * "FILE:LINE: what is wrong" in @p err and @p out zeroed.
 */
int mdp_file_read(const char *path, mdp_file_t *out, char *err, size_t errlen);

void mdp_file_free(mdp_file_t *mdp);

int mdp_trajectories_write(const char *path, const mdp_trajectory_set_t *set, char *err,
                           size_t errlen);
int mdp_trajectories_read(const char *path, mdp_trajectory_set_t *out, char *err, size_t errlen);
void mdp_trajectories_free(mdp_trajectory_set_t *set);

#ifdef __cplusplus
}
#endif
#endif
