// Adaptive run length (run.target_relative_stderr, search.target_relative_stderr): a run stops at a whole
// revolution once its stop objectives are known well enough, says why it stopped, keeps a different identity
// from a fixed-length run, and never reports a standard error below the fixed run's of the same length.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <map>
#include <regex>
#include <unistd.h>
#include <cstdio>
#include <iterator>
#include <sys/wait.h>

#include "app/config.hpp"
#include "config_testing.hpp"
#include "core/error.hpp"
#include "study/evaluation.hpp"
#include "study/identity.hpp"

namespace study = liftopt::study;
namespace dem = liftopt::dem;
using liftopt::app::load_config;
using liftopt::core::InputError;
using config_testing::has_problem;

namespace {

std::string tehran() { return std::string(LIFTOPT_SOURCE_DIR) + "/configs/tehran_lab_mill.toml"; }

/// The lab mill cut down to 40 small balls in a 40 mm slice (about a second of DEM a revolution), one thread,
/// at most `max_revs` measured revolutions, stopping on net power alone.
study::MillSpec tiny(int max_revs, std::vector<std::string> more = {}) {
  std::vector<std::string> o = {"media.big.count=0", "media.small.count=40", "mill.length_m=0.04", "run.threads=1",
                                "run.spinup_revolutions=1", "run.measured_revolutions=" + std::to_string(max_revs)};
  o.insert(o.end(), more.begin(), more.end());
  return load_config(tehran(), o);
}

std::vector<std::string> problems_of(const std::vector<std::string>& overrides) { return config_testing::problems_loading(tehran(), overrides); }

// A loose target on net power is met at the end of the second revolution (the first that may stop: one
// revolution cannot show how revolutions differ); one no run can meet runs the whole maximum of three and says
// so. Both spin up exactly one revolution (the maximum).
TEST(AdaptiveLength, ATightTargetRunsLongerThanALooseOneAndSaysWhenItReachedTheMaximum) {
  const study::MillSpec loose_spec = tiny(3, {"search.target_relative_stderr.net_power=0.9"});
  const study::MillSpec tight_spec = tiny(3, {"search.target_relative_stderr.net_power=1e-6"});
  ASSERT_EQ(study::stop_targets(loose_spec).size(), 1u);
  const study::Evaluation loose = study::evaluate_config(loose_spec, false);
  const study::Evaluation tight = study::evaluate_config(tight_spec, false);
  EXPECT_EQ(loose.run.stop_reason, dem::StopReason::precision_reached);
  EXPECT_NEAR(loose.run.measured_revolutions, 2, 1e-4);
  EXPECT_EQ(tight.run.stop_reason, dem::StopReason::maximum_reached);
  EXPECT_NEAR(tight.run.measured_revolutions, 3, 1e-4);
  EXPECT_GT(tight.run.measured_steps, loose.run.measured_steps);
  EXPECT_NEAR(loose.run.spinup_revolutions, 1, 1e-4);
  EXPECT_EQ(loose.run.batches_per_revolution, 4);  // the 4 lifters' pitch
  // the JSON (and so the archive's row) says why and how long
  const nlohmann::json j = study::evaluation_json(tight_spec, tight);
  EXPECT_EQ(j["run_length"]["stop_reason"], "maximum revolutions reached");
  EXPECT_NEAR(j["run_length"]["measured_revolutions"].get<double>(), 3, 1e-4);
  EXPECT_EQ(j["run_length"]["target_relative_stderr"]["net_power"], 1e-6);
  EXPECT_EQ(study::evaluation_json(loose_spec, loose)["run_length"]["stop_reason"], "precision reached");
  EXPECT_NE(study::evaluation_report(tight_spec, tight).find("maximum revolutions reached"), std::string::npos);
  // a run without a target says it had a fixed length
  const study::MillSpec fixed_spec = tiny(1);
  EXPECT_TRUE(study::stop_targets(fixed_spec).empty());
}

// The adaptive run of three revolutions after one of spin-up is the same trajectory as the fixed-length run of
// that length (same seed, same phases), so its means are the fixed run's, and its standard errors, from
// lifter-pitch batches checked against the revolutions, are at least the fixed run's batch means over revolutions.
TEST(AdaptiveLength, ItsStandardErrorsAreNotSmallerThanTheFixedRunsOfTheSameLength) {
  const study::MillSpec adaptive_spec = tiny(3, {"run.target_relative_stderr=1e-6"});
  const study::Evaluation adaptive = study::evaluate_config(adaptive_spec, false);
  ASSERT_EQ(adaptive.run.stop_reason, dem::StopReason::maximum_reached);
  const study::Evaluation fixed = study::evaluate_config(tiny(3), false);
  ASSERT_EQ(fixed.run.stop_reason, dem::StopReason::fixed_length);
  ASSERT_EQ(adaptive.run.steps, fixed.run.steps);
  // the objectives add their pitch batches' sums per revolution in another order than a revolution's own sum:
  // equal to round-off
  auto check = [](const char* what, const dem::Estimate& a, const dem::Estimate& f) {
    EXPECT_NEAR(a.mean, f.mean, 1e-12 * std::abs(f.mean)) << what;
    EXPECT_TRUE(std::isfinite(f.stderr_)) << what;
    EXPECT_GE(a.stderr_, f.stderr_ * (1 - 1e-12)) << what << ": adaptive " << a.stderr_ << " from " << a.batches << " batches, fixed "
                                                  << f.stderr_ << " from " << f.batches;
  };
  check("net power", adaptive.run.net_power_W, fixed.run.net_power_W);
  check("kinetic energy", adaptive.run.kinetic_energy_J, fixed.run.kinetic_energy_J);
  check("torque", adaptive.run.torque_N_m, fixed.run.torque_N_m);
  check("milling rate", adaptive.objectives.milling_rate_J_per_contact, fixed.objectives.milling_rate_J_per_contact);
}

// Spin-up is never shorter than a revolution: half a revolution asked for becomes one in an adaptive run (whose
// loose target is met at the first revolution that may stop, the second).
TEST(AdaptiveLength, SpinUpIsAtLeastOneRevolution) {
  const study::Evaluation e = study::evaluate_config(tiny(2, {"run.spinup_revolutions=0.5", "search.target_relative_stderr.net_power=0.9"}), false);
  EXPECT_NEAR(e.run.spinup_revolutions, 1, 1e-4);
  EXPECT_NEAR(e.run.measured_revolutions, 2, 1e-4);
}

// Which objectives a run stops on, and at what precision: the search's (its number, or its table's entry) before the run's.
TEST(AdaptiveLength, StopTargetsComeFromTheSearchThenTheRun) {
  auto targets = [](const std::vector<std::string>& o) {
    std::map<std::string, double> m;
    for (const study::StopTarget& t : study::stop_targets(load_config(tehran(), o))) m[t.objective] = t.relative_stderr;
    return m;
  };
  EXPECT_TRUE(targets({}).empty());
  const auto all = targets({"run.target_relative_stderr=0.02"});
  EXPECT_EQ(all.size(), 4u);  // the four searched objectives
  EXPECT_EQ(all.at("cataracting_fraction"), 0.02);
  // a key is either a number or a table in TOML: the search's number, or its table over the run's number
  const auto number = targets({"run.target_relative_stderr=0.02", "search.target_relative_stderr=0.05"});
  EXPECT_EQ(number.size(), 4u);
  EXPECT_EQ(number.at("kinetic_energy"), 0.05);
  const auto mixed = targets({"run.target_relative_stderr=0.02", "search.target_relative_stderr.net_power=0.01"});
  EXPECT_EQ(mixed.size(), 4u);
  EXPECT_EQ(mixed.at("net_power"), 0.01);
  EXPECT_EQ(mixed.at("kinetic_energy"), 0.02);
  EXPECT_EQ(targets({"search.target_relative_stderr.kinetic_energy=0.03"}).size(), 1u);
}

// Bad targets are refused before any DEM time, naming the key, the value and what is allowed.
TEST(AdaptiveLength, BadTargetsAreRefusedWithTheirKey) {
  EXPECT_TRUE(has_problem(problems_of({"run.target_relative_stderr=-0.01"}), R"(run\.target_relative_stderr: .*\[0, 1\])"));
  EXPECT_TRUE(has_problem(problems_of({"run.target_relative_stderr=1.5"}), R"(run\.target_relative_stderr)"));
  EXPECT_TRUE(has_problem(problems_of({"run.target_relative_stderr=0.01", "run.measured_revolutions=0.5"}),
                          R"(run\.measured_revolutions: with run\.target_relative_stderr .* at least 1 \(got 0\.5\))"));
  EXPECT_TRUE(has_problem(problems_of({"search.target_relative_stderr=-1"}),
                          R"(search\.target_relative_stderr: must be a relative standard error in \(0, 1\] \(got -1\))"));
  EXPECT_TRUE(has_problem(problems_of({"search.target_relative_stderr.net_powr=0.01"}),
                          R"(search\.target_relative_stderr\.net_powr: unknown objective \(allowed: .*net_power)"));
  EXPECT_TRUE(has_problem(problems_of({"search.target_relative_stderr.impact_energy_rate=0.01"}),
                          R"(search\.target_relative_stderr\.impact_energy_rate: not a searched objective \(searched: net_power, kinetic_energy)"));
  EXPECT_TRUE(has_problem(problems_of({"search.target_relative_stderr.net_power=\"a lot\""}), R"(search\.target_relative_stderr\.net_power: must be)"));
}

// A target of 0 is no target: the fixed-length run of the default, with its identity, so one revolution is fine
// (a [search.fidelities] level sets it to run fixed-length on a config with a target).
TEST(AdaptiveLength, AZeroTargetIsAFixedLengthRun) {
  EXPECT_TRUE(problems_of({"run.target_relative_stderr=0", "run.measured_revolutions=1"}).empty());
  EXPECT_EQ(study::evaluation_identity(load_config(tehran(), {"run.target_relative_stderr=0"})), study::evaluation_identity(load_config(tehran())));
}

// An archive never mixes fixed-length evaluations with adaptive ones, or adaptive ones of different targets; a
// config without a target keeps the identity it had.
TEST(AdaptiveLength, TargetsAreInTheEvaluationIdentity) {
  const auto fixed = study::evaluation_identity(load_config(tehran()));
  EXPECT_EQ(fixed.count("config.run.target_relative_stderr"), 0u);
  EXPECT_EQ(fixed.count("config.search.target_relative_stderr"), 0u);
  const auto one = study::evaluation_identity(load_config(tehran(), {"run.target_relative_stderr=0.01"}));
  const auto two = study::evaluation_identity(load_config(tehran(), {"run.target_relative_stderr=0.02"}));
  const auto per = study::evaluation_identity(load_config(tehran(), {"search.target_relative_stderr.net_power=0.01"}));
  EXPECT_NE(fixed, one);
  EXPECT_NE(one, two);
  EXPECT_NE(fixed, per);
  EXPECT_EQ(one.at("config.run.target_relative_stderr"), "0.01");
  EXPECT_EQ(per.at("config.search.objective_target_relative_stderr.net_power"), "0.01");
}

// The stop test runs at the end of measured revolution 2 and later, and trusts a standard error from 4 batches
// or more (study/evaluation.hpp). A maximum the stop can never use is refused before any DEM time, naming the
// key, its value and what is allowed: a window of 1 revolution whatever the target.
TEST(AdaptiveLength, AMaximumOfOneRevolutionWithATargetIsRefused) {
  EXPECT_TRUE(has_problem(problems_of({"run.target_relative_stderr=0.02", "run.measured_revolutions=1.5"}),
                          R"(^--set run\.measured_revolutions=1\.5: run\.measured_revolutions: .*a maximum of 1 whole revolution always runs in full and run\.target_relative_stderr = 0\.02 can never end it \(got 1\.5; allowed: at least 2)"));
  EXPECT_TRUE(has_problem(problems_of({"search.target_relative_stderr.net_power=0.02", "run.measured_revolutions=1"}),
                          R"(search\.target_relative_stderr\.net_power = 0\.02 can never end it \(got 1;)"));
  EXPECT_TRUE(problems_of({"run.target_relative_stderr=0.02", "run.measured_revolutions=2"}).empty());
  EXPECT_TRUE(problems_of({"run.measured_revolutions=1"}).empty());  // a fixed-length run of one revolution is fine
}

// 11 lifters (prime, above 8) give one batch a revolution (study/mill_case.hpp), so a net power target needs 4
// revolutions: evaluate refuses 3 before any DEM time (exit 2, file, key, value, allowed); 12 lifters (4 pitch
// batches a revolution) may stop at 2 or 3, and 11 may at 4. A search over lifter counts only warns, once.
TEST(AdaptiveLength, APrimeLifterCountAboveEightNeedsFourRevolutionsForATarget) {
  const auto eleven = load_config(tehran(), {"lifters.count=11", "run.target_relative_stderr=0.02", "run.measured_revolutions=3"});
  try {
    study::check_stop_targets_reachable(eleven);
    ADD_FAILURE() << "11 lifters over 3 revolutions were not refused";
  } catch (const InputError& e) {
    EXPECT_EQ(e.problems().size(), 1u);  // one message for every target it concerns
    EXPECT_TRUE(has_problem(e.problems(), R"(--set run\.measured_revolutions=3: run\.measured_revolutions: lifter count 11 repeats only over a whole revolution .*can never meet the targets of net_power \(run\.target_relative_stderr = 0\.02\), kinetic_energy .* \(got 3; allowed: at least 4, or a lifter count with a divisor from 2 to 8\))"));
  }
  EXPECT_NO_THROW(study::check_stop_targets_reachable(load_config(tehran(), {"lifters.count=11", "run.target_relative_stderr=0.02", "run.measured_revolutions=4"})));
  EXPECT_NO_THROW(study::check_stop_targets_reachable(load_config(tehran(), {"lifters.count=12", "run.target_relative_stderr=0.02", "run.measured_revolutions=3"})));
  EXPECT_NO_THROW(study::check_stop_targets_reachable(load_config(tehran(), {"lifters.count=11", "run.measured_revolutions=3"})));
  // the command line: refused before the run, nothing written
  const auto json = std::filesystem::temp_directory_path() / ("liftopt_adaptive_eleven_" + std::to_string(::getpid()) + ".json");
  const std::string cmd = std::string(LIFTOPT_BINARY) + " evaluate " + tehran() +
                          " --set lifters.count=11 --set run.target_relative_stderr=0.02 --set run.measured_revolutions=3 --json " + json.string() + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_TRUE(pipe);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  const int raw = pclose(pipe);
  EXPECT_EQ(WEXITSTATUS(raw), 2) << out;
  EXPECT_NE(out.find("run.measured_revolutions: lifter count 11 repeats only over a whole revolution"), std::string::npos) << out;
  EXPECT_EQ(out.find("time step"), std::string::npos) << out;  // no run started
  EXPECT_FALSE(std::filesystem::exists(json));
  // a search whose designs set the count (Bian's 8 to 32 lifters): 11, 13, 17, 19, 23, 29 and 31 stop only at the
  // maximum, the others may stop early; the lab mill's 0 to 8 has 1
  const std::string bian = std::string(LIFTOPT_SOURCE_DIR) + "/configs/bian_573.toml";
  const std::vector<std::string> warned = study::check_search_stop_targets(load_config(bian, {"run.target_relative_stderr=0.02", "run.measured_revolutions=3"}));
  ASSERT_EQ(warned.size(), 1u);
  EXPECT_NE(warned[0].find("warning: run.measured_revolutions: designs with lifter count 11, 13, 17, 19, ... repeat only over a whole revolution"),
            std::string::npos) << warned[0];
  EXPECT_TRUE(study::check_search_stop_targets(load_config(bian, {"run.target_relative_stderr=0.02", "run.measured_revolutions=4"})).empty());
  EXPECT_EQ(study::check_search_stop_targets(load_config(tehran(), {"run.target_relative_stderr=0.02", "run.measured_revolutions=3"})).size(), 1u);
}

// The grinding figures' standard errors come from whole revolutions whatever the liner (objectives/grinding), so a
// target on one needs 4 of them; the file's line is named.
TEST(AdaptiveLength, AGrindingTargetNeedsFourRevolutions) {
  const auto path = std::filesystem::temp_directory_path() / ("liftopt_adaptive_grind_" + std::to_string(::getpid()) + ".toml");
  std::ifstream in(tehran());
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text = text.substr(0, text.find("[search]")) + "[ore]\nA = 50\nb = 1\n\n[search]\nobjectives = [\"grinding_rate:max\", \"net_power:min\"]\n"
         "target_relative_stderr = { grinding_rate = 0.05 }\n\"lifters.count\" = { min = 2, max = 8 }\n";
  std::ofstream(path) << text;
  try {
    load_config(path.string(), {"run.measured_revolutions=3"});
    ADD_FAILURE() << "a grinding target over 3 revolutions was not refused";
  } catch (const InputError& e) {
    EXPECT_TRUE(has_problem(e.problems(), R"(run\.measured_revolutions: grinding_rate's standard error comes from whole revolutions .*can never meet search\.target_relative_stderr\.grinding_rate = 0\.05 \(got 3; allowed: at least 4, or no target for grinding_rate\))"));
  }
  EXPECT_NO_THROW(load_config(path.string(), {"run.measured_revolutions=4"}));
  std::filesystem::remove(path);
}

}  // namespace
