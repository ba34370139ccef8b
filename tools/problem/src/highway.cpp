// (b) The highway driving problem of Choi & Kim (NIPS 2012), as their
// highway3.m builds it. The agent's car has a speed (slow, fast) and a lane;
// every lane has one other car at a position 1..cells-1 or none (position 0).
// Each step the other cars come closer by 1 (slow) or 2 (fast) positions and
// leave past the last one; in an empty lane a new car may appear at position
// 1 (at most one new car per step, see docs/problems.md). Lane and speed
// changes succeed always when slow and with lane_success / speed_success when
// fast; a failed change keeps lane and speed. Features are of the state:
// collision (a car in the agent's lane inside the collision zone), the lane,
// the speed.
#include <algorithm>
#include <cmath>
#include <string>

#include "memtirl/problem/problem.hpp"

namespace memtirl::problem {

int highway_encode(const HighwayState &st, int lanes, int cells)
{
    int s = st.speed * lanes + st.lane;
    for (int l = 0; l < lanes; ++l)
        s = s * cells + st.cars[l];
    return s;
}

HighwayState highway_decode(int s, int lanes, int cells)
{
    HighwayState st;
    st.cars.assign(lanes, 0);
    for (int l = lanes - 1; l >= 0; --l) {
        st.cars[l] = s % cells;
        s /= cells;
    }
    st.lane = s % lanes;
    st.speed = s / lanes;
    return st;
}

namespace {

using Traffic = std::vector<std::pair<std::vector<int>, double>>;

/** Checks @p h; @p appear gets the per-lane appearance probabilities (defaulted when not given). */
bool check_highway(const HighwayParams &h, std::vector<double> &appear, std::string &err)
{
    const int L = h.lanes, G = h.cells;
    if (L < 1 || L > 6)
        return err = "--lanes must be in 1..6", false;
    if (G < 3 || G > 32)
        return err = "--cells must be in 3..32", false;
    double states = 2.0 * L * std::pow(static_cast<double>(G), L);
    if (states > 2e6)
        return err = "--lanes/--cells give " + std::to_string(static_cast<long long>(states)) +
                     " states; at most 2000000", false;
    if (h.car_size < 1 || G - 2 * h.car_size < 1)
        return err = "--car-size must be in 1.." + std::to_string((G - 1) / 2) +
                     " (the collision zone must lie inside the lane)", false;
    appear = h.appear;
    if (appear.empty())
        appear = L == 3 ? std::vector<double>{0.4, 0.6, 0.8} : std::vector<double>(L, 0.5);
    if (static_cast<int>(appear.size()) != L)
        return err = "--appear needs one probability per lane (" + std::to_string(L) + ")", false;
    for (double a : appear)
        if (!(a >= 0.0 && a <= 1.0))
            return err = "--appear probabilities must be in [0, 1]", false;
    if (!(h.lane_success >= 0.0 && h.lane_success <= 1.0) ||
        !(h.speed_success >= 0.0 && h.speed_success <= 1.0))
        return err = "--lane-success and --speed-success must be in [0, 1]", false;
    if (!(h.discount > 0.0 && h.discount <= 1.0))
        return err = "--discount must be in (0, 1]", false;
    if (h.horizon < 1 || h.horizon > 1000000)
        return err = "--horizon must be in 1..1000000", false;
    if (h.drivers.empty())
        return err = "--drivers needs at least one of fast, safe, demolition", false;
    return true;
}

/** Sizes, names, start state; phi zeroed. */
void highway_header(const HighwayParams &h, Problem &p)
{
    const int L = h.lanes, G = h.cells;
    p = Problem();
    p.kind = "highway";
    p.num_states = static_cast<int>(2.0 * L * std::pow(static_cast<double>(G), L));
    p.num_actions = 5;
    p.num_features = 1 + L + 2;
    p.discount = h.discount;
    p.horizon = h.horizon;
    p.action_names = {"Keep", "Left", "Right", "Faster", "Slower"};
    p.feature_names.push_back("Collision");
    for (int l = 0; l < L; ++l)
        p.feature_names.push_back("Lane" + std::to_string(l));
    p.feature_names.push_back("SpeedSlow");
    p.feature_names.push_back("SpeedFast");
    p.support = FeatureSupport::kState;
    p.phi.assign(static_cast<size_t>(p.num_states) * p.num_features, 0.0);
    p.start.assign(p.num_states, 0.0);
    p.start[highway_encode({0, L / 2, std::vector<int>(L, 0)}, L, G)] = 1.0;
}

/** State @p s's name and features. */
void highway_state(const HighwayParams &h, int s, const HighwayState &st, Problem &p)
{
    const int L = h.lanes, G = h.cells, F = p.num_features;
    const int zone_lo = G - 2 * h.car_size, zone_hi = G - 2;
    std::string name = std::string("speed=") + (st.speed ? "fast" : "slow") +
                       " lane=" + std::to_string(st.lane) + " cars=";
    for (int l = 0; l < L; ++l)
        name += (l ? "," : "") + std::to_string(st.cars[l]);
    p.state_names.push_back(name);
    double *f = &p.phi[static_cast<size_t>(s) * F];
    int mine = st.cars[st.lane];
    f[0] = (mine >= zone_lo && mine <= zone_hi) ? 1.0 : 0.0;
    f[1 + st.lane] = 1.0;
    f[1 + L + st.speed] = 1.0;
}

/**
 * The other cars' next positions with their probabilities: everyone present
 * moves closer by the current speed; at most one empty lane gets a new car
 * (their code's reading, which gives the probability of two or more arrivals
 * to "no arrival").
 */
Traffic highway_traffic(const HighwayState &st, const std::vector<double> &appear, int L, int G)
{
    std::vector<int> moved(L);
    for (int l = 0; l < L; ++l) {
        int y = st.cars[l];
        if (y > 0) {
            y += st.speed + 1;
            if (y > G - 1)
                y = 0;
        }
        moved[l] = y;
    }
    Traffic traffic;
    double total = 0.0;
    for (int l = 0; l < L; ++l) {
        if (st.cars[l] != 0)
            continue;
        double q = appear[l];
        for (int o = 0; o < L; ++o)
            if (o != l && st.cars[o] == 0)
                q *= 1.0 - appear[o];
        std::vector<int> y = moved;
        y[l] = 1;
        traffic.emplace_back(y, q);
        total += q;
    }
    traffic.emplace_back(moved, 1.0 - total);
    return traffic;
}

/** The five rows of state @p s: the agent's change (which may fail when fast) times the traffic. */
void highway_rows(const HighwayParams &h, int s, const HighwayState &st, const Traffic &traffic, Problem &p)
{
    const int L = h.lanes, G = h.cells;
    for (int a = 0; a < 5; ++a) {
        int speed = st.speed, lane = st.lane;
        double success = 1.0;
        switch (a) {
        case kLeft: lane = std::max(0, lane - 1); break;
        case kRight: lane = std::min(L - 1, lane + 1); break;
        case kFaster: speed = 1; break;
        case kSlower: speed = 0; break;
        default: break;
        }
        if (st.speed == 1 && (a == kLeft || a == kRight))
            success = h.lane_success;
        if (st.speed == 1 && (a == kFaster || a == kSlower))
            success = h.speed_success;
        std::vector<std::pair<int, double>> out;
        for (const auto &[cars, q] : traffic) {
            out.emplace_back(highway_encode({speed, lane, cars}, L, G), q * success);
            out.emplace_back(highway_encode({st.speed, st.lane, cars}, L, G), q * (1.0 - success));
        }
        p.add_row(s, a, out);
    }
}

/** One behaviour per --drivers name. */
bool highway_drivers(const HighwayParams &h, Problem &p, std::string &err)
{
    const int L = h.lanes, F = p.num_features;
    for (const std::string &d : h.drivers) {
        std::vector<double> w(F, 0.0);
        std::string desc;
        if (d == "fast") {
            w[0] = -1.0;
            w[F - 1] = 0.1;
            desc = "avoids collisions, prefers the fast speed";
        } else if (d == "safe") {
            w[0] = -1.0;
            w[L] = 0.1;
            desc = "avoids collisions, prefers the right-most lane";
        } else if (d == "demolition") {
            w[0] = 1.0;
            w[F - 1] = 0.1;
            desc = "seeks collisions, prefers the fast speed";
        } else {
            return err = "--drivers: unknown driver '" + d + "' (fast, safe, demolition)", false;
        }
        for (const Behaviour &b : p.behaviours)
            if (b.name == d)
                return err = "--drivers: '" + d + "' given twice", false;
        p.behaviours.push_back({d, desc, w});
    }
    return true;
}

}  // namespace

bool make_highway(const HighwayParams &h, Problem &p, std::string &err)
{
    std::vector<double> appear;
    if (!check_highway(h, appear, err))
        return false;
    highway_header(h, p);
    for (int s = 0; s < p.num_states; ++s) {
        HighwayState st = highway_decode(s, h.lanes, h.cells);
        highway_state(h, s, st, p);
        highway_rows(h, s, st, highway_traffic(st, appear, h.lanes, h.cells), p);
    }
    return highway_drivers(h, p, err);
}

}  // namespace memtirl::problem
