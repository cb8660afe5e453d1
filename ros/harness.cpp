#include "harness.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

namespace aquaev::ros1::harness {

namespace {

using Clock = std::chrono::steady_clock;

int exit_code(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

/// True once rosbag play's progress line says the whole bag was played ("Duration: d / D", d >= D).
bool bag_played(const std::filesystem::path& log) {
  std::ifstream f(log);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  const std::size_t at = text.rfind("Duration: ");
  if (at == std::string::npos) return false;
  double done = 0.0, total = 0.0;
  if (std::sscanf(text.c_str() + at, "Duration: %lf / %lf", &done, &total) != 2) return false;
  return total > 0.0 && done >= total;
}

}  // namespace

Child::Child(const std::vector<std::string>& argv, const Env& env,
             const std::filesystem::path& log) {
  if (argv.empty()) throw std::runtime_error("Child: empty command");
  // Everything the child needs is prepared before fork (only async-signal-safe calls after it).
  std::vector<std::string> env_strings;
  for (const auto& [k, v] : env) env_strings.push_back(k + "=" + v);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(fmt::format("cannot write {}", log.string()));
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fd);
    throw std::runtime_error("fork failed");
  }
  if (pid == 0) {
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    for (auto& s : env_strings) ::putenv(s.data());
    ::execvp(args[0], args.data());
    ::_exit(127);
  }
  ::close(fd);
  ::setpgid(pid, pid);  // also from the parent: no race with the first kill
  pid_ = pid;
}

Child::~Child() {
  if (pid_ > 0) stop(SIGINT, std::chrono::seconds(10));
}

bool Child::running() {
  if (status_) return false;
  int st = 0;
  const pid_t r = ::waitpid(pid_, &st, WNOHANG);
  if (r == pid_) {
    status_ = exit_code(st);
    ::kill(-pid_, SIGKILL);  // what the group left behind (a wrapper's own children)
    return false;
  }
  return r == 0;
}

std::optional<int> Child::wait_for(std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (running()) {
    if (Clock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return status_;
}

int Child::stop(int sig, std::chrono::milliseconds grace) {
  if (running()) {
    ::kill(-pid_, sig);
    if (!wait_for(grace)) {
      ::kill(-pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
      status_ = exit_code(st);
    }
  }
  return status_.value_or(-1);
}

int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  if (s < 0) throw std::runtime_error("socket failed");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof(a);
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
      ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(s);
    throw std::runtime_error("cannot find a free port");
  }
  ::close(s);
  return ntohs(a.sin_port);
}

bool wait_for_port(int port, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until) {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    const bool ok = ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
    ::close(s);
    if (ok) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

std::string find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "/usr/bin:/bin";
  std::size_t from = 0;
  while (from <= p.size()) {
    const std::size_t to = std::min(p.find(':', from), p.size());
    const std::filesystem::path candidate = std::filesystem::path(p.substr(from, to - from)) / name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    from = to + 1;
  }
  return "";
}

Master::Master(const std::filesystem::path& dir) : dir_(dir) {
  std::filesystem::create_directories(dir_ / "ros_home");
  if (find_program("rosmaster").empty())
    throw std::runtime_error("rosmaster not found (Debian package ros-core)");
  // A port taken between free_port() and rosmaster's bind makes rosmaster exit: try again.
  for (int attempt = 0; attempt < 5; ++attempt) {
    port_ = free_port();
    uri_ = fmt::format("http://localhost:{}/", port_);
    proc_.emplace(std::vector<std::string>{"rosmaster", "--core", "-p", std::to_string(port_)},
                  env(), dir_ / "master.log");
    if (wait_for_port(port_, std::chrono::seconds(20))) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      if (proc_->running()) return;
    }
    proc_.reset();
  }
  throw std::runtime_error(
      fmt::format("rosmaster did not start (see {})", (dir_ / "master.log").string()));
}

Env Master::env() const {
  return {{"ROS_MASTER_URI", uri_},
          {"ROS_HOME", (dir_ / "ros_home").string()},
          {"ROS_LOG_DIR", (dir_ / "ros_home" / "log").string()},
          {"ROS_HOSTNAME", "localhost"}};
}

SessionResult run_session(const SessionOptions& o) {
  namespace fs = std::filesystem;
  fs::create_directories(o.work_dir);
  SessionResult r;
  r.node_log = o.work_dir / "node.log";
  r.play_log = o.work_dir / "play.log";
  r.listener_log = o.work_dir / "listener.log";
  r.master_log = o.work_dir / "master.log";
  Master master(o.work_dir);
  Env env = master.env();
  if (!o.ros_package_path.empty()) {
    const char* old = std::getenv("ROS_PACKAGE_PATH");
    env.emplace_back("ROS_PACKAGE_PATH",
                     o.ros_package_path + (old && *old ? std::string(":") + old : ""));
  }

  std::optional<Child> listener;
  if (!o.listener_program.empty()) {
    listener.emplace(std::vector<std::string>{o.listener_program, "--out", o.listener_out.string()},
                     env, r.listener_log);
  }
  std::vector<std::string> node_cmd;
  if (!o.launch_file.empty()) {
    node_cmd = {"roslaunch", o.launch_file};  // the master runs (no --wait: it needs /run_id)
    for (const auto& [k, v] : o.node_params) node_cmd.push_back(k + ":=" + v);
  } else {
    node_cmd = {o.node_program, "__name:=aquaev"};
    for (const auto& [k, v] : o.node_params) node_cmd.push_back("_" + k + ":=" + v);
  }
  Child node(node_cmd, env, r.node_log);

  // rosbag play waits until the node has subscribed to every played topic. It runs with
  // --keep-alive: a player that exits right after its last message can lose the messages still
  // in its publisher queues; the end of the bag is read from its progress line instead. Its
  // outgoing queue (--queue, 100 messages by default) drops the oldest messages silently when a
  // subscriber reads late: 2000 (0.5 s of 1 kHz IMU at 4x) so that a busy machine delays the
  // node's input instead of losing it (the node would count a loss from header.seq).
  std::vector<std::string> play_cmd{
      "rosbag",  "play", "--keep-alive", "--wait-for-subscribers",  "--queue",      "2000",
      "--delay", "0",    "--rate",       fmt::format("{}", o.rate), o.bag.string(), "--topics"};
  play_cmd.insert(play_cmd.end(), o.topics.begin(), o.topics.end());
  const auto t0 = Clock::now();
  Child play(play_cmd, env, r.play_log);
  const auto deadline = t0 + std::chrono::seconds(120);
  while (!bag_played(r.play_log)) {
    if (!play.running()) throw std::runtime_error("rosbag play exited early (see play.log)");
    if (Clock::now() > deadline) throw std::runtime_error("rosbag play did not finish in 120 s");
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last messages' way out
  r.play_exit = play.stop(SIGINT, std::chrono::seconds(10));
  std::this_thread::sleep_for(std::chrono::duration<double>(o.settle_s));
  r.node_exit = node.stop(SIGINT, std::chrono::seconds(60));
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (listener) r.listener_exit = listener->stop(SIGINT, std::chrono::seconds(10));
  return r;
}

}  // namespace aquaev::ros1::harness
