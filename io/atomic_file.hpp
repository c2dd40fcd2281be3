#pragma once
// Files are written to "<name>.tmp" and renamed into place, so a crash or a kill
// never leaves a half-written file that ParaView or a script would choke on.
#include <string>

namespace thermosph {

/// Write `content` to `path` atomically (temp file + rename). Throws std::runtime_error.
void write_file_atomic(const std::string& path, const std::string& content);

/// A run owns its folder's output files from its start: remove the tables and the
/// summary a previous run left in `dir` (and their temporaries), so an interrupted
/// rerun never leaves an old "completed" summary beside its new series. Nothing else.
void claim_run_outputs(const std::string& dir);

/// The whole content of a file ("" if it cannot be read).
std::string read_file_text(const std::string& path);

}  // namespace thermosph
