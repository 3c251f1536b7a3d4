// Progress of `liftopt evaluate` on stderr: plain lines off a terminal (batch jobs, notebooks), none with --quiet.
#include <gtest/gtest.h>

#include <algorithm>

#include "study/progress.hpp"
#include "run_liftopt.hpp"

namespace {

std::string config(const std::string& name) { return std::string(LIFTOPT_SOURCE_DIR) + "/configs/" + name; }

/// 40 small balls in a 40 mm slice, 4 measured revolutions: about 1.5 s on one thread.
const std::string tiny = "--set media.big.count=0 --set media.small.count=40 --set mill.length_m=0.04 --set run.threads=1 "
                         "--set run.measured_revolutions=4 ";

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

// 1000 steps of 1 ms are 1 s simulated; 4 s left at 500 steps/s are 2000 steps ahead, so 1000 of 3000 (33 %) are
// done; 500 steps/s of 100 particles are 0.05 M particle-steps/s.
TEST(Progress, TextNamesPhaseSimulatedTimeShareRateAndTimeLeft) {
  liftopt::dem::ProgressInfo p;
  p.phase = "measure";
  p.phase_done = 1.2;
  p.phase_total = 3;
  p.steps = 1000;
  p.steps_per_second = 500;
  p.wall_seconds = 2;
  p.eta_seconds = 4;
  EXPECT_EQ(liftopt::study::progress_text(p, {1e-3, 100}),
            "measure 1.2/3 rev, simulated 1 s, 33 % done, 0.05 M particle-steps/s, 2 s elapsed, about 4 s left");
  p.phase = "settle";
  EXPECT_EQ(liftopt::study::progress_text(p, {1e-3, 100}).substr(0, 32), "settle 1.2 s of at most 3 s, sim");
}

// The test's stderr is a pipe, as in a batch job: progress comes as whole lines, without carriage returns.
TEST(Progress, EvaluateWritesPlainLinesWhenStderrIsNotATerminal) {
  const cli_testing::Result r = cli_testing::run("evaluate " + config("tehran_lab_mill.toml") + " " + tiny + "--progress-interval 0.2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GE(count(r.output, " % done, "), 2u) << r.output;
  EXPECT_GE(count(r.output, " M particle-steps/s, "), 2u) << r.output;
  EXPECT_NE(r.output.find("measure "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" s left\n"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\r'), std::string::npos) << r.output;
}

TEST(Progress, QuietSilencesIt) {
  const cli_testing::Result r =
      cli_testing::run("evaluate " + config("tehran_lab_mill.toml") + " " + tiny + "--progress-interval 0.2 --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("% done"), std::string::npos) << r.output;
  const cli_testing::Result both = cli_testing::run("evaluate " + config("tehran_lab_mill.toml") + " --quiet --progress");
  EXPECT_EQ(both.status, 2) << both.output;
  EXPECT_NE(both.output.find("--quiet excludes --progress"), std::string::npos) << both.output;
}
