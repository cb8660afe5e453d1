#pragma once
/// \file Runs child processes of the suite, at most N at a time (fork/exec; output to a log file).

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace aquaev::suite {

/// One child: argv[0] is the program path; stdout and stderr go to `log`.
struct Job {
  std::vector<std::string> argv;
  std::filesystem::path log;
  std::string name;  ///< for progress lines
  /// Called in the parent when the child ends: exit code (or -signal) and wall time [s].
  std::function<void(int exit_code, double wall_s)> on_exit;
};

/// Runs every job, `jobs` in parallel, in the given order; returns when all have ended.
void run_jobs(std::vector<Job> list, int jobs);

}  // namespace aquaev::suite
