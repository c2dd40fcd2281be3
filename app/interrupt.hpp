#pragma once
// SIGINT and SIGTERM ask a run to stop at the next step (or output time) instead of
// killing it mid-write: the run then flushes its tables, writes summary.json with
// status "interrupted" and exits 128 + the signal number (130, 143). A second signal
// of the same kind kills at once (the default action is restored).
namespace thermosph {

void install_interrupt_handlers();

/// The signal that asked to stop, 0 if none.
int interrupt_signal();

}  // namespace thermosph
