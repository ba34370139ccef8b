// The C++ side of bench/solve_overhead.py: median CPU time of one soft-VI +
// forward pass (what memtirl.soft_occupancy does) over the mdp's horizon,
// weights all 0.1, on a memtirl-mdp file or the onion MDP.
//   memtirl_python_overhead_bench (onion | FILE) REPEATS
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "memtirl/learner/solvers.hpp"
#include "memtirl/learner/tabular_mdp.hpp"

using namespace memtirl::learner;

static double cpu_now()
{
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        std::fprintf(stderr, "usage: %s (onion | MDP_FILE) REPEATS\n", argv[0]);
        return 64;
    }
    std::string src = argv[1];
    Expected<TabularMdp> m = src == "onion" ? onion_mdp(1) : load_mdp(src);
    if (!m) {
        std::fprintf(stderr, "%s\n", m.error().c_str());
        return 65;
    }
    int repeats = std::max(1, std::atoi(argv[2]));
    Eigen::VectorXd theta = Eigen::VectorXd::Constant(m->num_features, 0.1);
    std::vector<double> t;
    double check = 0.0;
    for (int i = 0; i < repeats; ++i) {
        double a = cpu_now();
        Expected<SoftValueResult> sv = soft_value_iteration(*m, theta, m->horizon, 1.0);
        if (!sv)
            return 70;
        Expected<Visitation> v = forward_visitation(*m, sv->log_policy, m->start, m->horizon);
        if (!v)
            return 70;
        t.push_back(cpu_now() - a);
        check += v->features.sum();
    }
    std::sort(t.begin(), t.end());
    std::printf("%.9f %.17g\n", t[t.size() / 2], check / repeats);
    return 0;
}
