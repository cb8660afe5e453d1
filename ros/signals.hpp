#pragma once
/// \file Stopping a ROS program cleanly without a signal handler or a global flag: SIGINT and
/// SIGTERM are blocked in every thread (call before any thread is created, ROS's included) and
/// taken synchronously by the main loop.

#include <csignal>
#include <ctime>

#include <pthread.h>

namespace aquaev::ros1 {

/// Blocks SIGINT and SIGTERM in this thread and the threads it creates; returns the set.
inline sigset_t block_stop_signals() {
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
  return stop;
}

/// True when SIGINT or SIGTERM arrived within 100 ms.
inline bool stop_requested(const sigset_t& stop) {
  const timespec tick{0, 100'000'000};
  return sigtimedwait(&stop, nullptr, &tick) > 0;
}

}  // namespace aquaev::ros1
