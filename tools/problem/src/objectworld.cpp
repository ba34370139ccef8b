// (c) ObjectWorld of Levine, Popovic & Koltun (NIPS 2011), as their
// objectworldbuild.m / objectworldfeatures.m build it: an N x N grid, 5
// actions (stay and the four moves; a move off the grid stays), the chosen
// action happens with probability `determinism`, each other action's outcome
// with (1 - determinism) / 4; objects with an inner and an outer colour on
// some cells; features of the state are, per colour, the Euclidean distance
// to the nearest object of that colour, either thresholded ("closer than d"
// for d = 1 .. N-1, Levine's discrete features) or raw (continuous).
#include <algorithm>
#include <cmath>
#include <string>

#include "memtirl/problem/problem.hpp"
#include "rng.hpp"

namespace memtirl::problem {

std::vector<ObjectworldObject> objectworld_layout(const ObjectworldParams &o)
{
    // Levine's placement rounds: two inner colours per round over all cells,
    // so that raising the colour count only adds distractor objects.
    Rng rng(derive_seed(o.seed, 2));
    const int N = o.size;
    std::vector<int> taken(static_cast<size_t>(N) * N, 0);
    std::vector<ObjectworldObject> objs;
    for (int round = 0; round < (o.inner_colours + 1) / 2; ++round) {
        int first = 2 * round;
        bool single = first + 1 == o.inner_colours;
        double q = single ? o.placement * 0.5 : o.placement;
        int choices = single ? 1 : 2;
        for (int s = 0; s < N * N; ++s) {
            if (rng.uniform() < q && !taken[s]) {
                int inner = first + rng.below(choices);
                int outer = rng.below(o.outer_colours);
                taken[s] = 1;
                objs.push_back({s % N, s / N, inner, outer});
            }
        }
    }
    return objs;
}

namespace {

/** Checks @p o; @p k gets the number of non-zero weights of --reward-model random. */
bool check_objectworld(const ObjectworldParams &o, int &k, std::string &err)
{
    const int N = o.size;
    if (N < 2 || N > 300)
        return err = "--size must be in 2..300", false;
    if (o.inner_colours < 1 || o.inner_colours > 64 || o.outer_colours < 1 || o.outer_colours > 64)
        return err = "--inner-colours and --outer-colours must be in 1..64", false;
    if (!(o.placement >= 0.0 && o.placement <= 1.0))
        return err = "--placement must be in [0, 1]", false;
    if (!(o.determinism >= 0.0 && o.determinism <= 1.0))
        return err = "--determinism must be in [0, 1]", false;
    if (!(o.discount > 0.0 && o.discount <= 1.0))
        return err = "--discount must be in (0, 1]", false;
    if (o.horizon < 1 || o.horizon > 1000000)
        return err = "--horizon must be in 1..1000000", false;
    const int C = o.inner_colours + o.outer_colours;
    const int F = o.continuous ? C : (N - 1) * C;
    if (F > 4096)
        return err = "--size and the colours give " + std::to_string(F) +
                     " features; the MDP format allows 4096", false;
    if (o.experts < 1 || o.experts > 1000)
        return err = "--experts must be in 1..1000", false;
    if (o.reward_model == "colours") {
        if (o.experts > o.inner_colours)
            return err = "--reward-model colours gives one expert per inner colour: --experts must be "
                         "at most --inner-colours (" + std::to_string(o.inner_colours) + ")", false;
        if (!o.continuous && N < 4)
            return err = "--reward-model colours needs --size of at least 4 (distance 3 thresholds)", false;
    } else if (o.reward_model != "random") {
        return err = "--reward-model must be colours or random", false;
    }
    k = o.nonzero < 0 ? static_cast<int>(std::ceil(0.3 * F)) : o.nonzero;
    if (k < 0 || k > F)
        return err = "--nonzero must be in 0.." + std::to_string(F) + " (the feature count)", false;
    return true;
}

/** Sizes, action and feature names, uniform start; phi zeroed. */
void objectworld_header(const ObjectworldParams &o, Problem &p)
{
    const int N = o.size, C = o.inner_colours + o.outer_colours;
    const int F = o.continuous ? C : (N - 1) * C;
    p = Problem();
    p.kind = "objectworld";
    p.num_states = N * N;
    p.num_actions = 5;
    p.num_features = F;
    p.discount = o.discount;
    p.horizon = o.horizon;
    p.action_names = {"Stay", "Up", "Right", "Down", "Left"};
    auto colour_name = [&](int c) {
        return c < o.inner_colours ? "inner" + std::to_string(c)
                                   : "outer" + std::to_string(c - o.inner_colours);
    };
    if (o.continuous) {
        for (int c = 0; c < C; ++c)
            p.feature_names.push_back("Dist_" + colour_name(c));
    } else {
        for (int d = 1; d < N; ++d)
            for (int c = 0; c < C; ++c)
                p.feature_names.push_back("Near_" + colour_name(c) + "_lt" + std::to_string(d));
    }
    p.start.assign(p.num_states, 1.0 / p.num_states);
    p.support = FeatureSupport::kState;
    p.phi.assign(static_cast<size_t>(p.num_states) * F, 0.0);
}

/** Cell (x, y)'s features: per colour the distance to its nearest object, raw or thresholded. */
void objectworld_features(const ObjectworldParams &o, const std::vector<ObjectworldObject> &objs, int x, int y,
                          std::vector<double> &dist, double *f)
{
    const int N = o.size, C = o.inner_colours + o.outer_colours;
    // Levine's distance when no object has the colour: sqrt(2) N.
    std::fill(dist.begin(), dist.end(), std::sqrt(2.0 * N * N));
    for (const ObjectworldObject &ob : objs) {
        // sqrt of an exact integer is correctly rounded everywhere (hypot is not).
        double d = std::sqrt(static_cast<double>((ob.x - x) * (ob.x - x) + (ob.y - y) * (ob.y - y)));
        dist[ob.inner] = std::min(dist[ob.inner], d);
        dist[o.inner_colours + ob.outer] = std::min(dist[o.inner_colours + ob.outer], d);
    }
    for (int c = 0; c < C; ++c) {
        if (o.continuous)
            f[c] = dist[c];
        else
            for (int d = 1; d < N; ++d)
                f[(d - 1) * C + c] = dist[c] < d ? 1.0 : 0.0;
    }
}

/** The five rows of cell (x, y): the chosen move with `determinism`, each other one with the rest / 4. */
void objectworld_rows(const ObjectworldParams &o, int x, int y, Problem &p)
{
    const int N = o.size, s = y * N + x;
    // Up = y + 1, Right = x + 1, Down = y - 1, Left = x - 1 (their successor order).
    const int dx[5] = {0, 0, 1, 0, -1}, dy[5] = {0, 1, 0, -1, 0};
    int dest[5];
    for (int m = 0; m < 5; ++m) {
        int nx = x + dx[m], ny = y + dy[m];
        dest[m] = (nx < 0 || nx >= N || ny < 0 || ny >= N) ? s : ny * N + nx;
    }
    for (int a = 0; a < 5; ++a) {
        std::vector<std::pair<int, double>> out;
        for (int m = 0; m < 5; ++m)
            out.emplace_back(dest[m], m == a ? o.determinism : (1.0 - o.determinism) / 4.0);
        p.add_row(s, a, out);
    }
}

/** The experts: @p k random non-zero weights each, or one colour seeker per inner colour. */
void objectworld_experts(const ObjectworldParams &o, int k, Problem &p)
{
    const int N = o.size, C = o.inner_colours + o.outer_colours, F = p.num_features;
    if (o.reward_model == "random") {
        auto ws = sparse_uniform_weights(o.experts, F, k, derive_seed(o.seed, 1));
        for (int e = 0; e < o.experts; ++e)
            p.behaviours.push_back({"expert-" + std::to_string(e + 1),
                                    std::to_string(k) + " of " + std::to_string(F) +
                                        " weights non-zero, uniform in [-1, 1]",
                                    ws[e]});
        return;
    }
    // "colours": expert b seeks inner colour b and keeps away from the next
    // inner colour, a linear stand-in for Levine's (non-linear) reward tree.
    for (int b = 0; b < o.experts; ++b) {
        std::vector<double> w(F, 0.0);
        int avoid = (b + 1) % o.inner_colours;
        std::string desc = "near inner colour " + std::to_string(b);
        if (o.continuous) {
            w[b] = -1.0 / N;
            if (avoid != b)
                w[avoid] = 1.0 / N;
        } else {
            w[(3 - 1) * C + b] = 1.0;
            if (avoid != b)
                w[(2 - 1) * C + avoid] = -1.0;
        }
        if (avoid != b)
            desc += ", away from inner colour " + std::to_string(avoid);
        p.behaviours.push_back({"seek-inner" + std::to_string(b), desc, w});
    }
}

}  // namespace

bool make_objectworld(const ObjectworldParams &o, Problem &p, std::string &err)
{
    const int N = o.size;
    int k = 0;
    if (!check_objectworld(o, k, err))
        return false;
    std::vector<ObjectworldObject> objs = o.layout.empty() ? objectworld_layout(o) : o.layout;
    for (const ObjectworldObject &ob : objs)
        if (ob.x < 0 || ob.x >= N || ob.y < 0 || ob.y >= N || ob.inner < 0 ||
            ob.inner >= o.inner_colours || ob.outer < 0 || ob.outer >= o.outer_colours)
            return err = "layout: object outside the grid or with an unknown colour", false;

    objectworld_header(o, p);
    std::vector<double> dist(o.inner_colours + o.outer_colours);
    for (int y = 0; y < N; ++y) {
        for (int x = 0; x < N; ++x) {
            int s = y * N + x;
            p.state_names.push_back("x=" + std::to_string(x) + " y=" + std::to_string(y));
            objectworld_features(o, objs, x, y, dist, &p.phi[static_cast<size_t>(s) * p.num_features]);
            objectworld_rows(o, x, y, p);
        }
    }
    objectworld_experts(o, k, p);
    return true;
}

}  // namespace memtirl::problem
