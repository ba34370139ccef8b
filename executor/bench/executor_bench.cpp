// Costs of the executor's per-message work: checking and decoding untrusted
// bytes, copying a world, mapping it to an MDP state. Prints medians.
#include <benchmark/benchmark.h>

#include <cstring>
#include <string>
#include <vector>

#include "memtirl/executor.h"

namespace {

std::vector<uint8_t> model_bytes(int nb, int ndemos)
{
    std::vector<std::vector<int8_t>> pol(nb, std::vector<int8_t>(OM_NUM_STATES, 2));
    std::vector<std::vector<double>> w(nb, std::vector<double>(OM_NUM_FEATURES, 0.1));
    std::vector<memtirl_learned_behaviour_t> b(nb);
    for (int i = 0; i < nb; ++i) {
        b[i] = memtirl_learned_behaviour_t{};
        b[i].name = const_cast<char *>("behaviour");
        b[i].num_features = OM_NUM_FEATURES;
        b[i].weights = w[i].data();
        b[i].mixture_weight = 1.0 / nb;
        b[i].num_states = OM_NUM_STATES;
        b[i].policy = pol[i].data();
    }
    std::vector<int64_t> ids(ndemos, 1);
    std::vector<int32_t> as(ndemos, 0);
    memtirl_learned_model_t m{};
    m.method = const_cast<char *>("bench");
    m.error = const_cast<char *>("");
    m.num_behaviours = nb;
    m.behaviours = b.data();
    m.num_demos = ndemos;
    m.demo_ids = ids.data();
    m.assignment = as.data();
    std::vector<uint8_t> buf(memtirl_learned_model_t_encoded_size(&m));
    memtirl_learned_model_t_encode(buf.data(), 0, (int)buf.size(), &m);
    return buf;
}

void BM_ModelFromBytes(benchmark::State &state)
{
    std::vector<uint8_t> buf = model_bytes((int)state.range(0), (int)state.range(1));
    static ex_model_t m;
    char err[200];
    for (auto _ : state) {
        int rc = ex_model_from_bytes(buf.data(), buf.size(), &m, err, sizeof err);
        benchmark::DoNotOptimize(rc);
    }
    state.counters["bytes"] = (double)buf.size();
}
BENCHMARK(BM_ModelFromBytes)->Args({2, 0})->Args({16, 20000});

struct World {
    std::vector<memtirl_onion_t> onions;
    std::vector<int32_t> list;
    memtirl_world_state_t m{};
    std::vector<uint8_t> bytes;
    explicit World(int n)
    {
        for (int i = 0; i < n; ++i) {
            memtirl_onion_t o{};
            o.id = 100 + i;
            o.location = OM_ONION_CONVEYOR;
            o.prediction = (int8_t)(i % 3);
            onions.push_back(o);
            if (i % 3 == 0)
                list.push_back(o.id);
        }
        m.gripper_location = OM_GRIPPER_HOME;
        m.held_onion = -1;
        m.list_status = OM_LIST_NOT_EMPTY;
        m.num_onions = n;
        m.onions = onions.data();
        m.list_length = (int32_t)list.size();
        m.blemished_list = list.data();
        bytes.resize(memtirl_world_state_t_encoded_size(&m));
        memtirl_world_state_t_encode(bytes.data(), 0, (int)bytes.size(), &m);
    }
};

// What the WORLD_STATE handler does per message: check, decode, validate, copy.
void BM_WorldMessage(benchmark::State &state)
{
    World w((int)state.range(0));
    ex_world_t out;
    char err[200];
    for (auto _ : state) {
        memtirl_world_state_t m;
        int rc = ex_world_check_encoding(w.bytes.data(), w.bytes.size(), err, sizeof err);
        rc |= memtirl_world_state_t_decode(w.bytes.data(), 0, (int)w.bytes.size(), &m) < 0;
        rc |= ex_world_from_msg(&m, &out, err, sizeof err);
        memtirl_world_state_t_decode_cleanup(&m);
        benchmark::DoNotOptimize(rc);
    }
}
BENCHMARK(BM_WorldMessage)->Arg(8)->Arg(64);

void BM_MapState(benchmark::State &state)
{
    World w(64);
    ex_world_t x;
    char err[200];
    ex_world_from_msg(&w.m, &x, err, sizeof err);
    ex_focus_t f;
    ex_focus_set(&f, 100, 1);
    ex_inspected_t in;
    ex_inspected_clear(&in);
    for (int i = 0; i < EX_MAX_INSPECTED; ++i)
        ex_inspected_add(&in, 1000 + i);
    for (auto _ : state) {
        int s;
        benchmark::DoNotOptimize(ex_map_state(&x, &f, &in, &s));
        benchmark::DoNotOptimize(s);
    }
}
BENCHMARK(BM_MapState);

} // namespace

BENCHMARK_MAIN();
