// StopOnSignal: Ctrl-C / SIGTERM stop a blocking server (serve, pick) cleanly.
#pragma once

#include <pthread.h>

#include <csignal>
#include <thread>

namespace percal::cli {

// Blocks SIGINT/SIGTERM in every thread and stops `server` from a thread that waits for them.
template <typename Stoppable>
void StopOnSignal(Stoppable& server) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread t([set, &server] {
    int sig = 0;
    sigwait(&set, &sig);
    server.Stop();
  });
  t.detach();
}

}  // namespace percal::cli
