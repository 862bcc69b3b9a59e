#pragma once
// A run asked to stop by a signal (Ctrl-C: SIGINT; a scheduler's preemption or `kill`:
// SIGTERM) finishes the step it is in, writes its checkpoint and exits; rerun with
// --resume, it goes on from there with nothing lost. The handler only sets the flag;
// the stage loop reads it once per step.
#include <atomic>
#include <stdexcept>
#include <string>

namespace dem {

inline std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal flag must be lock-free");

/// Install the handler for SIGINT and SIGTERM (the solver's run command only).
void install_stop_handlers();

/// Thrown out of the run after the checkpoint is written (or when there is none).
struct Interrupted : std::runtime_error {
  int signal;
  Interrupted(int sig, const std::string& what) : std::runtime_error(what), signal(sig) {}
};

}  // namespace dem
