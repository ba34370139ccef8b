// The streaming MDP reader (mdp_file_read) against the tree-based reader it
// replaced (mdp_file_tree_reference.c): same arrays on valid files, same error
// text and line on thousands of damaged ones, in both key orders; its own
// errors (NUL byte, a pipe it cannot read twice); numbers bit-equal to strtod.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

extern "C" {
#include "json_stream.h"
#include "mdp_file_tree_reference.h"
#include "memtirl/mdp_file.h"
}

namespace {

struct TempFile {
    std::string path;
    TempFile()
    {
        // Thousands of small files: in memory where the machine has /dev/shm.
        char p[] = "/dev/shm/memtirl-mdpstreamXXXXXX";
        char q[] = "/tmp/memtirl-mdpstreamXXXXXX";
        int fd = mkstemp(p);
        if (fd < 0) {
            fd = mkstemp(q);
            path = q;
        } else {
            path = p;
        }
        close(fd);
    }
    ~TempFile() { std::remove(path.c_str()); }
    void write(const std::string &text) const
    {
        std::ofstream f(path, std::ios::binary);
        f << text;
    }
};

// A 3-state MDP with names, as the writer lays it out (one row per line).
std::string base_text()
{
    return "{\n  \"format\": \"memtirl-mdp\",\n  \"version\": 1,\n"
           "  \"num_states\": 3,\n  \"num_actions\": 2,\n  \"num_features\": 2,\n"
           "  \"discount\": 0.9,\n  \"horizon\": 4,\n"
           "  \"state_names\": [\"a\", \"b\\n\", \"c\"],\n"
           "  \"action_names\": [\"x\", \"y\"],\n"
           "  \"feature_names\": [\"f\", \"g\"],\n"
           "  \"start\": [0.5, 0.25, 0.25],\n"
           "  \"transitions\": [\n"
           "    {\"s\": 0, \"a\": 0, \"outcomes\": [{\"next\": 1, \"p\": 0.75, \"phi\": [1, 0]}, "
           "{\"next\": 2, \"p\": 0.25, \"phi\": [0, 1.5]}]},\n"
           "    {\"s\": 0, \"a\": 1, \"outcomes\": [{\"next\": 0, \"p\": 1, \"phi\": [0, 0]}]},\n"
           "    {\"s\": 1, \"a\": 1, \"outcomes\": [{\"next\": 2, \"p\": 0.30000000000000004, "
           "\"phi\": [-2, 0]}, {\"next\": 1, \"p\": 0.69999999999999996, \"phi\": [0, 1e-3]}]},\n"
           "    {\"s\": 2, \"a\": 0, \"outcomes\": [{\"next\": 2, \"p\": 1, \"phi\": [0, 0]}]}\n"
           "  ]\n}\n";
}

// The same MDP with "transitions" first and the sizes after it: the
// streaming reader skips it and reads it again.
std::string transitions_first(const std::string &text)
{
    size_t a = text.find("  \"transitions\"");
    size_t b = text.rfind("  ]\n}");
    std::string tr = text.substr(a, b + 3 - a); // through "  ]"
    std::string rest = text.substr(0, a);
    rest = rest.substr(0, rest.rfind(',')); // the comma after "start"
    return "{\n" + tr + ",\n" + rest.substr(2) + "\n}\n";
}

// Every token separated onto its own line, so that lines tell values apart.
std::string one_token_per_line(const std::string &text)
{
    std::string out;
    for (char c : text) {
        out += c;
        if (c == ',' || c == '[' || c == '{')
            out += '\n';
    }
    return out;
}

struct Result {
    int rc;
    std::string err;
    mdp_file_t m;
};

Result read_with(int (*reader)(const char *, mdp_file_t *, char *, size_t), const std::string &path)
{
    Result r;
    char err[512] = "";
    r.rc = reader(path.c_str(), &r.m, err, sizeof err);
    r.err = err;
    return r;
}

void expect_same_arrays(const mdp_file_t &a, const mdp_file_t &b, const std::string &what)
{
    ASSERT_EQ(a.num_states, b.num_states) << what;
    ASSERT_EQ(a.num_actions, b.num_actions) << what;
    ASSERT_EQ(a.num_features, b.num_features) << what;
    EXPECT_EQ(a.discount, b.discount) << what;
    EXPECT_EQ(a.horizon, b.horizon) << what;
    ASSERT_EQ(a.num_rows, b.num_rows) << what;
    ASSERT_EQ(a.num_outcomes, b.num_outcomes) << what;
    EXPECT_EQ(std::memcmp(a.start, b.start, sizeof(double) * a.num_states), 0) << what;
    EXPECT_EQ(std::memcmp(a.rows, b.rows, sizeof(mdp_file_row_t) * a.num_rows), 0) << what;
    EXPECT_EQ(std::memcmp(a.outcome_next, b.outcome_next, sizeof(int32_t) * a.num_outcomes), 0) << what;
    EXPECT_EQ(std::memcmp(a.outcome_prob, b.outcome_prob, sizeof(double) * a.num_outcomes), 0) << what;
    EXPECT_EQ(std::memcmp(a.outcome_phi, b.outcome_phi,
                          sizeof(double) * a.num_outcomes * a.num_features), 0)
        << what;
    char **an[3] = {a.state_names, a.action_names, a.feature_names};
    char **bn[3] = {b.state_names, b.action_names, b.feature_names};
    int counts[3] = {a.num_states, a.num_actions, a.num_features};
    for (int i = 0; i < 3; ++i) {
        ASSERT_EQ(an[i] == nullptr, bn[i] == nullptr) << what;
        for (int j = 0; an[i] && j < counts[i]; ++j)
            EXPECT_STREQ(an[i][j], bn[i][j]) << what;
    }
}

// Both readers on @p text: the same success and arrays, or the same error.
void compare(const TempFile &f, const std::string &text)
{
    f.write(text);
    Result stream = read_with(mdp_file_read, f.path);
    Result tree = read_with(mdp_file_read_tree, f.path);
    ASSERT_EQ(stream.rc, tree.rc) << text << "\nstream: " << stream.err << "\ntree: " << tree.err;
    if (stream.rc == 0)
        expect_same_arrays(stream.m, tree.m, text);
    else
        ASSERT_EQ(stream.err, tree.err) << text;
    mdp_file_free(&stream.m);
    mdp_file_free(&tree.m);
}

bool number_char(char c) { return std::strchr("-+.0123456789eE", c) != nullptr; }

// Each single damage: a character deleted (or doubled), or a value replaced.
void compare_mutations(const std::string &text, bool doubled)
{
    TempFile f;
    compare(f, text);
    for (size_t i = 0; i < text.size(); ++i) {
        compare(f, text.substr(0, i) + text.substr(i + 1));
        if (doubled)
            compare(f, text.substr(0, i + 1) + text.substr(i));
    }
    const char *alternatives[] = {"0", "-1", "2", "3", "1.5", "0.5", "1e400", "\"x\"", "null",
                                  "true", "[]", "{}", "[0]", "[1, 0, 0]", "7e-1", "-0"};
    for (size_t i = 0; i < text.size(); ++i) {
        size_t j = i;
        if (text[i] == '"') {
            j = text.find('"', i + 1) + 1;
        } else if (number_char(text[i]) && (i == 0 || !number_char(text[i - 1]))) {
            while (j < text.size() && number_char(text[j]))
                ++j;
        } else {
            continue;
        }
        for (const char *alt : alternatives)
            compare(f, text.substr(0, i) + alt + text.substr(j));
    }
}

TEST(MdpFileStream, SameResultsAndErrorsAsTheTreeReaderOnDamagedFiles)
{
    compare_mutations(base_text(), true);
}

TEST(MdpFileStream, SameResultsAndErrorsWhenTransitionsComeFirst)
{
    std::string text = transitions_first(base_text());
    ASSERT_EQ(text.find("\"transitions\""), 4u) << text;
    TempFile f;
    f.write(text);
    Result r = read_with(mdp_file_read, f.path);
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.m.num_outcomes, 6);
    mdp_file_free(&r.m);
    compare_mutations(text, false);
}

TEST(MdpFileStream, SameErrorLinesWithOneTokenPerLine)
{
    TempFile f;
    std::string text = one_token_per_line(base_text());
    compare(f, text);
    // A sample of values, each replaced by something wrong on its own line.
    const char *alternatives[] = {"5", "-1", "\"x\"", "[]", "0.1"};
    for (size_t i = 0; i + 1 < text.size(); ++i) {
        if (!number_char(text[i]) || (i > 0 && number_char(text[i - 1])))
            continue;
        size_t j = i;
        while (j < text.size() && number_char(text[j]))
            ++j;
        for (const char *alt : alternatives)
            compare(f, text.substr(0, i) + alt + text.substr(j));
    }
}

TEST(MdpFileStream, NulByteAndTruncationAreSyntaxErrors)
{
    TempFile f;
    std::string text = base_text();
    std::string with_nul = text;
    with_nul[text.size() / 2] = '\0';
    f.write(with_nul);
    Result r = read_with(mdp_file_read, f.path);
    EXPECT_EQ(r.rc, -1);
    EXPECT_EQ(r.err, f.path + ": contains a NUL byte (not JSON)");
    for (size_t n : {size_t(0), size_t(1), text.size() / 3, text.size() - 3}) {
        compare(f, text.substr(0, n));
    }
    // Longer than the reader's buffer: the rows of a big file are read across refills.
    std::string big = "{\"format\": \"memtirl-mdp\", \"version\": 1, \"num_states\": 1, "
                      "\"num_actions\": 1, \"num_features\": 1, \"discount\": 0.5, \"horizon\": 1, "
                      "\"start\": [1], \"transitions\": [{\"s\": 0, \"a\": 0, \"outcomes\": [";
    const int n = 60000;
    for (int i = 0; i < n; ++i)
        big += std::string(i ? ", " : "") + "{\"next\": 0, \"p\": " + (i ? "0" : "1") +
               ", \"phi\": [0.12345678901234567]}";
    compare(f, big + "]}]}\n");
    compare(f, big + "]}], \"extra\": \"" + std::string(1500000, 'z') + "\"}\n");
    compare(f, big.substr(0, big.size() - 5));
}

TEST(MdpFileStream, APipeIsReadOnceAndRefusedWhenTransitionsComeFirst)
{
    char dir[] = "/tmp/memtirl-mdpfifoXXXXXX";
    ASSERT_NE(mkdtemp(dir), nullptr);
    std::string fifo = std::string(dir) + "/mdp";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    for (int reordered = 0; reordered < 2; ++reordered) {
        std::string text = reordered ? transitions_first(base_text()) : base_text();
        std::thread writer([&] { std::ofstream(fifo) << text; });
        Result r = read_with(mdp_file_read, fifo);
        writer.join();
        if (!reordered) {
            EXPECT_EQ(r.rc, 0) << r.err;
            mdp_file_free(&r.m);
        } else {
            EXPECT_EQ(r.rc, -1);
            EXPECT_EQ(r.err.rfind(fifo + ": cannot seek back (a pipe?)", 0), 0u) << r.err;
        }
    }
    std::remove(fifo.c_str());
    rmdir(dir);
}

// 17-digit numbers (what the writer prints) are converted without strtod
// when that is exact; every conversion must equal strtod's bit for bit.
TEST(MdpFileStream, NumbersEqualStrtodBitForBit)
{
    std::mt19937_64 rng(18);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    char text[64];
    long fast = 0, written = 0;
    for (int i = 0; i < 300000; ++i) {
        double v = unit(rng);
        switch (i % 4) {
        case 0: std::snprintf(text, sizeof text, "%.17g", v); break;
        case 1: std::snprintf(text, sizeof text, "%.17g", v * std::pow(10.0, (int)(rng() % 30) - 15)); break;
        case 2: std::snprintf(text, sizeof text, "%.*g", 16 + (int)(rng() % 4), v * 1e5); break;
        default: {
            // Random digit strings of 16 to 19 digits with a point and an exponent.
            int digits = 16 + (int)(rng() % 4), point = (int)(rng() % digits);
            std::string s = (rng() & 1) ? "-" : "";
            for (int d = 0; d < digits; ++d) {
                if (d == point && d > 0)
                    s += '.';
                s += (char)('0' + (d == 0 ? 1 + rng() % 9 : rng() % 10));
            }
            s += "e" + std::to_string((int)(rng() % 40) - 20);
            std::snprintf(text, sizeof text, "%s", s.c_str());
        }
        }
        double got;
        const char *end = json_stream_scan_number(text, &got);
        written += i % 4 == 0;
        if (!end)
            continue;
        fast += i % 4 == 0;
        double want = std::strtod(text, nullptr);
        ASSERT_EQ(std::memcmp(&got, &want, sizeof got), 0) << text;
        ASSERT_EQ(end, text + std::strlen(text)) << text;
    }
    // The point of the fast path: what the writer prints for a probability
    // takes it, but for the 1 in 2048 that round to 64 bits exactly halfway.
    EXPECT_GT(fast, written * 99 / 100);
}

}  // namespace
