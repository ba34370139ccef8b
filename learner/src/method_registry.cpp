// The method registry: one line per method. To add one, declare its factory
// (std::unique_ptr<Method> make_x()) in a header, include it, and add
// {"name", &make_x} to kMethods. Baselines compiled from src/baselines/ should
// sit inside #if MEMTIRL_HAVE_BASELINES so the library also builds without them.
#include <utility>

#include "memtirl/learner/method.hpp"
#include "method_factories.hpp"
#if MEMTIRL_HAVE_BASELINES
#include "memtirl/learner/baselines/dpm_birl.hpp"
#include "memtirl/learner/baselines/em_mlirl.hpp"
#endif

namespace memtirl::learner {

namespace {
struct Entry {
    const char *name;
    std::unique_ptr<Method> (*make)();
};
const Entry kMethods[] = {
    {"maxent", &make_maxent_method},
    {"memtirl", &make_memtirl_method},
#if MEMTIRL_HAVE_BASELINES
    {"emmlirl", &make_em_mlirl_method},
    {"dpmbirl", &make_dpm_birl_method},
#endif
};
} // namespace

std::unique_ptr<Method> make_method(const std::string &name)
{
    for (const Entry &e : kMethods)
        if (name == e.name)
            return e.make();
    return nullptr;
}

std::vector<std::string> method_names()
{
    std::vector<std::string> names;
    for (const Entry &e : kMethods)
        names.emplace_back(e.name);
    return names;
}

} // namespace memtirl::learner
