#include "sph/runtime_defaults.hpp"

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace thermosph {

namespace {

// Threads of this process that are runnable now (a library's pool at load time,
// OpenBLAS's say, counts in procs_running too): state R in /proc/self/task/*/stat.
int own_running_threads() {
  int running = 0;
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    std::ifstream stat(task.path() / "stat");
    std::string line;
    std::getline(stat, line);
    const auto close = line.rfind(')');  // the name may hold spaces and parentheses
    if (close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'R') ++running;
  }
  return std::max(running, 1);  // the reader itself is running
}

// Runnable tasks on the machine other than this process's: /proc/stat's
// procs_running less our own, the least of a few samples 5 ms apart so that a
// passing task (a shell, a compiler's start-up) does not count. -1 if unreadable.
// Between samples the process stays runnable (a busy wait, not a sleep): two runs
// started together then each count the other, and both choose to sleep.
int other_running_tasks() {
  int least = -1;
  for (int sample = 0; sample < 4; ++sample) {
    if (sample > 0) {
      const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(5);
      volatile unsigned spin = 0;
      while (std::chrono::steady_clock::now() < until) spin = spin + 1;
    }
    std::ifstream stat("/proc/stat");
    std::string key;
    int running = -1;
    while (stat >> key) {
      if (key == "procs_running") {
        stat >> running;
        break;
      }
      stat.ignore(1 << 20, '\n');
    }
    if (running < 1) return -1;
    const int others = std::max(0, running - own_running_threads());
    least = least < 0 ? others : std::min(least, others);
  }
  return least;
}

int usable_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

// The thread count the run will ask for: --threads N / -j N / --threads=N, else
// OMP_NUM_THREADS, else 0 (all cores). Read before the command line is parsed.
int requested_threads(char** argv) {
  for (int i = 1; argv[i]; ++i) {
    const std::string a = argv[i];
    if ((a == "--threads" || a == "-j") && argv[i + 1]) return std::atoi(argv[i + 1]);
    if (a.rfind("--threads=", 0) == 0) return std::atoi(a.c_str() + 10);
    if (a.size() > 2 && a.rfind("-j", 0) == 0) return std::atoi(a.c_str() + 2);  // -j2
  }
  if (const char* n = std::getenv("OMP_NUM_THREADS")) return std::atoi(n);
  return 0;
}

}  // namespace

WaitPolicy choose_wait_policy(int others_running, int threads, int cores) {
  WaitPolicy p;
  const int used = threads > 0 ? threads : cores;
  // One thread never waits for another; more threads than free cores must not spin
  // (one of them is always off its core); an unreadable load is taken as busy.
  p.spin = used > 1 && others_running >= 0 && others_running + used <= cores;
  // GOMP_SPINCOUNT=20000 (0.2 ms by GNU OpenMP's estimate of 100 000 spins a ms):
  // longer than the serial stretches inside a step, after which the thread sleeps
  // (through a snapshot's output, say). As fast as OMP_WAIT_POLICY=active here
  // (bar_wall 5.81-6.03 s against 5.89-5.99 s, alternated).
  // Since session 22 the per-step passes run on thermosph's own team (sph/thread_team.hpp),
  // whose workers spin for THERMOSPH_TEAM_SPIN microseconds before they sleep; GNU
  // OpenMP's threads (setup, neighbour builds, the heat solvers' large vectors) are made
  // passive either way, so that the two never spin on the same cores (GNU OpenMP's 0.2 ms
  // of spinning after each of its regions next to the team's: bar_wall_ul 1.03 -> 2.73 s).
  p.variable = "THERMOSPH_TEAM_SPIN";
  p.value = p.spin ? "200" : "0";
  return p;
}

void apply_runtime_defaults(char** argv) {
  if (std::getenv("THERMOSPH_RUNTIME_SET")) return;  // this is the restarted process
  bool restart = false;
  if (!std::getenv("OMP_WAIT_POLICY") && !std::getenv("GOMP_SPINCOUNT") && !std::getenv("THERMOSPH_TEAM_SPIN")) {
    const int others = other_running_tasks(), threads = requested_threads(argv), cores = usable_cores();
    const WaitPolicy p = choose_wait_policy(others, threads, cores);
    setenv(p.variable.c_str(), p.value.c_str(), 1);
    setenv("OMP_WAIT_POLICY", "passive", 1);
    std::ostringstream why;
    why << (p.spin ? "spin" : "passive") << " (" << p.variable << "=" << p.value << " us, OMP_WAIT_POLICY=passive): ";
    if (others < 0)
      why << "machine load unreadable";
    else
      why << others << " other running task" << (others == 1 ? "" : "s") << " at start";
    why << ", " << (threads > 0 ? std::to_string(threads) : "all") << " threads, " << cores << " cores";
    setenv("THERMOSPH_WAIT_POLICY", why.str().c_str(), 1);
    restart = true;
  }
  // OpenBLAS (CHOLMOD's BLAS) starts its thread pool when the library loads, and each
  // of its threads spins (sched_yield) for 2^28 cycles before it sleeps: 0.1-0.2 s of a
  // core taken from the OpenMP threads at the start of every run, whether or not the
  // scene calls BLAS (perf, bar_wall, 2 threads: that thread ran 0.1-0.25 s after the
  // start, the main and worker threads' samples fell to 60-85% of their rate). 2^22
  // cycles (~1.5 ms) ends the spin before the run starts and keeps the pool awake through
  // a factorisation's stream of BLAS calls.
  if (!std::getenv("OPENBLAS_THREAD_TIMEOUT") && !std::getenv("GOTO_THREAD_TIMEOUT")) {
    setenv("OPENBLAS_THREAD_TIMEOUT", "22", 1);
    restart = true;
  }
  if (!std::getenv("GLIBC_TUNABLES")) {
    // huge pages, the heap grown 64 MB at a time, one arena (runtime_defaults.hpp)
    setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1:glibc.malloc.top_pad=67108864:glibc.malloc.arena_max=1", 1);
    restart = true;
  }
  if (!restart) return;
  setenv("THERMOSPH_RUNTIME_SET", "1", 1);
  execv("/proc/self/exe", argv);  // returns only on failure
}

std::string wait_policy_report() {
  if (const char* why = std::getenv("THERMOSPH_WAIT_POLICY")) return why;
  std::string s = "as set by the user:";
  if (const char* w = std::getenv("OMP_WAIT_POLICY")) s += std::string(" OMP_WAIT_POLICY=") + w;
  if (const char* c = std::getenv("GOMP_SPINCOUNT")) s += std::string(" GOMP_SPINCOUNT=") + c;
  if (const char* t = std::getenv("THERMOSPH_TEAM_SPIN")) s += std::string(" THERMOSPH_TEAM_SPIN=") + t;
  return s == "as set by the user:" ? "GNU OpenMP default (spins, then sleeps)" : s;
}

double team_spin_microseconds() {
  if (const char* t = std::getenv("THERMOSPH_TEAM_SPIN")) return std::max(0.0, std::strtod(t, nullptr));
  return threads_spin_while_waiting() ? 200.0 : 0.0;  // GOMP_SPINCOUNT=20000's 0.2 ms
}

bool threads_spin_while_waiting() {
  // The team's setting decides where there is one (the per-step passes run on the team).
  if (const char* t = std::getenv("THERMOSPH_TEAM_SPIN")) return std::strtod(t, nullptr) > 0.0;
  // An explicit GOMP_SPINCOUNT decides, whatever the policy (libgomp reads it so);
  // strtod reads "infinite" / "infinity" as inf.
  if (const char* count = std::getenv("GOMP_SPINCOUNT")) return std::strtod(count, nullptr) > 0.0;
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  // Neither set: GNU OpenMP spins for a while (300 000 spins) before it sleeps.
  return !policy || strcasecmp(policy, "passive") != 0;
}

}  // namespace thermosph
