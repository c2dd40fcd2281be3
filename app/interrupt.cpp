#include "app/interrupt.hpp"

#include <csignal>

namespace thermosph {

namespace {
volatile std::sig_atomic_t requested = 0;

extern "C" void on_signal(int sig) {
  requested = sig;
  std::signal(sig, SIG_DFL);  // a second one ends the process
}
}  // namespace

void install_interrupt_handlers() {
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int interrupt_signal() { return requested; }

}  // namespace thermosph
