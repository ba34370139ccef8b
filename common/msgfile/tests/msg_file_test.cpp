// The one model-file reader: its size limit, truncated and malformed files,
// files that are not regular, and the exit codes.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "memtirl/msg_file.h"
#include "memtirl/proc/exit.h"

namespace {

struct TempDir {
    std::string path;
    TempDir()
    {
        const char *base = std::getenv("TMPDIR");
        std::string t = std::string(base ? base : "/tmp") + "/memtirl-msgfile-XXXXXX";
        std::vector<char> b(t.begin(), t.end());
        b.push_back('\0');
        path = mkdtemp(b.data()) ? b.data() : "";
    }
    ~TempDir()
    {
        if (!path.empty()) (void)!std::system(("rm -rf '" + path + "'").c_str());
    }
};

void write_file(const std::string &p, const std::vector<uint8_t> &b)
{
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char *>(b.data()), std::streamsize(b.size()));
}

const memtirl_wire_type_t *model_type() { return memtirl_wire_type_by_name("learned_model_t"); }

// A valid learned_model_t from the generated sampler (the largest of a few seeds).
std::vector<uint8_t> valid_model(uint64_t seed)
{
    std::vector<uint8_t> b(MEMTIRL_MODEL_FILE_MAX_BYTES);
    size_t n = model_type()->sample(b.data(), b.size(), seed);
    b.resize(n);
    return b;
}

struct Read {
    memtirl_msg_file_result_t r;
    std::vector<uint8_t> bytes;
    std::string err;
};

Read read(const std::string &path)
{
    uint8_t *data = reinterpret_cast<uint8_t *>(1); // must be reset
    size_t len = 99;
    char err[512] = "";
    Read out;
    out.r = memtirl_model_file_read(path.c_str(), &data, &len, nullptr, err, sizeof err);
    if (data) out.bytes.assign(data, data + len);
    else EXPECT_EQ(len, 0u);
    std::free(data);
    out.err = err;
    return out;
}

} // namespace

TEST(ModelFile, TheLimitIsTheLargestValidEncoding)
{
    ASSERT_NE(model_type(), nullptr);
    EXPECT_EQ(size_t(MEMTIRL_MODEL_FILE_MAX_BYTES), model_type()->max_size);
    EXPECT_EQ(size_t(MEMTIRL_MODEL_FILE_MAX_BYTES), size_t(387971));
}

TEST(ModelFile, ValidModelsReadBackExactly)
{
    TempDir d;
    for (uint64_t seed = 1; seed <= 20; ++seed) {
        auto m = valid_model(seed);
        ASSERT_FALSE(m.empty());
        write_file(d.path + "/m.bin", m);
        Read r = read(d.path + "/m.bin");
        ASSERT_EQ(r.r, MEMTIRL_MSG_FILE_OK) << r.err;
        EXPECT_EQ(r.bytes, m);
        EXPECT_EQ(memtirl_msg_file_exit_code(r.r), MT_EXIT_OK);
    }
}

TEST(ModelFile, OversizeFilesAreRefusedBeforeReading)
{
    TempDir d;
    const std::string p = d.path + "/big.bin";
    // Exactly the limit passes the size gate (and fails the check: it is not a model).
    write_file(p, std::vector<uint8_t>(MEMTIRL_MODEL_FILE_MAX_BYTES, 0));
    Read r = read(p);
    EXPECT_EQ(r.r, MEMTIRL_MSG_FILE_MALFORMED) << r.err;
    // One byte more is too large, with the limit in the message.
    write_file(p, std::vector<uint8_t>(MEMTIRL_MODEL_FILE_MAX_BYTES + 1, 0));
    r = read(p);
    EXPECT_EQ(r.r, MEMTIRL_MSG_FILE_TOO_LARGE);
    EXPECT_NE(r.err.find(p), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("387971 bytes"), std::string::npos) << r.err;
    EXPECT_EQ(memtirl_msg_file_exit_code(r.r), MT_EXIT_DATAERR);
    // A valid model followed by more bytes than the limit allows: still too large.
    auto m = valid_model(3);
    m.resize(MEMTIRL_MODEL_FILE_MAX_BYTES + 1000, 0);
    write_file(p, m);
    EXPECT_EQ(read(p).r, MEMTIRL_MSG_FILE_TOO_LARGE);
    // A sparse 1 TiB file is refused from its size, without reading it.
    int fd = open(p.c_str(), O_WRONLY | O_TRUNC);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(ftruncate(fd, off_t(1) << 40), 0);
    close(fd);
    r = read(p);
    EXPECT_EQ(r.r, MEMTIRL_MSG_FILE_TOO_LARGE);
    EXPECT_NE(r.err.find("1099511627776 bytes"), std::string::npos) << r.err;
}

TEST(ModelFile, AnOversizeStreamIsRefusedAfterTheLimit)
{
    // A FIFO has no size: the reader stops one byte past the limit. The
    // writer then gets EPIPE (not SIGPIPE, which would end the test binary).
    signal(SIGPIPE, SIG_IGN);
    TempDir d;
    const std::string p = d.path + "/fifo";
    ASSERT_EQ(mkfifo(p.c_str(), 0600), 0);
    std::thread writer([&] {
        int fd = open(p.c_str(), O_WRONLY);
        if (fd < 0) return;
        std::vector<uint8_t> chunk(65536, 7);
        for (int i = 0; i < 64; ++i) // 4 MiB, far past the limit
            if (write(fd, chunk.data(), chunk.size()) < 0) break; // EPIPE once the reader is gone
        close(fd);
    });
    Read r = read(p);
    writer.join();
    EXPECT_EQ(r.r, MEMTIRL_MSG_FILE_TOO_LARGE) << r.err;
}

TEST(ModelFile, TruncatedFilesNameTheFieldAndOffset)
{
    TempDir d;
    const std::string p = d.path + "/cut.bin";
    auto m = valid_model(5);
    ASSERT_GT(m.size(), 100u);
    for (size_t n : {size_t(1), size_t(7), size_t(8), size_t(9), size_t(40), m.size() / 2, m.size() - 1}) {
        write_file(p, std::vector<uint8_t>(m.begin(), m.begin() + long(n)));
        Read r = read(p);
        EXPECT_EQ(r.r, MEMTIRL_MSG_FILE_MALFORMED) << n;
        EXPECT_NE(r.err.find(p), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("short"), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("of " + std::to_string(n)), std::string::npos) << r.err;
    }
    // A trailing byte and a wrong fingerprint are malformed too.
    auto longer = m;
    longer.push_back(0);
    write_file(p, longer);
    EXPECT_EQ(read(p).r, MEMTIRL_MSG_FILE_MALFORMED);
    auto wrong = m;
    wrong[0] ^= 1;
    write_file(p, wrong);
    Read r = read(p);
    EXPECT_EQ(r.r, MEMTIRL_MSG_FILE_MALFORMED);
    EXPECT_EQ(memtirl_msg_file_exit_code(r.r), MT_EXIT_DATAERR);
}

TEST(ModelFile, EmptyMissingAndDirectory)
{
    TempDir d;
    write_file(d.path + "/empty", {});
    Read r = read(d.path + "/empty");
    EXPECT_EQ(r.r, MEMTIRL_MSG_FILE_EMPTY);
    EXPECT_EQ(memtirl_msg_file_exit_code(r.r), MT_EXIT_DATAERR);
    r = read(d.path + "/missing");
    EXPECT_EQ(r.r, MEMTIRL_MSG_FILE_UNREADABLE);
    EXPECT_NE(r.err.find("No such file"), std::string::npos) << r.err;
    EXPECT_EQ(memtirl_msg_file_exit_code(r.r), MT_EXIT_NOINPUT);
    r = read(d.path);
    EXPECT_EQ(r.r, MEMTIRL_MSG_FILE_UNREADABLE) << r.err;
}
