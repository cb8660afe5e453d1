#include "suite/runner.hpp"

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <iterator>
#include <map>

#include <fcntl.h>
#include <fmt/format.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "aquaev/core/error.hpp"

namespace aquaev::suite {

namespace {

struct Running {
  Job job;
  std::chrono::steady_clock::time_point start;
};

pid_t spawn(const Job& job) {
  std::vector<char*> argv;
  argv.reserve(job.argv.size() + 1);
  for (const auto& a : job.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const std::string log = job.log.string();
  const pid_t pid = fork();
  if (pid < 0) throw InputError(fmt::format("fork failed: {}", std::strerror(errno)));
  if (pid == 0) {
    if (!job.cpus.empty()) {
      cpu_set_t set;
      CPU_ZERO(&set);
      for (int c : job.cpus) CPU_SET(c, &set);
      if (::sched_setaffinity(0, sizeof(set), &set) != 0) {
        std::fprintf(stderr, "sched_setaffinity failed: %s\n", std::strerror(errno));
        ::_exit(126);
      }
    }
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      ::close(fd);
    }
    ::execv(argv[0], argv.data());
    std::fprintf(stderr, "exec %s failed: %s\n", argv[0], std::strerror(errno));
    ::_exit(127);
  }
  return pid;
}

}  // namespace

void run_jobs(std::vector<Job> list, int jobs) {
  jobs = std::max(1, jobs);
  std::deque<Job> pending(std::make_move_iterator(list.begin()),
                          std::make_move_iterator(list.end()));
  std::map<pid_t, Running> running;
  while (!pending.empty() || !running.empty()) {
    while (!pending.empty() && static_cast<int>(running.size()) < jobs) {
      Job job = std::move(pending.front());
      pending.pop_front();
      const pid_t pid = spawn(job);
      running.emplace(pid, Running{std::move(job), std::chrono::steady_clock::now()});
    }
    int status = 0;
    rusage usage{};
    const pid_t pid = ::wait4(-1, &status, 0, &usage);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw InputError(fmt::format("waitpid failed: {}", std::strerror(errno)));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;  // not one of ours
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second.start).count();
    const int code = WIFEXITED(status)     ? WEXITSTATUS(status)
                     : WIFSIGNALED(status) ? -WTERMSIG(status)
                                           : -1;
    const Job job = std::move(it->second.job);
    running.erase(it);
    if (job.on_usage) {
      const auto seconds = [](const timeval& tv) {
        return static_cast<double>(tv.tv_sec) + 1e-6 * static_cast<double>(tv.tv_usec);
      };
      job.on_usage(ChildUsage{seconds(usage.ru_utime), seconds(usage.ru_stime),
                              static_cast<double>(usage.ru_maxrss) / 1024.0});
    }
    if (job.on_exit) job.on_exit(code, wall);
    if (job.then) {
      auto next = job.then(code);
      for (auto j = next.rbegin(); j != next.rend(); ++j) pending.push_front(std::move(*j));
    }
  }
}

}  // namespace aquaev::suite
