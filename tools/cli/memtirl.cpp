// memtirl: command-line client of memtirl-learner.
//
//   memtirl learn --method M [--wait] ...   send a LEARN_REQUEST, optionally follow it (cmd_learn.cpp)
//   memtirl status [--window SEC]           print every process's latest status (cmd_status.cpp)
//   memtirl learn-files ...                 learn in this process from files (learn_files.cpp)
//
// One thread: LCM's fd is polled with a timeout; handlers only copy the
// latest message, and the loop decides what to print and when to stop.
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "learn_files.hpp"

using namespace memtirl_cli;

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return kUsage;
    }
    const std::string cmd = argv[1];
    if (cmd == "-h" || cmd == "--help") {
        usage(stdout);
        return kOk;
    }
    if (cmd == "learn") return cmd_learn(argc - 1, argv + 1);
    if (cmd == "learn-files") return learn_files_main(argc - 1, argv + 1);
    if (cmd == "status") return cmd_status(argc - 1, argv + 1);
    std::fprintf(stderr, "memtirl: unknown command '%s'\n", cmd.c_str());
    usage(stderr);
    return kUsage;
}
