// memtirl-solve: solve one MDP for one reward and print the numbers as JSON
// (so they can be checked against another IRL library), or write the expert
// behaviours' model file for the executor. Single-threaded, no LCM.
#include <getopt.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "memtirl/learner/model_file.hpp"
#include "memtirl/learner/solvers.hpp"
#include "memtirl/learner/tabular_mdp.hpp"

extern "C" {
#include "memtirl/mdp_file.h"
#include "memtirl/onion_mdp.h"
}
#include "memtirl/proc.h"

using namespace memtirl::learner;

namespace {

void usage(FILE *out)
{
    std::fprintf(out,
        "usage: memtirl-solve (--mdp FILE | --onion) --theta w1,...,wK [--steps T] [--discount G]\n"
        "       memtirl-solve [--mdp FILE | --onion] --experts FILE --model-out PATH\n"
        "       memtirl-solve --onion [--start MODE] --export-mdp PATH\n"
        "\n"
        "Solves a tabular MDP for the linear reward theta . phi(s,a,s') and prints JSON:\n"
        "  soft_policy              pi_0(a|s) of finite-horizon soft (maximum causal entropy)\n"
        "                           value iteration over T steps, S rows x A columns (0 where\n"
        "                           an action is inadmissible)\n"
        "  expected_feature_counts  sum over t < T of E[phi(s_t,a_t,s_t+1)] under that policy\n"
        "                           from the MDP's start distribution\n"
        "  soft_value_start         sum_s start(s) V_0(s) of the soft value iteration\n"
        "  trajectory_maxent        the same two quantities for the trajectory-level MaxEnt\n"
        "                           distribution (Ziebart 2008) that MaxEnt IRL and ME-MTIRL use:\n"
        "                           expected_feature_counts and log_partition_start\n"
        "  optimal_policy           hard optimal action per state (discount of the MDP), -1 none\n"
        "  optimal_value_start      sum_s start(s) V*(s) under that policy (exact, UMFPACK)\n"
        "\n"
        "options:\n"
        "  --mdp FILE        exported MDP (JSON, docs/mdp.md)\n"
        "  --onion           the built-in onion-sorting MDP instead (default when --mdp is absent)\n"
        "  --start MODE      onion start distribution: single, conveyor-empty-list (default),\n"
        "                    conveyor, uniform\n"
        "  --theta LIST      K comma-separated finite reward weights\n"
        "  --steps T         horizon of the soft solvers, 1..100000 (default: the MDP's horizon)\n"
        "  --discount G      discount of the finite-horizon soft value iteration, (0,1] (default 1)\n"
        "  --experts FILE    behaviours file (config/experts.ini format); 'default' = the embedded\n"
        "                    published pair; with --model-out writes their model file\n"
        "  --model-out PATH  where to write the LCM-encoded memtirl.learned_model_t of the experts\n"
        "                    (one behaviour per expert, its optimal policy table, equal mixture)\n"
        "  --failure-probs F onion MDP only: per-action failure probabilities, one 'ActionName p'\n"
        "                    per line (memtirl-sim-calibrate --failures-out); a bad file exits 64.\n"
        "                    Default: the paper's 0.05 for every action\n"
        "  --export-mdp PATH write the built-in onion MDP (with --start) in the exported JSON\n"
        "                    format, e.g. to load it into another IRL library\n"
        "  -h, --help        this text\n"
        "\n"
        "exit codes:\n"
        "  0   success\n"
        "  64  bad command line (unknown option, malformed or out-of-range value, a --theta\n"
        "      whose length is not the MDP's feature count, an unknown --start)\n"
        "  65  the --mdp file is malformed\n"
        "  66  the --mdp or --experts file cannot be read\n"
        "  70  a solver failed\n"
        "  73  the --model-out or --export-mdp file cannot be written\n"
        "  78  the --experts file is invalid or does not fit the MDP\n"
        MT_EXIT_SEE_README "\n");
}

/** K comma-separated finite numbers, each strictly parsed; says why not on stderr. */
bool parse_list(const char *text, std::vector<double> &out)
{
    out.clear();
    std::string s(text);
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ',')) {
        double v;
        const std::string what = "--theta item " + std::to_string(out.size() + 1);
        if (mt_opt_double("memtirl-solve", what.c_str(), item.c_str(), -HUGE_VAL, HUGE_VAL, 0, &v) != 0)
            return false;
        out.push_back(v);
    }
    // getline drops one trailing empty item: "1,2," must not pass as "1,2".
    if (!s.empty() && s.back() == ',') {
        std::fprintf(stderr, "memtirl-solve: --theta ends with a comma\n");
        return false;
    }
    return !out.empty();
}

void print_vector(const Eigen::VectorXd &v)
{
    std::printf("[");
    for (int i = 0; i < v.size(); ++i)
        std::printf("%s%.17g", i ? ", " : "", v(i));
    std::printf("]");
}

} // namespace

int main(int argc, char **argv)
{
    std::string mdp_path, experts, model_out, export_path, start_name = "conveyor-empty-list";
    std::string failures_path;
    std::vector<double> theta_list;
    bool have_theta = false;
    int steps = -1;
    double discount = 1.0;
    static const struct option longopts[] = {
        {"mdp", required_argument, nullptr, 'm'},     {"onion", no_argument, nullptr, 'o'},
        {"start", required_argument, nullptr, 'S'},   {"theta", required_argument, nullptr, 't'},
        {"steps", required_argument, nullptr, 'T'},   {"discount", required_argument, nullptr, 'g'},
        {"experts", required_argument, nullptr, 'e'}, {"model-out", required_argument, nullptr, 'M'},
        {"export-mdp", required_argument, nullptr, 'X'},
        {"failure-probs", required_argument, nullptr, 'F'},
        {"help", no_argument, nullptr, 'h'},          {nullptr, 0, nullptr, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "h", longopts, nullptr)) != -1) {
        switch (c) {
        case 'm': mdp_path = optarg; break;
        case 'o': mdp_path.clear(); break;
        case 'S': start_name = optarg; break;
        case 'F': failures_path = optarg; break;
        case 't':
            if (!parse_list(optarg, theta_list)) {
                std::fprintf(stderr, "memtirl-solve: --theta needs comma-separated finite numbers\n");
                return MT_EXIT_USAGE;
            }
            have_theta = true;
            break;
        case 'T':
            if (mt_opt_int("memtirl-solve", "--steps", optarg, 1, 100000, &steps) != 0)
                return MT_EXIT_USAGE;
            break;
        case 'g':
            if (mt_opt_double("memtirl-solve", "--discount", optarg, 0.0, 1.0, MT_PARSE_LO_OPEN, &discount) != 0)
                return MT_EXIT_USAGE;
            break;
        case 'e': experts = optarg; break;
        case 'M': model_out = optarg; break;
        case 'X': export_path = optarg; break;
        case 'h': usage(stdout); return MT_EXIT_OK;
        default: usage(stderr); return MT_EXIT_USAGE;
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "memtirl-solve: unexpected argument '%s'\n", argv[optind]);
        return MT_EXIT_USAGE;
    }
    if (experts.empty() != model_out.empty()) {
        std::fprintf(stderr, "memtirl-solve: --experts and --model-out go together\n");
        return MT_EXIT_USAGE;
    }
    if (!export_path.empty()) {
        if (!mdp_path.empty()) {
            std::fprintf(stderr, "memtirl-solve: --export-mdp writes the built-in onion MDP; drop --mdp\n");
            return MT_EXIT_USAGE;
        }
        int mode = om_start_mode_from_name(start_name.c_str());
        double start[OM_NUM_STATES];
        mdp_file_t f;
        char err[512] = "";
        if (mode < 0 || om_start_distribution(mode, start) != 0) {
            std::fprintf(stderr, "memtirl-solve: unknown start mode '%s'\n", start_name.c_str());
            return MT_EXIT_USAGE;
        }
        if (mdp_file_from_onion(&f, start, 0.99, steps > 0 ? steps : 50) != 0) {
            std::fprintf(stderr, "memtirl-solve: cannot build the onion MDP\n");
            return MT_EXIT_SOFTWARE;
        }
        int rc = mdp_file_write(export_path.c_str(), &f, err, sizeof err);
        mdp_file_free(&f);
        if (rc != 0) {
            std::fprintf(stderr, "memtirl-solve: %s\n", err);
            return MT_EXIT_CANTCREAT;
        }
        if (experts.empty() && !have_theta)
            return MT_EXIT_OK;
    }
    if (experts.empty() && !have_theta) {
        usage(stderr);
        return MT_EXIT_USAGE;
    }
    // load_mdp() says kIo for a file that is there but malformed too.
    if (!mdp_path.empty() && mt_input_readable("memtirl-solve", "--mdp", mdp_path.c_str()) != MT_EXIT_OK)
        return MT_EXIT_NOINPUT;
    Expected<TabularMdp> mdp = [&]() -> Expected<TabularMdp> {
        if (!mdp_path.empty())
            return load_mdp(mdp_path);
        int mode = om_start_mode_from_name(start_name.c_str());
        if (mode < 0)
            return Status::invalid("unknown start mode '" + start_name + "'");
        om_params_t failures;
        om_params_default(&failures);
        char err[512];
        if (!failures_path.empty() && om_params_read(failures_path.c_str(), &failures, err, sizeof err) != 0)
            return Status::invalid(std::string("--failure-probs: ") + err);
        return onion_mdp(mode, 0.99, 50, &failures);
    }();
    if (!mdp) {
        std::fprintf(stderr, "memtirl-solve: %s\n", mdp.error().c_str());
        if (mdp_path.empty())
            return mdp.status().code() == ErrorCode::kInvalidArgument ? MT_EXIT_USAGE : MT_EXIT_SOFTWARE;
        return MT_EXIT_DATAERR;
    }

    if (!experts.empty()) {
        if (experts != "default" && mt_input_readable("memtirl-solve", "--experts", experts.c_str()) != MT_EXIT_OK)
            return MT_EXIT_NOINPUT;
        Expected<std::vector<Behaviour>> bs = load_behaviours(experts == "default" ? "" : experts);
        if (!bs) {
            std::fprintf(stderr, "memtirl-solve: %s\n", bs.error().c_str());
            return MT_EXIT_CONFIG;
        }
        Expected<memtirl::learned_model_t> model = expert_model(*mdp, *bs);
        if (!model) {
            std::fprintf(stderr, "memtirl-solve: %s\n", model.error().c_str());
            return model.status().code() == ErrorCode::kInvalidArgument ? MT_EXIT_CONFIG : MT_EXIT_SOFTWARE;
        }
        Status st = write_model_file(model_out, *model);
        if (!st) {
            std::fprintf(stderr, "memtirl-solve: %s\n", st.message().c_str());
            return MT_EXIT_CANTCREAT;
        }
        std::fprintf(stderr, "memtirl-solve: wrote %d expert behaviours to %s\n",
                     model->num_behaviours, model_out.c_str());
        if (!have_theta)
            return MT_EXIT_OK;
    }

    Eigen::VectorXd theta = Eigen::Map<Eigen::VectorXd>(theta_list.data(), theta_list.size());
    Status st = check_theta(*mdp, theta);
    if (!st) {
        std::fprintf(stderr, "memtirl-solve: --theta: %s\n", st.message().c_str());
        return MT_EXIT_USAGE;
    }
    if (steps < 0)
        steps = mdp->horizon;
    Expected<SoftValueResult> soft = soft_value_iteration(*mdp, theta, steps, discount);
    if (!soft) {
        std::fprintf(stderr, "memtirl-solve: %s\n", soft.error().c_str());
        return MT_EXIT_SOFTWARE;
    }
    Expected<Visitation> vis = forward_visitation(*mdp, soft->log_policy, mdp->start, steps);
    if (!vis) {
        std::fprintf(stderr, "memtirl-solve: %s\n", vis.error().c_str());
        return MT_EXIT_SOFTWARE;
    }
    TrajectoryMaxEnt traj(*mdp);
    if (!(st = traj.backward(theta, steps))) {
        std::fprintf(stderr, "memtirl-solve: %s\n", st.message().c_str());
        return MT_EXIT_SOFTWARE;
    }
    Eigen::VectorXd traj_f = traj.expected_features(mdp->start, steps);
    double log_z = 0.0;
    for (int s = 0; s < mdp->num_states; ++s)
        if (mdp->start(s) > 0.0)
            log_z += mdp->start(s) * traj.log_partition(s, steps);
    Expected<ValueFunction> opt = optimal_policy(*mdp, theta);
    if (!opt) {
        std::fprintf(stderr, "memtirl-solve: %s\n", opt.error().c_str());
        return MT_EXIT_SOFTWARE;
    }

    std::printf("{\n  \"num_states\": %d,\n  \"num_actions\": %d,\n  \"num_features\": %d,\n",
                mdp->num_states, mdp->num_actions, mdp->num_features);
    std::printf("  \"steps\": %d,\n  \"soft_discount\": %.17g,\n  \"discount\": %.17g,\n  \"theta\": ",
                steps, discount, mdp->discount);
    print_vector(theta);
    std::printf(",\n  \"soft_policy\": [\n");
    for (int s = 0; s < mdp->num_states; ++s) {
        Eigen::VectorXd row = Eigen::VectorXd::Zero(mdp->num_actions);
        for (int r = mdp->state_row_begin[s]; r < mdp->state_row_begin[s + 1]; ++r)
            row(mdp->row_action[r]) = std::exp(soft->log_policy(r, 0));
        std::printf("    ");
        print_vector(row);
        std::printf("%s\n", s + 1 < mdp->num_states ? "," : "");
    }
    std::printf("  ],\n  \"expected_feature_counts\": ");
    print_vector(vis->features);
    std::printf(",\n  \"soft_value_start\": %.17g,\n", mdp->start.dot(soft->V.col(0)));
    std::printf("  \"trajectory_maxent\": {\"expected_feature_counts\": ");
    print_vector(traj_f);
    std::printf(", \"log_partition_start\": %.17g},\n  \"optimal_policy\": [", log_z);
    for (int s = 0; s < mdp->num_states; ++s)
        std::printf("%s%d", s ? ", " : "", opt->policy[s]);
    std::printf("],\n  \"optimal_value_start\": %.17g\n}\n", mdp->start.dot(opt->V));
    return MT_EXIT_OK;
}
