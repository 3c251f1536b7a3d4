// The Pareto front as optimize and pareto print it: a table a user can paste or diff (no trailing blanks, no
// stray blank line first, a unit in every heading), for the built-in test problem and a problem of one's own.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "run_liftopt.hpp"

namespace {

namespace fs = std::filesystem;
using cli_testing::Result;

fs::path scratch() { return cli_testing::scratch_folder("front_table"); }

std::string no_outputs() { return " --csv '' --plot ''"; }

/// The lines of `text` that end in a blank, each quoted.
std::string lines_with_trailing_blanks(const std::string& text) {
  std::istringstream in(text);
  std::string line, bad;
  while (std::getline(in, line))
    if (!line.empty() && (line.back() == ' ' || line.back() == '\t')) bad += "'" + line + "'\n";
  return bad;
}

/// A problem of one's own (not a mill): two variables, f1 in m and f2 in s, answered by a shell command from
/// the run's id, so that a search of a few designs takes a fraction of a second.
fs::path own_problem(const fs::path& dir) {
  std::ofstream(dir / "driver.sh") << "id=$(sed -n 's/^ *\"id\": \\([0-9]*\\),*$/\\1/p' \"$LIFTOPT_REQUEST\")\n"
                                      "echo \"{\\\"objectives\\\": {\\\"f1\\\": $id, \\\"f2\\\": $((10 - id))}}\" > \"$LIFTOPT_RESULT\"\n";
  const fs::path cfg = dir / "own.toml";
  std::ofstream(cfg) << "[search]\nobjectives = [\"f1:min\", \"f2:min\"]\nunits = { f1 = \"m\", f2 = \"s\" }\nbudget = 4\n"
                        "batch = 1\ninitial_designs = 4\nx1 = { min = 0.0, max = 1.0 }\nx2 = { min = 0.0, max = 1.0 }\n\n"
                        "[search.evaluator]\ncommand = \"/bin/sh {config_dir}/driver.sh\"\n";
  return cfg;
}

}  // namespace

TEST(FrontTable, ParetoOfTheTestProblemHasNoTrailingBlanksAndNoLeadingBlankLine) {
  const std::string db = cli_testing::fresh_archive(scratch(), "zdt1.db");
  ASSERT_EQ(cli_testing::run("optimize --problem zdt1 --budget 10 --initial 6 --archive " + db).status, 0);
  const Result r = cli_testing::run("pareto " + db + no_outputs());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.rfind("liftopt pareto " + db + ": Pareto front of 10 successful evaluations", 0), 0u) << r.output;
  EXPECT_EQ(lines_with_trailing_blanks(r.output), "") << r.output;
}

TEST(FrontTable, OptimizeOfOnesOwnProblemHasNoTrailingBlanks) {
  const fs::path dir = scratch() / "own";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Result r = cli_testing::run("optimize " + own_problem(dir).string() + " --archive " + (dir / "own.db").string() + no_outputs());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("f1 [m]"), std::string::npos) << r.output;
  EXPECT_EQ(lines_with_trailing_blanks(r.output), "") << r.output;
}

TEST(FrontTable, TheTestProblemsObjectivesAreHeadedAsUnitless) {
  const std::string db = cli_testing::fresh_archive(scratch(), "unitless.db");
  ASSERT_EQ(cli_testing::run("optimize --problem zdt1 --budget 8 --initial 6 --archive " + db).status, 0);
  const Result r = cli_testing::run("pareto " + db + no_outputs());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("f1 [-]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("f2 [-]"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("[]"), std::string::npos) << r.output;
}

// A resumed search whose budget is already spent runs nothing: its time is in seconds, not "1.46e-04 min".
TEST(FrontTable, AResumeThatRunsNothingGivesItsTimeInSeconds) {
  const fs::path dir = scratch() / "resume";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string cfg = own_problem(dir).string(), db = (dir / "own.db").string();
  ASSERT_EQ(cli_testing::run("optimize " + cfg + " --archive " + db + no_outputs()).status, 0);
  const Result r = cli_testing::run("optimize " + cfg + " --resume --archive " + db + no_outputs());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto at = r.output.find("4 ok, 0 failed, 0 invalid (not simulated) in ");
  ASSERT_NE(at, std::string::npos) << r.output;
  const std::string line = r.output.substr(at, r.output.find('\n', at) - at);
  EXPECT_EQ(line.substr(line.size() - 2), " s") << line;
  EXPECT_EQ(line.find("e-"), std::string::npos) << line;  // a plain number, not 1.46e-04
}

// The progress line's hypervolume says what it is a volume of, as the final line does.
TEST(FrontTable, TheProgressLinesHypervolumeSaysWhatItIsOf) {
  const fs::path dir = scratch() / "progress";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Result r = cli_testing::run("optimize " + own_problem(dir).string() + " --archive " + (dir / "own.db").string() + no_outputs());
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream in(r.output);
  int progress_lines = 0;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("  [", 0) == 0) {
      ++progress_lines;
      EXPECT_NE(line.find(" | hypervolume "), std::string::npos) << line;
      EXPECT_NE(line.find(" (of the minimised objectives, in their units), "), std::string::npos) << line;
    }
  EXPECT_EQ(progress_lines, 4) << r.output;
}
