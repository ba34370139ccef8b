// Expert and learned models as memtirl::learned_model_t; model files are the
// exact LCM encoding so that C code can decode them without this library.
#include "memtirl/learner/model_file.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "memtirl/learner/solvers.hpp"

extern "C" {
#include "memtirl/behaviours.h"
#include "memtirl/msg_file.h"
#include "memtirl/wire_check.h"
}

namespace memtirl::learner {

Expected<std::vector<Behaviour>> load_behaviours(const std::string &path)
{
    om_behaviour_set_t set;
    if (path.empty()) {
        om_behaviours_default(&set);
    } else {
        char err[512] = "";
        if (om_behaviours_load(path.c_str(), &set, err, sizeof err) != 0)
            return Status::invalid(err[0] ? err : ("cannot load behaviours from " + path));
    }
    if (set.count <= 0)
        return Status::invalid("no behaviours in " + (path.empty() ? std::string("defaults") : path));
    std::vector<Behaviour> out(set.count);
    for (int i = 0; i < set.count; ++i) {
        out[i].name = set.items[i].name;
        out[i].description = set.items[i].description;
        out[i].theta = Eigen::Map<const Eigen::VectorXd>(set.items[i].weights, OM_NUM_FEATURES);
    }
    return out;
}

Expected<std::vector<Behaviour>> load_behaviours(const std::string &path, int num_features)
{
    if (path.empty()) {
        if (num_features != OM_NUM_FEATURES)
            return Status::invalid("the embedded behaviours have " + std::to_string(OM_NUM_FEATURES) +
                                   " weights, the MDP has " + std::to_string(num_features) +
                                   " features: give a behaviours file");
        return load_behaviours(path);
    }
    om_behaviour_list_t list;
    char err[512] = "";
    if (om_behaviours_load_k(path.c_str(), num_features, &list, err, sizeof err) != 0)
        return Status::invalid(err[0] ? err : ("cannot load behaviours from " + path));
    std::vector<Behaviour> out(list.count);
    for (int i = 0; i < list.count; ++i) {
        out[i].name = list.names[i];
        out[i].description = list.descriptions[i];
        out[i].theta = Eigen::Map<const Eigen::VectorXd>(list.weights + (size_t)i * num_features, num_features);
    }
    om_behaviour_list_free(&list);
    return out;
}

static Status check_sizes(const TabularMdp &mdp, int behaviours)
{
    if (behaviours <= 0 || behaviours > memtirl::learned_model_t::MAX_BEHAVIOURS)
        return Status::invalid("a model holds 1.." +
                               std::to_string(memtirl::learned_model_t::MAX_BEHAVIOURS) +
                               " behaviours");
    if (mdp.num_features > memtirl::learned_behaviour_t::MAX_FEATURES ||
        mdp.num_states > memtirl::learned_behaviour_t::MAX_STATES)
        return Status::invalid("the MDP is too large for learned_behaviour_t");
    return Status::ok();
}

static Expected<memtirl::learned_behaviour_t> make_behaviour(const TabularMdp &mdp,
                                                             const std::string &name,
                                                             const Eigen::VectorXd &theta,
                                                             double mixture, int assigned,
                                                             const std::vector<int8_t> *table)
{
    memtirl::learned_behaviour_t b;
    b.name = name;
    b.num_features = mdp.num_features;
    b.weights.assign(theta.data(), theta.data() + theta.size());
    b.mixture_weight = mixture;
    b.num_assigned = assigned;
    b.num_states = mdp.num_states;
    if (table && static_cast<int>(table->size()) == mdp.num_states) {
        b.policy = *table;
    } else {
        Expected<ValueFunction> vf = optimal_policy(mdp, theta);
        if (!vf)
            return vf.status();
        Expected<std::vector<int8_t>> t = policy_table(mdp, vf->policy);
        if (!t)
            return t.status();
        b.policy = std::move(*t);
    }
    return b;
}

Expected<memtirl::learned_model_t> expert_model(const TabularMdp &mdp,
                                                const std::vector<Behaviour> &experts)
{
    Status st = check_sizes(mdp, static_cast<int>(experts.size()));
    if (!st)
        return st;
    memtirl::learned_model_t m{};
    m.method = "experts";
    m.status = memtirl::learned_model_t::STATUS_OK;
    m.num_behaviours = static_cast<int32_t>(experts.size());
    for (const Behaviour &e : experts) {
        if (!(st = check_theta(mdp, e.theta)))
            return Status::invalid("behaviour '" + e.name + "': " + st.message());
        Expected<memtirl::learned_behaviour_t> b =
            make_behaviour(mdp, e.name, e.theta, 1.0 / experts.size(), 0, nullptr);
        if (!b)
            return b.status();
        m.behaviours.push_back(std::move(*b));
    }
    m.num_demos = 0;
    return m;
}

Expected<memtirl::learned_model_t> model_from_result(const TabularMdp &mdp,
                                                     const MultiTaskResult &result,
                                                     const std::vector<int64_t> &demo_ids)
{
    Status st = check_sizes(mdp, static_cast<int>(result.behaviours.size()));
    if (!st)
        return st;
    if (demo_ids.size() != result.assignment.size())
        return Status::invalid("one demonstration id per assignment is needed");
    if (demo_ids.size() > (size_t)memtirl::learned_model_t::MAX_DEMOS)
        return Status::invalid("too many demonstrations for learned_model_t");
    memtirl::learned_model_t m{};
    m.method = result.method;
    m.status = memtirl::learned_model_t::STATUS_OK;
    m.iterations = result.iterations;
    m.seconds = result.seconds;
    m.objective = result.objective;
    m.num_behaviours = static_cast<int32_t>(result.behaviours.size());
    for (size_t d = 0; d < result.behaviours.size(); ++d) {
        const LearnedBehaviour &lb = result.behaviours[d];
        Expected<memtirl::learned_behaviour_t> b =
            make_behaviour(mdp, "behaviour-" + std::to_string(d), lb.theta, lb.mixture_weight,
                           static_cast<int>(lb.demos.size()), &lb.policy);
        if (!b)
            return b.status();
        m.behaviours.push_back(std::move(*b));
    }
    m.num_demos = static_cast<int32_t>(demo_ids.size());
    m.demo_ids = demo_ids;
    m.assignment.assign(result.assignment.begin(), result.assignment.end());
    return m;
}

Status validate_model(const memtirl::learned_model_t &m)
{
    if (m.num_behaviours < 0 || m.num_behaviours > memtirl::learned_model_t::MAX_BEHAVIOURS ||
        (int)m.behaviours.size() != m.num_behaviours)
        return Status::invalid("model: bad number of behaviours");
    if (m.num_demos < 0 || m.num_demos > memtirl::learned_model_t::MAX_DEMOS ||
        (int)m.demo_ids.size() != m.num_demos || (int)m.assignment.size() != m.num_demos)
        return Status::invalid("model: bad number of demonstrations");
    for (int32_t a : m.assignment)
        if (a < 0 || a >= m.num_behaviours)
            return Status::invalid("model: assignment refers to a missing behaviour");
    for (const memtirl::learned_behaviour_t &b : m.behaviours) {
        if (b.num_features < 0 || b.num_features > memtirl::learned_behaviour_t::MAX_FEATURES ||
            (int)b.weights.size() != b.num_features)
            return Status::invalid("model: behaviour '" + b.name + "' has bad weights");
        for (double w : b.weights)
            if (!std::isfinite(w))
                return Status::invalid("model: behaviour '" + b.name + "' has a non-finite weight");
        if (b.num_states < 0 || b.num_states > memtirl::learned_behaviour_t::MAX_STATES ||
            (int)b.policy.size() != b.num_states)
            return Status::invalid("model: behaviour '" + b.name + "' has a bad policy table");
        for (int8_t a : b.policy)
            if (a < -1)
                return Status::invalid("model: behaviour '" + b.name + "' has a bad action");
        if (!std::isfinite(b.mixture_weight) || b.mixture_weight < 0.0 || b.mixture_weight > 1.0)
            return Status::invalid("model: behaviour '" + b.name + "' has a bad mixture weight");
    }
    return Status::ok();
}

Status check_model_encoding(const void *buf, size_t len)
{
    if (!buf)
        return Status::invalid("malformed learned_model_t: no bytes");
    memtirl_wire_error_t e;
    if (memtirl_wire_check_learned_model_t(static_cast<const uint8_t *>(buf), len, &e) != MEMTIRL_WIRE_OK)
        return Status::invalid(std::string("malformed learned_model_t: ") + e.message);
    return Status::ok();
}

Status write_model_file(const std::string &path, const memtirl::learned_model_t &model)
{
    Status st = validate_model(model);
    if (!st)
        return st;
    int size = model.getEncodedSize();
    std::vector<char> buf(size);
    if (model.encode(buf.data(), 0, size) != size)
        return Status::error(ErrorCode::kInternal, "LCM encoding failed");
    std::string tmp = path + ".tmp";
    FILE *f = std::fopen(tmp.c_str(), "wb");
    if (!f)
        return Status::error(ErrorCode::kIo, tmp + ": " + std::strerror(errno));
    bool ok = std::fwrite(buf.data(), 1, buf.size(), f) == buf.size();
    ok = (std::fclose(f) == 0) && ok;
    if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::string why = std::strerror(errno);
        std::remove(tmp.c_str());
        return Status::error(ErrorCode::kIo, path + ": " + why);
    }
    return Status::ok();
}

Expected<memtirl::learned_model_t> read_model_file(const std::string &path)
{
    // The shared reader: one size limit for every model file, and the
    // generated wire check (LCM's C++ decoder trusts the string and array
    // lengths it reads).
    uint8_t *raw = nullptr;
    size_t len = 0;
    char why[600];
    const memtirl_msg_file_result_t r = memtirl_model_file_read(path.c_str(), &raw, &len, nullptr, why, sizeof why);
    if (r == MEMTIRL_MSG_FILE_UNREADABLE) return Status::error(ErrorCode::kIo, why);
    if (r != MEMTIRL_MSG_FILE_OK) return Status::invalid(why);
    std::vector<uint8_t> buf(raw, raw + len);
    std::free(raw);
    memtirl::learned_model_t m;
    if (m.decode(buf.data(), 0, static_cast<int>(buf.size())) != static_cast<int>(buf.size()))
        return Status::invalid(path + ": not an LCM-encoded learned_model_t");
    Status st = validate_model(m);
    if (!st)
        return Status::invalid(path + ": " + st.message());
    return m;
}

} // namespace memtirl::learner
