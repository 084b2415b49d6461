/// @file interrupt.h
/// @brief Stopping a long run cleanly on SIGINT or SIGTERM.
///
/// The handler a program installs only records the signal (all a handler
/// may safely do); long loops poll interrupt_requested() at points where
/// stopping leaves nothing half-done (a render between tiles, a sequence
/// between frames) and throw Interrupted through check_interrupt(). Files
/// are written atomically (atomic_file.h), so an interrupted run leaves the
/// outputs it finished and no partial one. A second signal ends the
/// process at once (the default action), for a run stuck where nothing polls.
#pragma once

#include "pbls/base/error.h"

namespace pbls {

class Interrupted : public Error {
 public:
  explicit Interrupted(int signal);
  int signal() const { return signal_; }

 private:
  int signal_;
};

/// Installs the handler for SIGINT and SIGTERM (a program's main does).
void install_interrupt_handler();

/// True once SIGINT or SIGTERM arrived after install_interrupt_handler().
bool interrupt_requested();

/// Throws Interrupted when interrupt_requested().
void check_interrupt();

}  // namespace pbls
