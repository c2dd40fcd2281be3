#include "io/atomic_file.hpp"

#include <filesystem>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace thermosph {

void commit_file(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
}

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot open " + tmp + " for writing");
    out << content;
    out.flush();
    if (!out) throw std::runtime_error("write to " + tmp + " failed");
  }
  commit_file(tmp, path);
}

void claim_run_outputs(const std::string& dir) {
  std::error_code ec;
  for (const char* name : {"summary.json", "history.csv", "energy.csv", "history.png", "energy.png", "temperature.png"})
    for (const std::string suffix : {"", ".tmp"}) std::filesystem::remove(dir + "/" + name + suffix, ec);
}

}  // namespace thermosph
