#pragma once
/// \file Process helpers for the ROS integration tests and the latency bench (ROS-free): children
/// in their own process group that are always stopped, a ROS master on a free port, and a whole
/// "master + node + listener + rosbag play" session. Every process started here is stopped by
/// its owner's destructor (SIGINT, then SIGKILL after a grace period) and, if this process dies,
/// killed by the kernel (PR_SET_PDEATHSIG).

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <sys/types.h>

namespace aquaev::ros1::harness {

using Env = std::vector<std::pair<std::string, std::string>>;

/// A child process (argv[0] looked up on PATH) with `env` added to this process's environment,
/// stdout and stderr appended to `log`. Runs in its own process group.
class Child {
 public:
  Child(const std::vector<std::string>& argv, const Env& env, const std::filesystem::path& log);
  ~Child();
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  /// False once it has exited (reaps it).
  bool running();
  /// Waits up to `timeout` for it to exit; its exit code (128 + signal when killed by one).
  std::optional<int> wait_for(std::chrono::milliseconds timeout);
  /// Sends `sig` to its process group, waits up to `grace`, then SIGKILLs the group; the exit
  /// code as wait_for. Idempotent.
  int stop(int sig, std::chrono::milliseconds grace);

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// A port no one listens on now (the kernel's choice for port 0).
int free_port();
/// True once something accepts TCP connections on localhost:port (polls until `timeout`).
bool wait_for_port(int port, std::chrono::milliseconds timeout);
/// Full path of a program on PATH ("" when absent).
std::string find_program(const std::string& name);

/// A ROS master (`rosmaster --core`) on a free port; ROS_HOME and ROS_LOG_DIR in `dir`.
class Master {
 public:
  explicit Master(const std::filesystem::path& dir);
  [[nodiscard]] const std::string& uri() const { return uri_; }
  /// ROS_MASTER_URI, ROS_HOME, ROS_LOG_DIR, ROS_HOSTNAME for the processes of this session.
  [[nodiscard]] Env env() const;

 private:
  std::filesystem::path dir_;
  int port_ = 0;
  std::string uri_;
  std::optional<Child> proc_;
};

/// One live session: a master, the node (through `roslaunch` of the launch file when
/// `launch_file` is set, else the program directly), optionally a listener, and `rosbag play`
/// of the bag's input topics at `rate`; the player and then the node are stopped with SIGINT
/// after the whole bag was played.
struct SessionOptions {
  std::filesystem::path work_dir;      ///< logs and the master's ROS_HOME (created)
  std::string node_program;            ///< aquaev_node
  std::string launch_file;             ///< ros/aquaev.launch ("" = run node_program directly)
  std::string ros_package_path;        ///< <build>/ros (where the aquaev package is)
  std::string listener_program;        ///< aquaev_ros_listener ("" = none)
  std::filesystem::path listener_out;  ///< the listener's JSON
  std::filesystem::path bag;
  std::vector<std::string> topics;                               ///< input topics to play
  std::vector<std::pair<std::string, std::string>> node_params;  ///< ~name := value
  double rate = 1.0;
  double settle_s = 1.0;  ///< wait after the bag (and the player's exit) before stopping the node
};

struct SessionResult {
  int play_exit = -1, node_exit = -1, listener_exit = -1;
  double wall_s = 0.0;  ///< from the start of playback to the node's exit
  std::filesystem::path node_log, play_log, listener_log, master_log;
};

/// Runs a session; throws std::runtime_error when a step cannot start or times out (every
/// process is stopped in any case).
SessionResult run_session(const SessionOptions& options);

}  // namespace aquaev::ros1::harness
