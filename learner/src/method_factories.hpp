// Factories of the methods implemented in this folder (private header).
#ifndef MEMTIRL_LEARNER_METHOD_FACTORIES_HPP
#define MEMTIRL_LEARNER_METHOD_FACTORIES_HPP

#include <memory>

#include "memtirl/learner/method.hpp"

namespace memtirl::learner {
std::unique_ptr<Method> make_maxent_method();
std::unique_ptr<Method> make_memtirl_method();
} // namespace memtirl::learner
#endif
