// The outputs of memtirl-experiment (CSVs, summary, figures) and its sharded
// form: a shard writes its runs at full precision to a partial file, and the
// merge of all shards' partials goes through the same writer as an unsharded
// run, so the two give the same bytes apart from the timing columns.
#ifndef MEMTIRL_EXPERIMENT_RESULTS_HPP
#define MEMTIRL_EXPERIMENT_RESULTS_HPP

#include <cstdint>
#include <string>
#include <vector>

#include "experiment.hpp"

namespace memtirl::experiment {

/** What the summary and the figures need beside the runs. */
struct SweepInfo {
    std::vector<std::string> methods;
    std::vector<int> sizes;
    int seeds = 0;
    int steps = 0;
    int behaviours = 0;
    std::string start_name;
    std::string plot_axis = "linear";
    bool plot = true;
    int threads = 1;
    double wall = 0; ///< seconds (summed over shards in a merge)
};

/** Writes ile.csv, ile_detail.csv, summary.txt (also on stdout) and the ILE
 *  and EVD figures in @p out_dir; @p runs in the order method, n, seed.
 *  Returns an exit code (MT_EXIT_*); a failed run counts as MT_EXIT_SOFTWARE. */
int write_results(const std::string &out_dir, const SweepInfo &info, const std::vector<Run> &runs);

/** One line of the sweep's identity: the resolved configuration and the
 *  MDP's contents, hashed, so that partials of different sweeps never merge. */
uint64_t sweep_fingerprint(const learner::TabularMdp &mdp, const Config &cfg, const std::string &start_name,
                           const std::string &expert_spec);

/** Writes OUT_DIR/partial.txt: the shard, the sweep's info and fingerprint,
 *  and each run with its job index, at full precision. False + err. */
bool write_partial(const std::string &out_dir, const SweepInfo &info, const Config &cfg, uint64_t fingerprint,
                   const std::vector<Run> &runs, std::string &err);

/** Reads the partials at @p paths (files or folders holding partial.txt),
 *  checks that they are shards 0..N-1 of one sweep, each once, and returns
 *  the runs in the order of an unsharded run. Returns an exit code; err
 *  names the file and line of a problem. */
int merge_partials(const std::vector<std::string> &paths, SweepInfo &info, std::vector<Run> &runs,
                   std::string &err);

} // namespace memtirl::experiment
#endif
