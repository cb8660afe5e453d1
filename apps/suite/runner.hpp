#pragma once
/// \file Runs child processes of the suite, at most N at a time (fork/exec; output to a log file).

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace aquaev::suite {

/// What the kernel accounted to one ended child (wait4): CPU time of all its threads and its peak
/// resident set.
struct ChildUsage {
  double user_s = 0.0, system_s = 0.0;
  double max_rss_mb = 0.0;  ///< ru_maxrss (kB) / 1024
  [[nodiscard]] double cpu_s() const { return user_s + system_s; }
};

/// One child: argv[0] is the program path; stdout and stderr go to `log`.
struct Job {
  std::vector<std::string> argv;
  std::filesystem::path log;
  std::string name;  ///< for progress lines
  /// Called in the parent when the child ends: exit code (or -signal) and wall time [s].
  std::function<void(int exit_code, double wall_s)> on_exit;
  /// Called before on_exit with the child's CPU time and peak RSS (optional).
  std::function<void(const ChildUsage&)> on_usage;
  /// CPUs the child may run on (sched_setaffinity before exec); empty = the parent's set.
  std::vector<int> cpus;
  /// Called after on_exit with the exit code: jobs that depend on this one (e.g. the runs on a
  /// sequence this job simulated). They are started before any job not yet started.
  std::function<std::vector<Job>(int exit_code)> then;
};

/// Runs every job, `jobs` in parallel, in the given order (follow-ups of a finished job first);
/// returns when all have ended.
void run_jobs(std::vector<Job> list, int jobs);

}  // namespace aquaev::suite
