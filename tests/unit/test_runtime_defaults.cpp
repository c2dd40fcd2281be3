// The wait policy the program chooses for itself (sph/runtime_defaults): its team of
// per-step threads spins or sleeps, GNU OpenMP's threads are passive.
#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <string>

#include "sph/runtime_defaults.hpp"

namespace thermosph {
namespace {

TEST(RuntimeDefaults, ThreadsSpinOnlyWhenEachHasAFreeCore) {
  const WaitPolicy idle = choose_wait_policy(0, 2, 2);
  EXPECT_TRUE(idle.spin);
  EXPECT_EQ(idle.variable, "THERMOSPH_TEAM_SPIN");  // the team spins 200 us; OpenMP is passive
  EXPECT_EQ(idle.value, "200");
  EXPECT_TRUE(choose_wait_policy(0, 0, 2).spin);        // all cores, none busy
  EXPECT_TRUE(choose_wait_policy(2, 2, 4).spin);        // two of four busy, two threads
  const WaitPolicy busy = choose_wait_policy(1, 2, 2);  // one busy process: sleep
  EXPECT_FALSE(busy.spin);
  EXPECT_EQ(busy.variable, "THERMOSPH_TEAM_SPIN");
  EXPECT_EQ(busy.value, "0");
  EXPECT_FALSE(choose_wait_policy(3, 2, 4).spin);
  EXPECT_FALSE(choose_wait_policy(1, 0, 2).spin);   // all cores, one of them busy
  EXPECT_FALSE(choose_wait_policy(0, 1, 2).spin);   // one thread waits for no one
  EXPECT_FALSE(choose_wait_policy(0, 4, 2).spin);   // oversubscribed
  EXPECT_FALSE(choose_wait_policy(-1, 2, 2).spin);  // load unknown: as if busy
}

// Sets (or, with nullopt, removes) an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, std::optional<std::string> value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value)
      setenv(name, value->c_str(), 1);
    else
      unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_)
      setenv(name_, old_->c_str(), 1);
    else
      unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(RuntimeDefaults, SpinningIsReadFromTheSettingsAsGnuOpenMpReadsThem) {
  auto spins = [](std::optional<std::string> policy, std::optional<std::string> count,
                  std::optional<std::string> team = std::nullopt) {
    ScopedEnv p("OMP_WAIT_POLICY", policy), c("GOMP_SPINCOUNT", count), t("THERMOSPH_TEAM_SPIN", team);
    return threads_spin_while_waiting();
  };
  EXPECT_TRUE(spins(std::nullopt, std::nullopt));  // libgomp's default: 300 000 spins
  EXPECT_FALSE(spins("passive", std::nullopt));
  EXPECT_FALSE(spins("PASSIVE", std::nullopt));
  EXPECT_TRUE(spins("active", std::nullopt));
  EXPECT_TRUE(spins(std::nullopt, "20000"));
  EXPECT_TRUE(spins("passive", "20000"));  // an explicit count overrides the policy's
  EXPECT_FALSE(spins(std::nullopt, "0"));
  EXPECT_TRUE(spins(std::nullopt, "infinite"));
  // The team's own setting decides over OpenMP's (the per-step passes run on the team).
  EXPECT_TRUE(spins("passive", std::nullopt, "200"));
  EXPECT_FALSE(spins("active", std::nullopt, "0"));
}

TEST(RuntimeDefaults, TheTeamSpinsAsLongAsItsSettingSaysElseAsOpenMpWould) {
  {
    ScopedEnv t("THERMOSPH_TEAM_SPIN", "350"), p("OMP_WAIT_POLICY", "passive");
    EXPECT_EQ(team_spin_microseconds(), 350.0);
  }
  {
    ScopedEnv t("THERMOSPH_TEAM_SPIN", std::nullopt), p("OMP_WAIT_POLICY", "passive"),
        c("GOMP_SPINCOUNT", std::nullopt);
    EXPECT_EQ(team_spin_microseconds(), 0.0);
  }
  {
    ScopedEnv t("THERMOSPH_TEAM_SPIN", std::nullopt), p("OMP_WAIT_POLICY", "active"), c("GOMP_SPINCOUNT", std::nullopt);
    EXPECT_EQ(team_spin_microseconds(), 200.0);
  }
}

TEST(RuntimeDefaults, TheReportSaysWhatTheUserSetWhenTheProgramDidNot) {
  ScopedEnv why("THERMOSPH_WAIT_POLICY", std::nullopt), p("OMP_WAIT_POLICY", "active"),
      c("GOMP_SPINCOUNT", std::nullopt), t("THERMOSPH_TEAM_SPIN", std::nullopt);
  EXPECT_EQ(wait_policy_report(), "as set by the user: OMP_WAIT_POLICY=active");
  ScopedEnv chosen("THERMOSPH_WAIT_POLICY", "spin (GOMP_SPINCOUNT=20000): 0 other running tasks at start");
  EXPECT_EQ(wait_policy_report(), "spin (GOMP_SPINCOUNT=20000): 0 other running tasks at start");
}

}  // namespace
}  // namespace thermosph
