#include "pbls/base/interrupt.h"

#include <atomic>
#include <csignal>
#include <cstring>
#include <string>

namespace pbls {

namespace {

// Lock-free, hence safe to store from a signal handler.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void on_signal(int sig) {
  g_signal.store(sig, std::memory_order_relaxed);
  // The next one takes the default action: a run stuck where nothing polls
  // can still be stopped.
  std::signal(sig, SIG_DFL);
}

}  // namespace

Interrupted::Interrupted(int signal)
    : Error(std::string("interrupted by ") + (signal == SIGTERM ? "SIGTERM" : "SIGINT")), signal_(signal) {}

void install_interrupt_handler() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool interrupt_requested() { return g_signal.load(std::memory_order_relaxed) != 0; }

void check_interrupt() {
  if (const int s = g_signal.load(std::memory_order_relaxed)) throw Interrupted(s);
}

}  // namespace pbls
