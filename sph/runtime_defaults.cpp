#include "sph/runtime_defaults.hpp"

#include <unistd.h>

#include <cstdlib>

namespace thermosph {

void apply_runtime_defaults(char** argv) {
  if (std::getenv("THERMOSPH_RUNTIME_SET")) return;  // this is the restarted process
  bool restart = false;
  if (!std::getenv("OMP_WAIT_POLICY") && !std::getenv("GOMP_SPINCOUNT")) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    restart = true;
  }
  if (!std::getenv("GLIBC_TUNABLES")) {
    setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1);
    restart = true;
  }
  if (!restart) return;
  setenv("THERMOSPH_RUNTIME_SET", "1", 1);
  execv("/proc/self/exe", argv);  // returns only on failure
}

}  // namespace thermosph
