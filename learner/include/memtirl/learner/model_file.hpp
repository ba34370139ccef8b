/**
 * @file model_file.hpp
 * @brief Learned models and expert models as memtirl::learned_model_t, on the
 *        LEARNED_MODEL channel and on disk (a model file is exactly the LCM
 *        encoding of one learned_model_t; C code reads it with
 *        memtirl_learned_model_t_decode).
 */
#ifndef MEMTIRL_LEARNER_MODEL_FILE_HPP
#define MEMTIRL_LEARNER_MODEL_FILE_HPP

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "memtirl/learned_model_t.hpp"
#include "memtirl/learner/method.hpp"
#include "memtirl/learner/status.hpp"
#include "memtirl/learner/tabular_mdp.hpp"

namespace memtirl::learner {

/** A named reward (an expert behaviour). */
struct Behaviour {
    std::string name;
    std::string description;
    Eigen::VectorXd theta;
};

/** The behaviours of a config file (domain/behaviours.h format); an empty
 *  path gives the embedded defaults (om_behaviours_default). */
Expected<std::vector<Behaviour>> load_behaviours(const std::string &path);

/** The behaviours of a config file for an MDP with @p num_features features
 *  (each `weights` must hold exactly that many numbers; errors name file and
 *  line). An empty path is an error unless num_features is the onion MDP's 8. */
Expected<std::vector<Behaviour>> load_behaviours(const std::string &path, int num_features);

/** A model whose behaviours are the given experts with their optimal policies
 *  (equal mixture weights, no demonstrations, method "experts"). */
Expected<memtirl::learned_model_t> expert_model(const TabularMdp &mdp,
                                                const std::vector<Behaviour> &experts);

/** Converts a learning result; behaviour d is named "behaviour-<d>". */
Expected<memtirl::learned_model_t> model_from_result(const TabularMdp &mdp,
                                                     const MultiTaskResult &result,
                                                     const std::vector<int64_t> &demo_ids);

/** Checks sizes against the message's documented maxima and internal consistency. */
Status validate_model(const memtirl::learned_model_t &model);

/**
 * Checks that @p len bytes at @p buf are exactly one LCM encoding of
 * learned_model_t with the generated wire check (memtirl/wire_check.h:
 * fingerprint, every length field within the buffer and the type's maxima,
 * strings NUL-terminated without a NUL inside, no trailing bytes), without
 * decoding or allocating. LCM 1.3.1's generated C++ decoder trusts string
 * lengths (0 throws std::length_error, 0x80000000 reads 2 GiB past the
 * buffer), so bytes from a file or the store pass through this first.
 */
Status check_model_encoding(const void *buf, size_t len);

/** Writes the LCM encoding of @p model to @p path (atomically: temp file + rename). */
Status write_model_file(const std::string &path, const memtirl::learned_model_t &model);

/** Reads (memtirl/msg_file.h: at most MEMTIRL_MODEL_FILE_MAX_BYTES,
 *  wire-checked), decodes and validates a model file. kIo when it cannot be
 *  read, kInvalid otherwise; the message names the file and what was wrong. */
Expected<memtirl::learned_model_t> read_model_file(const std::string &path);

} // namespace memtirl::learner
#endif
