// Unit tests of the onion-sorting MDP against the facts in ARCHITECTURE.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <set>
#include <vector>

extern "C" {
#include "memtirl/onion_mdp.h"
#include "memtirl/behaviours.h"
}

namespace {

om_state_t S(int onion, int pred, int grip, int list) { return om_state_t{onion, pred, grip, list}; }
int idx(int onion, int pred, int grip, int list)
{
    om_state_t f = S(onion, pred, grip, list);
    return om_state_encode(&f);
}

TEST(OnionMdp, EncodeDecodeRoundTripOverAllStates)
{
    int valid = 0;
    std::set<int> seen;
    for (int o = 0; o < OM_NUM_ONION_LOCATIONS; ++o)
        for (int p = 0; p < OM_NUM_PREDICTIONS; ++p)
            for (int g = 0; g < OM_NUM_GRIPPER_LOCATIONS; ++g)
                for (int l = 0; l < OM_NUM_LIST_STATUSES; ++l) {
                    int s = idx(o, p, g, l);
                    bool should = !(o == OM_ONION_IN_FRONT && g != OM_GRIPPER_IN_FRONT) &&
                                  !(o == OM_ONION_HOME && g != OM_GRIPPER_HOME);
                    if (!should) {
                        EXPECT_EQ(s, -1);
                        continue;
                    }
                    ASSERT_GE(s, 0);
                    ASSERT_LT(s, OM_NUM_STATES);
                    EXPECT_TRUE(seen.insert(s).second) << "index reused: " << s;
                    om_state_t f;
                    ASSERT_EQ(om_state_decode(s, &f), 0);
                    EXPECT_EQ(f.onion, o);
                    EXPECT_EQ(f.prediction, p);
                    EXPECT_EQ(f.gripper, g);
                    EXPECT_EQ(f.list, l);
                    ++valid;
                }
    EXPECT_EQ(valid, 126);
    EXPECT_EQ(OM_NUM_STATES, 126);
    om_state_t f;
    EXPECT_EQ(om_state_decode(-1, &f), -1);
    EXPECT_EQ(om_state_decode(126, &f), -1);
    om_state_t bad = S(5, 0, 0, 0);
    EXPECT_EQ(om_state_encode(&bad), -1);
}

TEST(OnionMdp, AdmissibleSetsMatchTheFacts)
{
    using A = std::set<int>;
    const A held_front = {OM_ACT_PLACE_ON_CONVEYOR, OM_ACT_PLACE_IN_BIN};
    const A held_home = {OM_ACT_INSPECT_AFTER_PICKING, OM_ACT_PLACE_IN_BIN};
    const A held_list = {OM_ACT_PLACE_IN_BIN};
    const A conv_nolist = {OM_ACT_PICK, OM_ACT_CLAIM_NEW_ONION, OM_ACT_INSPECT_WITHOUT_PICKING};
    const A conv_list = {OM_ACT_PICK, OM_ACT_CLAIM_NEXT_IN_LIST};
    const A bin_nolist = {OM_ACT_CLAIM_NEW_ONION, OM_ACT_INSPECT_WITHOUT_PICKING};
    const A bin_list = {OM_ACT_CLAIM_NEXT_IN_LIST};
    int pairs = 0;
    for (int s = 0; s < OM_NUM_STATES; ++s) {
        om_state_t f;
        om_state_decode(s, &f);
        bool list = f.list != OM_LIST_UNAVAILABLE;
        A expected;
        if (f.onion == OM_ONION_IN_FRONT)
            expected = list ? held_list : held_front;
        else if (f.onion == OM_ONION_HOME)
            expected = list ? held_list : held_home;
        else if (f.onion == OM_ONION_IN_BIN)
            expected = list ? bin_list : bin_nolist;
        else
            expected = list ? conv_list : conv_nolist;
        int out[OM_NUM_ACTIONS];
        int n = om_admissible_actions(s, out);
        A got(out, out + n);
        EXPECT_EQ(got, expected) << "state " << s;
        pairs += n;
    }
    // The architect's independent model has 240 admissible state-action pairs.
    EXPECT_EQ(pairs, 240);
}

TEST(OnionMdp, EveryRowSumsToOneAndReachesOnlyValidStates)
{
    for (int s = 0; s < OM_NUM_STATES; ++s) {
        for (int a = 0; a < OM_NUM_ACTIONS; ++a) {
            om_outcome_t out[OM_MAX_OUTCOMES];
            int n = om_transition(s, a, out);
            if (!om_action_admissible(s, a)) {
                EXPECT_EQ(n, -1);
                continue;
            }
            ASSERT_GT(n, 0);
            double total = 0.0;
            std::set<int> next;
            for (int i = 0; i < n; ++i) {
                EXPECT_GE(out[i].next_state, 0);
                EXPECT_LT(out[i].next_state, OM_NUM_STATES);
                EXPECT_GT(out[i].prob, 0.0);
                EXPECT_TRUE(next.insert(out[i].next_state).second) << "outcome listed twice";
                total += out[i].prob;
            }
            EXPECT_NEAR(total, 1.0, 1e-12) << "s=" << s << " a=" << a;
            // Every action leaves the state unchanged with probability 0.05 at least.
            EXPECT_GE(om_transition_prob(s, a, s), 0.05 - 1e-12);
        }
    }
}

TEST(OnionMdp, IntendedOutcomesMatchTheFacts)
{
    const int U = OM_PRED_UNKNOWN, B = OM_PRED_BLEMISHED, G = OM_PRED_UNBLEMISHED;
    int s = idx(0, U, 3, 2);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_PICK, idx(3, U, 3, 2)), 0.95);
    s = idx(3, U, 3, 2);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_INSPECT_AFTER_PICKING, idx(1, B, 1, 2)),
                     0.95 * 0.475);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_INSPECT_AFTER_PICKING, idx(1, G, 1, 2)),
                     0.95 * 0.525);
    s = idx(0, U, 0, 2);
    EXPECT_NEAR(om_transition_prob(s, OM_ACT_INSPECT_WITHOUT_PICKING, idx(0, B, 0, 1)),
                0.95 * (1 - std::pow(0.3, 4)), 1e-15);
    EXPECT_NEAR(om_transition_prob(s, OM_ACT_INSPECT_WITHOUT_PICKING, idx(0, U, 0, 0)),
                0.95 * std::pow(0.3, 4), 1e-15);
    s = idx(1, G, 1, 2);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_PLACE_ON_CONVEYOR, idx(4, G, 0, 2)), 0.95);
    s = idx(3, B, 3, 1);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_PLACE_IN_BIN, idx(2, B, 2, 1)), 0.95 * 0.75);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_PLACE_IN_BIN, idx(2, B, 2, 0)), 0.95 * 0.25);
    s = idx(2, B, 2, 1);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_CLAIM_NEXT_IN_LIST, idx(0, B, 2, 1)), 0.95);
    s = idx(2, B, 2, 0);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_CLAIM_NEXT_IN_LIST, idx(0, U, 2, 2)), 0.95);
    s = idx(4, G, 0, 2);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_CLAIM_NEW_ONION, idx(0, U, 0, 2)), 0.95);
    // A claim whose intended outcome is the state itself merges into one outcome.
    s = idx(0, U, 0, 2);
    EXPECT_DOUBLE_EQ(om_transition_prob(s, OM_ACT_CLAIM_NEW_ONION, s), 1.0);
    EXPECT_EQ(om_transition_prob(s, OM_ACT_PLACE_IN_BIN, idx(2, U, 2, 2)), 0.0);  // inadmissible
}

struct FeatureCase {
    om_state_t s;
    int a;
    om_state_t next;
    int feature;  // the one feature that must be 1, or -1 for none
};

TEST(OnionMdp, FeaturesMatchHandCheckedTable)
{
    const int U = OM_PRED_UNKNOWN, B = OM_PRED_BLEMISHED, G = OM_PRED_UNBLEMISHED;
    const FeatureCase cases[] = {
        {S(1, G, 1, 2), OM_ACT_PLACE_ON_CONVEYOR, S(4, G, 0, 2), OM_F_GOOD_ON_CONVEYOR},
        {S(1, B, 1, 2), OM_ACT_PLACE_ON_CONVEYOR, S(4, B, 0, 2), OM_F_BLEMISHED_ON_CONVEYOR},
        {S(1, G, 1, 2), OM_ACT_PLACE_IN_BIN, S(2, G, 2, 2), OM_F_GOOD_IN_BIN},
        {S(1, B, 1, 2), OM_ACT_PLACE_IN_BIN, S(2, B, 2, 2), OM_F_BLEMISHED_IN_BIN},
        {S(3, B, 3, 1), OM_ACT_PLACE_IN_BIN, S(2, B, 2, 0), OM_F_BLEMISHED_IN_BIN},
        {S(3, U, 3, 2), OM_ACT_PLACE_IN_BIN, S(2, U, 2, 2), -1},  // unknown quality: no bin feature
        {S(3, U, 3, 2), OM_ACT_PLACE_IN_BIN, S(3, U, 3, 2), OM_F_NO_OP},  // failed action
        {S(0, U, 3, 2), OM_ACT_PICK, S(0, U, 3, 2), OM_F_NO_OP},
        {S(3, U, 3, 2), OM_ACT_INSPECT_AFTER_PICKING, S(1, B, 1, 2), OM_F_INSPECT_NEW_ONION},
        {S(3, U, 3, 2), OM_ACT_INSPECT_AFTER_PICKING, S(1, G, 1, 2), OM_F_INSPECT_NEW_ONION},
        {S(3, G, 3, 2), OM_ACT_INSPECT_AFTER_PICKING, S(1, G, 1, 2), -1},  // already known
        {S(0, U, 3, 2), OM_ACT_INSPECT_WITHOUT_PICKING, S(0, B, 3, 1), OM_F_MAKE_MULTIPLE_PREDICTIONS},
        {S(0, U, 3, 2), OM_ACT_INSPECT_WITHOUT_PICKING, S(0, U, 3, 0), OM_F_MAKE_MULTIPLE_PREDICTIONS},
        {S(4, G, 0, 2), OM_ACT_PICK, S(3, G, 3, 2), OM_F_PICK_ALREADY_PLACED},
        {S(0, U, 0, 2), OM_ACT_PICK, S(3, U, 3, 2), -1},
        {S(4, G, 0, 2), OM_ACT_CLAIM_NEW_ONION, S(0, U, 0, 2), -1},
        {S(0, U, 0, 2), OM_ACT_CLAIM_NEW_ONION, S(0, U, 0, 2), OM_F_NO_OP},
        {S(2, B, 2, 1), OM_ACT_CLAIM_NEXT_IN_LIST, S(0, B, 2, 1), -1},
    };
    for (const auto &c : cases) {
        double phi[OM_NUM_FEATURES];
        int s = om_state_encode(&c.s), n = om_state_encode(&c.next);
        ASSERT_GE(s, 0);
        ASSERT_GE(n, 0);
        ASSERT_EQ(om_features(s, c.a, n, phi), 0);
        for (int k = 0; k < OM_NUM_FEATURES; ++k)
            EXPECT_EQ(phi[k], k == c.feature ? 1.0 : 0.0)
                << "s=" << s << " a=" << om_action_name(c.a) << " s'=" << n << " feature " << k;
    }
    double phi[OM_NUM_FEATURES];
    EXPECT_EQ(om_features(-1, 0, 0, phi), -1);
    EXPECT_EQ(om_features(0, 7, 0, phi), -1);
}

TEST(OnionMdp, StartDistributions)
{
    const int expected_support[OM_NUM_START_MODES] = {1, 12, 36, 126};
    for (int m = 0; m < OM_NUM_START_MODES; ++m) {
        double p[OM_NUM_STATES];
        ASSERT_EQ(om_start_distribution(m, p), 0);
        double total = 0;
        int support = 0;
        for (double x : p) {
            total += x;
            support += x > 0;
        }
        EXPECT_NEAR(total, 1.0, 1e-12);
        EXPECT_EQ(support, expected_support[m]) << om_start_mode_name(m);
        EXPECT_EQ(om_start_mode_from_name(om_start_mode_name(m)), m);
    }
    double p[OM_NUM_STATES];
    om_start_distribution(OM_START_SINGLE, p);
    EXPECT_EQ(p[om_start_state()], 1.0);
    EXPECT_EQ(om_start_distribution(OM_NUM_START_MODES, p), -1);
}

TEST(OnionMdp, Names)
{
    for (int a = 0; a < OM_NUM_ACTIONS; ++a)
        EXPECT_EQ(om_action_from_name(om_action_name(a)), a);
    EXPECT_EQ(om_action_from_name("Jump"), -1);
    EXPECT_EQ(om_action_name(OM_NUM_ACTIONS), nullptr);
    char buf[128];
    EXPECT_STREQ(om_state_name(om_start_state(), buf, sizeof buf),
                 "onion=conveyor pred=unknown gripper=home list=unavailable");
}

}  // namespace

namespace {

// Independent check (plain value iteration in the test, not the learner's
// solvers): the two published weight vectors produce the two behaviours.
std::vector<int> optimal_policy(const double *w)
{
    std::vector<double> V(OM_NUM_STATES, 0.0), Vn(OM_NUM_STATES);
    std::vector<int> pol(OM_NUM_STATES, -1);
    for (int it = 0; it < 3000; ++it) {
        for (int s = 0; s < OM_NUM_STATES; ++s) {
            double best = -1e300;
            for (int a = 0; a < OM_NUM_ACTIONS; ++a) {
                om_outcome_t o[OM_MAX_OUTCOMES];
                int n = om_transition(s, a, o);
                if (n < 0)
                    continue;
                double q = 0;
                for (int i = 0; i < n; ++i) {
                    double phi[OM_NUM_FEATURES];
                    om_features(s, a, o[i].next_state, phi);
                    double r = 0;
                    for (int k = 0; k < OM_NUM_FEATURES; ++k)
                        r += phi[k] * w[k];
                    q += o[i].prob * (r + 0.99 * V[o[i].next_state]);
                }
                if (q > best + 1e-12) {
                    best = q;
                    pol[s] = a;
                }
            }
            Vn[s] = best;
        }
        V.swap(Vn);
    }
    return pol;
}

std::set<int> reachable(const std::vector<int> &pol, int mode)
{
    double p[OM_NUM_STATES];
    om_start_distribution(mode, p);
    std::set<int> seen;
    std::vector<int> stack;
    for (int s = 0; s < OM_NUM_STATES; ++s)
        if (p[s] > 0 && seen.insert(s).second)
            stack.push_back(s);
    while (!stack.empty()) {
        int s = stack.back();
        stack.pop_back();
        om_outcome_t o[OM_MAX_OUTCOMES];
        int n = om_transition(s, pol[s], o);
        for (int i = 0; i < n; ++i)
            if (seen.insert(o[i].next_state).second)
                stack.push_back(o[i].next_state);
    }
    return seen;
}

TEST(OnionMdp, PublishedWeightsGiveTheTwoBehaviours)
{
    om_behaviour_set_t set;
    om_behaviours_default(&set);
    const int U = OM_PRED_UNKNOWN, B = OM_PRED_BLEMISHED, G = OM_PRED_UNBLEMISHED;
    auto pip = optimal_policy(set.items[0].weights);
    EXPECT_EQ(pip[idx(0, U, 3, 2)], OM_ACT_PICK);
    EXPECT_EQ(pip[idx(3, U, 3, 2)], OM_ACT_INSPECT_AFTER_PICKING);
    EXPECT_EQ(pip[idx(1, B, 1, 2)], OM_ACT_PLACE_IN_BIN);
    EXPECT_EQ(pip[idx(1, G, 1, 2)], OM_ACT_PLACE_ON_CONVEYOR);
    EXPECT_EQ(pip[idx(2, B, 2, 2)], OM_ACT_CLAIM_NEW_ONION);
    EXPECT_EQ(pip[idx(4, G, 0, 2)], OM_ACT_CLAIM_NEW_ONION);
    auto rpp = optimal_policy(set.items[1].weights);
    EXPECT_EQ(rpp[idx(0, U, 3, 2)], OM_ACT_INSPECT_WITHOUT_PICKING);
    EXPECT_EQ(rpp[idx(0, B, 3, 1)], OM_ACT_PICK);
    EXPECT_EQ(rpp[idx(3, B, 3, 1)], OM_ACT_PLACE_IN_BIN);
    EXPECT_EQ(rpp[idx(2, B, 2, 1)], OM_ACT_CLAIM_NEXT_IN_LIST);
    EXPECT_EQ(rpp[idx(2, B, 2, 0)], OM_ACT_CLAIM_NEXT_IN_LIST);
    EXPECT_EQ(rpp[idx(0, U, 2, 2)], OM_ACT_INSPECT_WITHOUT_PICKING);
    // Reach counts of the architect's independent numpy model.
    EXPECT_EQ(reachable(pip, OM_START_SINGLE).size(), 8u);
    EXPECT_EQ(reachable(rpp, OM_START_SINGLE).size(), 9u);
    EXPECT_EQ(reachable(pip, OM_START_CONVEYOR_EMPTY_LIST).size(), 21u);
    EXPECT_EQ(reachable(rpp, OM_START_CONVEYOR_EMPTY_LIST).size(), 24u);
    EXPECT_EQ(reachable(pip, OM_START_CONVEYOR).size(), 44u);
    EXPECT_EQ(reachable(rpp, OM_START_CONVEYOR).size(), 42u);
}

// Failure probabilities as a parameter: the default is the paper's model,
// a measured set changes exactly the no-op mass of each action.
TEST(OnionMdpParams, DefaultIsThePapersAndEachActionHasItsOwn)
{
    om_params_t p;
    om_params_default(&p);
    for (int s = 0; s < OM_NUM_STATES; ++s) {
        for (int a = 0; a < OM_NUM_ACTIONS; ++a) {
            om_outcome_t x[OM_MAX_OUTCOMES], y[OM_MAX_OUTCOMES];
            const int n = om_transition(s, a, x);
            ASSERT_EQ(om_transition_with(&p, s, a, y), n);
            ASSERT_EQ(om_transition_with(nullptr, s, a, y), n);
            for (int k = 0; k < n; ++k) {
                EXPECT_EQ(x[k].next_state, y[k].next_state);
                EXPECT_DOUBLE_EQ(x[k].prob, y[k].prob);
            }
        }
    }
    for (int a = 0; a < OM_NUM_ACTIONS; ++a)
        p.fail[a] = 0.01 * (a + 1);
    for (int s = 0; s < OM_NUM_STATES; ++s) {
        for (int a = 0; a < OM_NUM_ACTIONS; ++a) {
            om_outcome_t y[OM_MAX_OUTCOMES];
            const int n = om_transition_with(&p, s, a, y);
            if (n < 0)
                continue;
            double sum = 0, stay = 0;
            for (int k = 0; k < n; ++k) {
                sum += y[k].prob;
                if (y[k].next_state == s)
                    stay += y[k].prob;
            }
            EXPECT_NEAR(sum, 1.0, 1e-12);
            if (n > 1) { // else the intended outcome is s itself (a claim that changes no factor)
                EXPECT_NEAR(stay, 0.01 * (a + 1), 1e-12) << "state " << s << " action " << a;
            }
        }
    }
}

TEST(OnionMdpParams, ReadsTheCalibrationFileAndNamesTheBadLine)
{
    const std::string path = ::testing::TempDir() + "failures.txt";
    FILE *f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fprintf(f, "# measured\nPick 0.08 500\n\nPlaceInBin 0 120\nInspectWithoutPicking 0.9\n");
    std::fclose(f);
    om_params_t p;
    char err[256] = "";
    ASSERT_EQ(om_params_read(path.c_str(), &p, err, sizeof err), 0) << err;
    EXPECT_DOUBLE_EQ(p.fail[OM_ACT_PICK], 0.08);
    EXPECT_DOUBLE_EQ(p.fail[OM_ACT_PLACE_IN_BIN], OM_FAIL_MIN) << "a failure seen once must stay possible";
    EXPECT_DOUBLE_EQ(p.fail[OM_ACT_INSPECT_WITHOUT_PICKING], OM_FAIL_MAX);
    EXPECT_DOUBLE_EQ(p.fail[OM_ACT_CLAIM_NEW_ONION], 1.0 - OM_P_SUCCESS) << "unnamed: the paper's";
    f = std::fopen(path.c_str(), "w");
    std::fprintf(f, "Pick 0.08\nGrab 0.1\n");
    std::fclose(f);
    EXPECT_EQ(om_params_read(path.c_str(), &p, err, sizeof err), -1);
    EXPECT_NE(std::string(err).find(":2:"), std::string::npos) << err;
    EXPECT_EQ(om_params_read((path + ".missing").c_str(), &p, err, sizeof err), -1);
    std::remove(path.c_str());
}

}  // namespace
