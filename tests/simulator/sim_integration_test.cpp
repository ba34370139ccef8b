// Integration tests: start the real memtirl-sim, talk to it over LCM on a
// port of our own (7610-7629, ttl=0), and check what it publishes.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <lcm/lcm.h>

#include "memtirl/bus_lcm.hpp"
#include "memtirl/sim/octomap_c.h"
#include "memtirl_arm_command_t.h"
#include "memtirl_arm_result_t.h"
#include "memtirl_batch_result_t.h"
#include "memtirl_ground_truth_t.h"
#include "memtirl_sim_control_t.h"
#include "memtirl_sim_status_t.h"
#include "memtirl/wire_check.h"
#include "memtirl_workspace_octomap_t.h"
#include "memtirl_world_state_t.h"

MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_arm_command_t)
MEMTIRL_BUS_DEFINE_PUBLISH(memtirl_sim_control_t)

namespace {

std::string url_for(int port) { return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0"; }

double now_s()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A child process with its output in a log file (ctest must not wait on
// inherited pipes).
class Process {
public:
    Process(const std::vector<std::string> &args, const std::string &log)
    {
        pid_ = fork();
        if (pid_ == 0) {
            const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            const int devnull = open("/dev/null", O_RDONLY);
            if (fd >= 0) {
                dup2(fd, 1);
                dup2(fd, 2);
            }
            if (devnull >= 0)
                dup2(devnull, 0);
            std::vector<char *> argv;
            for (const auto &a : args)
                argv.push_back(const_cast<char *>(a.c_str()));
            argv.push_back(nullptr);
            execv(argv[0], argv.data());
            _exit(127);
        }
    }
    ~Process()
    {
        if (pid_ > 0 && running()) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
    }
    bool running()
    {
        if (pid_ <= 0 || exited_)
            return false;
        int st;
        if (waitpid(pid_, &st, WNOHANG) == pid_) {
            exited_ = true;
            status_ = st;
            return false;
        }
        return true;
    }
    // SIGTERM, then the exit code (-1 if it had to be killed).
    int stop()
    {
        if (!running())
            return exited_ && WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
        kill(pid_, SIGTERM);
        const double end = now_s() + 10;
        while (now_s() < end) {
            if (!running())
                return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
            usleep(10000);
        }
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        exited_ = true;
        return -1;
    }

private:
    pid_t pid_ = -1;
    bool exited_ = false;
    int status_ = 0;
};

struct Status {
    int64_t run_id = -1, seed = -1, commands_received = 0, commands_rejected = 0;
    int64_t wire_rejected[MEMTIRL_WIRE_NUM_COUNTERS] = {};
    double sim_time = -1, rtf = 0;
    int paused = 0;
    int n = 0;
};

struct WorldState {
    int64_t run_id = -1, sim_utime = -1, seq = -1;
    int32_t batch_id = -1;
    int lockstep = 0;
    int32_t held = -1, num_onions = 0;
    int gripper = -1, list_status = -1, arm_busy = 0;
    int n = 0;
};

class Bus {
public:
    // The simulator under test inherits $MEMTIRL_KEY_FILE; so does this bus.
    explicit Bus(int port) : url_(url_for(port)), auth_(open_auth()), lcm_(lcm_create(url_.c_str()))
    {
        memtirl_bus_subscribe(auth_.get(), lcm_, "SIM_STATUS", &Bus::on_status, this);
        memtirl_bus_subscribe(auth_.get(), lcm_, "WORLD_STATE", &Bus::on_ws, this);
        memtirl_bus_subscribe(auth_.get(), lcm_, "ARM_RESULT", &Bus::on_result, this);
        memtirl_bus_subscribe(auth_.get(), lcm_, "WORKSPACE_OCTOMAP", &Bus::on_map, this);
    }
    static memtirl::BusAuthPtr open_auth()
    {
        char err[512];
        memtirl::BusAuthPtr a(memtirl_bus_auth_from_options(nullptr, 0, err, sizeof err));
        if (!a) {
            std::fprintf(stderr, "sim_integration_tests: %s\n", err);
            std::abort();
        }
        return a;
    }
    memtirl_bus_auth_t *auth() { return auth_.get(); }
    ~Bus() { lcm_destroy(lcm_); }
    Bus(const Bus &) = delete;
    Bus &operator=(const Bus &) = delete;

    const std::string &url() const { return url_; }
    lcm_t *lcm() { return lcm_; }

    // Handles traffic until pred() holds or the timeout passes.
    bool wait_for(const std::function<bool()> &pred, double timeout)
    {
        const double end = now_s() + timeout;
        while (!pred()) {
            const double left = end - now_s();
            if (left <= 0)
                return false;
            pollfd pfd{lcm_get_fileno(lcm_), POLLIN, 0};
            if (poll(&pfd, 1, static_cast<int>(left * 1000) + 1) > 0)
                lcm_handle(lcm_);
        }
        return true;
    }

    void send_command(int64_t id, int action, int32_t target)
    {
        memtirl_arm_command_t c{};
        c.command_id = id;
        c.action = static_cast<int8_t>(action);
        c.target_onion = target;
        memtirl_arm_command_t_publish_signed(auth_.get(), lcm_, "ARM_COMMAND", &c);
    }
    void send_control(int command, int64_t seed = 0, double speed = 0, int64_t until_sim_utime = 0)
    {
        memtirl_sim_control_t c{};
        c.command = static_cast<int8_t>(command);
        c.seed = seed;
        c.speed = speed;
        c.until_sim_utime = until_sim_utime;
        memtirl_sim_control_t_publish_signed(auth_.get(), lcm_, "SIM_CONTROL", &c);
    }
    // Waits for the ARM_RESULT of command id.
    bool result_of(int64_t id, memtirl_arm_result_t *out, double timeout)
    {
        bool found = false;
        wait_for(
            [&] {
                for (const auto &r : results)
                    if (r.command_id == id) {
                        *out = r;
                        found = true;
                    }
                return found;
            },
            timeout);
        return found;
    }

    Status status;
    WorldState ws;
    std::vector<memtirl_arm_result_t> results; // detail not kept
    std::vector<uint8_t> map;
    double map_resolution = 0;
    int maps = 0;

private:
    static void on_status(const lcm_recv_buf_t *rb, const char *, void *u)
    {
        auto *b = static_cast<Bus *>(u);
        memtirl_sim_status_t m;
        if (memtirl_sim_status_t_decode(rb->data, 0, static_cast<int>(rb->data_size), &m) < 0)
            return;
        b->status.run_id = m.run_id;
        b->status.seed = m.seed;
        b->status.sim_time = m.sim_time;
        b->status.rtf = m.real_time_factor;
        b->status.paused = m.paused;
        b->status.commands_received = m.commands_received;
        b->status.commands_rejected = m.commands_rejected;
        std::memcpy(b->status.wire_rejected, m.wire_rejected, sizeof b->status.wire_rejected);
        b->status.n++;
        memtirl_sim_status_t_decode_cleanup(&m);
    }
    static void on_ws(const lcm_recv_buf_t *rb, const char *, void *u)
    {
        auto *b = static_cast<Bus *>(u);
        memtirl_world_state_t m;
        if (memtirl_world_state_t_decode(rb->data, 0, static_cast<int>(rb->data_size), &m) < 0)
            return;
        b->ws.run_id = m.run_id;
        b->ws.sim_utime = m.sim_utime;
        b->ws.seq = m.seq;
        b->ws.batch_id = m.batch_id;
        b->ws.lockstep = m.lockstep;
        b->ws.held = m.held_onion;
        b->ws.num_onions = m.num_onions;
        b->ws.gripper = m.gripper_location;
        b->ws.list_status = m.list_status;
        b->ws.arm_busy = m.arm_busy;
        b->ws.n++;
        memtirl_world_state_t_decode_cleanup(&m);
    }
    static void on_result(const lcm_recv_buf_t *rb, const char *, void *u)
    {
        auto *b = static_cast<Bus *>(u);
        memtirl_arm_result_t m;
        if (memtirl_arm_result_t_decode(rb->data, 0, static_cast<int>(rb->data_size), &m) < 0)
            return;
        memtirl_arm_result_t keep = m;
        keep.detail = nullptr;
        b->results.push_back(keep);
        memtirl_arm_result_t_decode_cleanup(&m);
    }
    static void on_map(const lcm_recv_buf_t *rb, const char *, void *u)
    {
        auto *b = static_cast<Bus *>(u);
        memtirl_workspace_octomap_t m;
        if (memtirl_workspace_octomap_t_decode(rb->data, 0, static_cast<int>(rb->data_size), &m) < 0)
            return;
        b->map.assign(m.data, m.data + m.num_bytes);
        b->map_resolution = m.resolution;
        b->maps++;
        memtirl_workspace_octomap_t_decode_cleanup(&m);
    }

    std::string url_;
    memtirl::BusAuthPtr auth_;
    lcm_t *lcm_;
};

std::string log_path(const char *name) { return std::string(MEMTIRL_TEST_TMPDIR) + "/" + name + ".log"; }

std::vector<std::string> sim_args(const Bus &bus, std::vector<std::string> extra)
{
    std::vector<std::string> a = {MEMTIRL_SIM_BINARY, "--lcm-url", bus.url()};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
}

} // namespace

TEST(SimProcess, StatusPickAndCleanExit)
{
    Bus bus(7610);
    Process sim(sim_args(bus, {"--speed", "0", "--seed", "3"}), log_path("status_pick"));
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.n > 0; }, 15)) << "no SIM_STATUS";
    EXPECT_EQ(bus.status.seed, 3);
    ASSERT_TRUE(bus.wait_for([&] { return bus.ws.num_onions == 8; }, 5));
    bus.send_command(1, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION, -1);
    memtirl_arm_result_t r;
    ASSERT_TRUE(bus.result_of(1, &r, 5));
    ASSERT_EQ(r.status, MEMTIRL_ARM_RESULT_T_STATUS_OK);
    const int32_t id = r.target_onion;
    bus.send_command(2, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, id);
    ASSERT_TRUE(bus.result_of(2, &r, 20));
    EXPECT_EQ(r.status, MEMTIRL_ARM_RESULT_T_STATUS_OK);
    EXPECT_EQ(r.target_onion, id);
    EXPECT_GT(r.duration, 1.0);
    // A WORLD_STATE follows the result at once.
    ASSERT_TRUE(bus.wait_for([&] { return bus.ws.held == id && bus.ws.arm_busy == 0; }, 2));
    EXPECT_EQ(bus.ws.gripper, MEMTIRL_WORLD_STATE_T_GRIPPER_HOME);
    EXPECT_EQ(bus.ws.arm_busy, 0);
    EXPECT_EQ(sim.stop(), 0);
}

// An ARM_COMMAND with one byte after its last field was executed before the
// wire checks (LCM's decoder ignores trailing bytes); now it is refused and
// counted as "trailing", and the same command without the byte is executed.
// Everything is signed, so that the wire checks (after the signature) see it.
TEST(SimProcess, ArmCommandWithTrailingByteIsRefused)
{
    Bus bus(7619);
    Process sim(sim_args(bus, {"--speed", "0"}), log_path("trailing"));
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.n > 0; }, 15));
    memtirl_arm_command_t c{};
    c.command_id = 4242;
    c.action = MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION;
    c.target_onion = -1;
    std::vector<uint8_t> buf(static_cast<size_t>(memtirl_arm_command_t_encoded_size(&c)) + 1, 0);
    ASSERT_GT(memtirl_arm_command_t_encode(buf.data(), 0, static_cast<int>(buf.size()) - 1, &c), 0);
    for (int i = 0; i < 3; ++i)
        memtirl_bus_auth_publish(bus.auth(), bus.lcm(), "ARM_COMMAND", buf.data(), buf.size());
    // A 36-byte command cut inside target_onion, and a wrong fingerprint.
    memtirl_bus_auth_publish(bus.auth(), bus.lcm(), "ARM_COMMAND", buf.data(), 34);
    buf[0] ^= 1;
    memtirl_bus_auth_publish(bus.auth(), bus.lcm(), "SIM_CONTROL", buf.data(), buf.size() - 1);
    memtirl_arm_result_t r{};
    EXPECT_FALSE(bus.result_of(4242, &r, 1.5)) << "the command with a trailing byte was executed";
    ASSERT_TRUE(bus.wait_for(
        [&] {
            return bus.status.wire_rejected[MEMTIRL_WIRE_TRAILING - 1] == 3 &&
                   bus.status.wire_rejected[MEMTIRL_WIRE_SHORT - 1] == 1 &&
                   bus.status.wire_rejected[MEMTIRL_WIRE_FINGERPRINT - 1] == 1;
        },
        5))
        << "trailing " << bus.status.wire_rejected[MEMTIRL_WIRE_TRAILING - 1] << " short "
        << bus.status.wire_rejected[MEMTIRL_WIRE_SHORT - 1] << " fingerprint "
        << bus.status.wire_rejected[MEMTIRL_WIRE_FINGERPRINT - 1];
    EXPECT_GE(bus.status.commands_rejected, 5);
    ASSERT_TRUE(sim.running());
    // Valid traffic is still served.
    bus.send_command(4243, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION, -1);
    ASSERT_TRUE(bus.result_of(4243, &r, 5)) << "no answer to a valid command";
    EXPECT_EQ(sim.stop(), 0);
}

TEST(SimProcess, SurvivesFiveHundredMalformedCommands)
{
    Bus bus(7611);
    Process sim(sim_args(bus, {"--speed", "0"}), log_path("malformed"));
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.n > 0; }, 15));
    uint64_t x = 0x9E3779B97F4A7C15ull;
    auto next = [&x] {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        return x;
    };
    int garbage = 0;
    for (int i = 0; i < 500; ++i) {
        const int kind = static_cast<int>(next() % 4);
        if (kind < 2) { // garbage bytes on either channel
            std::vector<uint8_t> bytes(next() % 120);
            for (auto &b : bytes)
                b = static_cast<uint8_t>(next());
            // Signed, so that the simulator's own checks see them.
            memtirl_bus_auth_publish(bus.auth(), bus.lcm(), kind ? "ARM_COMMAND" : "SIM_CONTROL",
                                     bytes.data(), bytes.size());
            garbage++;
        } else if (kind == 2) { // well-formed, but any action and onion
            bus.send_command(1000 + i, static_cast<int>(next() % 256) - 128, static_cast<int32_t>(next() % 100) - 50);
        } else { // controls, but never a pause that would stop the clock
            const int cmd = static_cast<int>(next() % 8);
            if (cmd != MEMTIRL_SIM_CONTROL_T_COMMAND_PAUSE)
                bus.send_control(cmd, static_cast<int64_t>(next() % 5) - 1,
                                 static_cast<double>(next() % 3000) - 1000.0);
        }
        if (i % 20 == 0)
            bus.wait_for([] { return false; }, 0.01); // let LCM deliver
    }
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_RESUME);
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_SET_SPEED, 0, 0.0);
    ASSERT_TRUE(sim.running()) << "memtirl-sim died; see " << log_path("malformed");
    // It still answers: a bookkeeping command, retried while a roll or pick
    // from the flood may still be running (BUSY).
    memtirl_arm_result_t r{};
    bool ok = false;
    for (int attempt = 0; attempt < 30 && !ok; ++attempt) {
        const int64_t id = 900000 + attempt;
        bus.send_command(id, MEMTIRL_ARM_COMMAND_T_ACTION_INSPECT_AFTER_PICKING, -1);
        ok = bus.result_of(id, &r, 3) && r.status != MEMTIRL_ARM_RESULT_T_STATUS_BUSY;
    }
    EXPECT_TRUE(ok) << "no non-busy answer";
    const int64_t before = bus.status.n;
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.n > before; }, 3));
    EXPECT_GT(bus.status.commands_rejected, garbage / 4);
    EXPECT_GT(bus.status.commands_received, 100);
    EXPECT_EQ(sim.stop(), 0);
}

TEST(SimProcess, WorkspaceOctomapOverLcmAndToFile)
{
    Bus bus(7612);
    const std::string bt = std::string(MEMTIRL_TEST_TMPDIR) + "/workspace_written.bt";
    std::remove(bt.c_str());
    Process sim(sim_args(bus, {"--speed", "1", "--octomap-publish-period", "0.5", "--write-octomap", bt}),
                log_path("octomap"));
    ASSERT_TRUE(bus.wait_for([&] { return bus.maps > 0; }, 15)) << "no WORKSPACE_OCTOMAP";
    EXPECT_LE(bus.map.size(), static_cast<size_t>(MEMTIRL_WORKSPACE_OCTOMAP_T_MAX_BYTES));
    sim_octomap_t *m = sim_octomap_create(bus.map_resolution);
    ASSERT_EQ(sim_octomap_read(m, bus.map.data(), bus.map.size()), 0);
    EXPECT_GT(sim_octomap_num_leaves(m), 1000u);
    EXPECT_TRUE(sim_octomap_is_occupied(m, 0.3, 0.0, 0.796)); // the belt
    sim_octomap_destroy(m);
#ifdef MEMTIRL_OCTOMAP_SAVE_BINARY
    const std::string saved = std::string(MEMTIRL_TEST_TMPDIR) + "/workspace_saved.bt";
    std::remove(saved.c_str());
    {
        Process saver({MEMTIRL_OCTOMAP_SAVE_BINARY, "--lcm-url", bus.url(), "--output", saved, "--timeout", "10"},
                      log_path("octomap_save"));
        const double end = now_s() + 15;
        while (saver.running() && now_s() < end)
            bus.wait_for([] { return false; }, 0.1);
        EXPECT_EQ(saver.stop(), 0);
    }
    std::ifstream f(saved, std::ios::binary);
    std::string header;
    std::getline(f, header);
    EXPECT_EQ(header, "# Octomap OcTree binary file");
#endif
    EXPECT_EQ(sim.stop(), 0);
    std::ifstream w(bt, std::ios::binary);
    std::string h2;
    std::getline(w, h2);
    EXPECT_EQ(h2, "# Octomap OcTree binary file");
}

TEST(SimProcess, ControlResetPauseSpeed)
{
    Bus bus(7613);
    Process sim(sim_args(bus, {"--speed", "1", "--seed", "1"}), log_path("control"));
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.n > 0; }, 15));
    const int64_t run0 = bus.status.run_id;
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_RESET, 5);
    ASSERT_TRUE(bus.wait_for([&] { return bus.ws.run_id > run0; }, 5));
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.run_id > run0; }, 3));
    EXPECT_EQ(bus.status.seed, 5);
    // Pause: simulated time stops.
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_PAUSE);
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.paused == 1; }, 3));
    const double t0 = bus.status.sim_time;
    int n0 = bus.status.n;
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.n >= n0 + 2; }, 4));
    EXPECT_DOUBLE_EQ(bus.status.sim_time, t0);
    // Resume at speed 0: faster than real time.
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_SET_SPEED, 0, 0.0);
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_RESUME);
    n0 = bus.status.n;
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.n >= n0 + 3; }, 5));
    EXPECT_GT(bus.status.rtf, 5.0);
    EXPECT_GT(bus.status.sim_time, t0 + 5.0);
    EXPECT_EQ(sim.stop(), 0);
}

// Lockstep: the clock holds while the arm is idle (the held state is repeated
// with the same seq), runs a macro-action to its end and no further, runs a
// STEP grant to exactly its time, stops a grant at a batch change, ignores a
// stale grant, and refuses SET_SPEED.
TEST(SimProcess, LockstepClockHoldsUntilCommandOrGrant)
{
    Bus bus(7616);
    Process sim(sim_args(bus, {"--lockstep", "--seed", "2", "--batch-window", "20"}), log_path("lockstep"));
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.n > 0 && bus.ws.n > 0; }, 15));
    EXPECT_EQ(bus.ws.lockstep, 1);
    auto held_for = [&](double seconds) {
        const int64_t t = bus.ws.sim_utime, seq = bus.ws.seq;
        const int n = bus.ws.n;
        bus.wait_for([] { return false; }, seconds);
        EXPECT_EQ(bus.ws.sim_utime, t) << "the clock moved while the arm was idle";
        EXPECT_EQ(bus.ws.seq, seq) << "a new state while holding";
        EXPECT_GT(bus.ws.n, n) << "no repeat of the held state";
    };
    held_for(1.2);
    const int64_t t0 = bus.ws.sim_utime;
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_STEP, 0, 0, t0 + 300000);
    ASSERT_TRUE(bus.wait_for([&] { return bus.ws.sim_utime >= t0 + 300000; }, 5));
    EXPECT_EQ(bus.ws.sim_utime, t0 + 300000);
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_STEP, 0, 0, t0 + 100000); // stale
    held_for(0.8);

    bus.send_command(1, MEMTIRL_ARM_COMMAND_T_ACTION_CLAIM_NEW_ONION, -1);
    memtirl_arm_result_t r;
    ASSERT_TRUE(bus.result_of(1, &r, 5));
    ASSERT_EQ(r.status, MEMTIRL_ARM_RESULT_T_STATUS_OK);
    const int64_t before_pick = bus.ws.sim_utime;
    EXPECT_EQ(before_pick, t0 + 300000) << "a claim takes no simulated time";
    bus.send_command(2, MEMTIRL_ARM_COMMAND_T_ACTION_PICK, r.target_onion);
    ASSERT_TRUE(bus.result_of(2, &r, 30));
    ASSERT_EQ(r.status, MEMTIRL_ARM_RESULT_T_STATUS_OK);
    ASSERT_TRUE(bus.wait_for([&] { return bus.ws.arm_busy == 0 && bus.ws.sim_utime > before_pick; }, 5));
    EXPECT_NEAR((bus.ws.sim_utime - before_pick) / 1e6, r.duration, 0.0011);
    held_for(1.0);

    const int32_t batch = bus.ws.batch_id;
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_STEP, 0, 0, bus.ws.sim_utime + 100000000);
    ASSERT_TRUE(bus.wait_for([&] { return bus.ws.batch_id != batch && bus.ws.arm_busy == 0; }, 30));
    held_for(1.0);
    EXPECT_NEAR(bus.ws.sim_utime / 1e6, 20.0, 0.0011) << "the grant did not stop at the batch change";

    const int64_t rejected = bus.status.commands_rejected;
    bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_SET_SPEED, 0, 1.0);
    EXPECT_TRUE(bus.wait_for([&] { return bus.status.commands_rejected > rejected; }, 3));
    EXPECT_EQ(sim.stop(), 0);
}

TEST(SimProcess, BadOptionsExitWithUsageCode)
{
    Bus bus(7614);
    Process sim(sim_args(bus, {"--onions", "99"}), log_path("bad_options"));
    const double end = now_s() + 10;
    while (sim.running() && now_s() < end)
        usleep(10000);
    EXPECT_EQ(sim.stop(), 64); // EX_USAGE, README.md "Exit codes"
}

namespace {
struct BatchLog {
    std::vector<int32_t> truth_batches, result_batches;
    std::vector<int> truth_blemished, result_blemished, result_onions;
};
void on_truth(const lcm_recv_buf_t *rb, const char *, void *u)
{
    auto *b = static_cast<BatchLog *>(u);
    memtirl_ground_truth_t m;
    if (memtirl_ground_truth_t_decode(rb->data, 0, static_cast<int>(rb->data_size), &m) < 0)
        return;
    int n = 0;
    for (int i = 0; i < m.num_onions; ++i)
        n += m.blemished[i];
    b->truth_batches.push_back(m.batch_id);
    b->truth_blemished.push_back(n);
    memtirl_ground_truth_t_decode_cleanup(&m);
}
void on_batch(const lcm_recv_buf_t *rb, const char *, void *u)
{
    auto *b = static_cast<BatchLog *>(u);
    memtirl_batch_result_t m;
    if (memtirl_batch_result_t_decode(rb->data, 0, static_cast<int>(rb->data_size), &m) < 0)
        return;
    int n = 0;
    for (int i = 0; i < m.num_onions; ++i)
        n += m.blemished[i];
    b->result_batches.push_back(m.batch_id);
    b->result_blemished.push_back(n);
    b->result_onions.push_back(m.num_onions);
    memtirl_batch_result_t_decode_cleanup(&m);
}
} // namespace

TEST(SimProcess, BatchesPublishTruthAndResults)
{
    Bus bus(7615);
    BatchLog log;
    memtirl_bus_subscribe(bus.auth(), bus.lcm(), "GROUND_TRUTH", on_truth, &log);
    memtirl_bus_subscribe(bus.auth(), bus.lcm(), "BATCH_RESULT", on_batch, &log);
    // A window far longer than the test: batches 2 and 3 are fed by NEW_BATCH
    // (a fourth is refused), and each result goes out once the fast belt has
    // carried all of its onions off the end into the catch area.
    Process sim(sim_args(bus, {"--speed", "0", "--batch-window", "3000", "--batches", "3", "--onions", "6",
                               "--belt-speed", "0.05"}),
                log_path("batches"));
    ASSERT_TRUE(bus.wait_for([&] { return bus.status.n > 0 && !log.truth_batches.empty(); }, 15));
    for (size_t k = 2; k <= 3; ++k) {
        bus.send_control(MEMTIRL_SIM_CONTROL_T_COMMAND_NEW_BATCH);
        ASSERT_TRUE(bus.wait_for([&] { return log.truth_batches.size() >= k; }, 10));
    }
    ASSERT_TRUE(bus.wait_for([&] { return log.result_batches.size() >= 3; }, 30));
    ASSERT_TRUE(bus.wait_for([&] { return bus.ws.num_onions == 0; }, 5)) << "the run should be over";
    ASSERT_GE(log.truth_batches.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(log.result_batches[i], static_cast<int32_t>(i + 1));
        EXPECT_EQ(log.result_onions[i], 6);
        EXPECT_EQ(log.result_blemished[i], 3);
        EXPECT_EQ(log.truth_blemished[i], 3);
    }
    EXPECT_EQ(sim.stop(), 0);
}
