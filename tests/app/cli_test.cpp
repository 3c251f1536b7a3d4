// The liftopt command line as a user meets it: exit statuses, messages on stderr, and no half-written files.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <unistd.h>
#include <fstream>
#include <regex>
#include <sys/wait.h>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_liftopt.hpp"

namespace {

using cli_testing::Result;
Result liftopt(const std::string& args) { return cli_testing::run(args); }

std::string config(const std::string& name) { return std::string(LIFTOPT_SOURCE_DIR) + "/configs/" + name; }

std::filesystem::path scratch() { return cli_testing::scratch_folder("cli_test"); }

/// A tiny density fit: 40 small balls in a 40 mm slice without lifters, 2 setups (60 and 80 rpm), budget 4, on
/// disk in `name`.calibrate.db (removed first), with `run_sets` for the run; returns the command line.
std::string tiny_fit(const std::string& name, const std::string& run_sets) {
  const auto csv = scratch() / (name + "_measured.csv");
  std::ofstream(csv) << "setup,mill.speed_rpm,measured_net_power_W\nslow,60,0.95\nfast,80,1.25\n";
  const auto db = scratch() / (name + ".calibrate.db");
  std::filesystem::remove(db);
  return "calibrate " + config("tehran_lab_mill.toml") +
         " --set media.big.count=0 --set media.small.count=40 --set mill.length_m=0.04 --set lifters.count=0 " +
         run_sets + " --measured " + csv.string() + " --fit materials.glass_small.density_kg_m3 --budget 4 --archive " + db.string();
}

/// Whether `out` prints some figure as exactly known: "± 0" followed by no further digit.
bool claims_an_exact_figure(const std::string& out) {
  for (auto at = out.find("± 0"); at != std::string::npos; at = out.find("± 0", at + 1)) {
    const std::size_t next = at + std::string("± 0").size();
    if (next >= out.size() || (out[next] != '.' && !std::isdigit(static_cast<unsigned char>(out[next])))) return true;
  }
  return false;
}

/// evaluate of 40 small balls in a 40 mm slice of the lab mill without lifters (well under a second a
/// revolution), up to the value of run.measured_revolutions, which the caller appends.
std::string tiny_evaluate() {
  return "evaluate " + config("tehran_lab_mill.toml") +
         " --set media.big.count=0 --set media.small.count=40 --set mill.length_m=0.04 --set lifters.count=0"
         " --set run.spinup_revolutions=0.5 --set run.threads=1 --quiet --set run.measured_revolutions=";
}

}  // namespace

TEST(Cli, NoCommandIsAnInputError) {
  const Result r = liftopt("");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("A subcommand is required"), std::string::npos) << r.output;
}

// A count or size that must be positive says so in words: CLI11's own check printed its range as 0 to 1.8e308
// written out in over 300 digits.
TEST(Cli, ANonPositiveNumberOptionSaysWhatIsAllowed) {
  const Result r = liftopt("optimize " + config("tehran_lab_mill.toml") + " --budget 0");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--budget: must be a number > 0 (got 0)"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("179769"), std::string::npos) << r.output;
  const Result f = liftopt("trajectory " + config("tehran_lab_mill.toml") + " --friction -0.1");
  EXPECT_EQ(f.status, 2);
  EXPECT_NE(f.output.find("--friction: must be a number >= 0 (got -0.1)"), std::string::npos) << f.output;
  const Result w = liftopt("optimize " + config("tehran_lab_mill.toml") + " --jobs two");
  EXPECT_EQ(w.status, 2);
  EXPECT_NE(w.output.find("--jobs"), std::string::npos) << w.output;
}

// --executor mpi's help says what the ranks of that command do: a sweep and a calibration have no search.
TEST(Cli, ExecutorHelpSaysWhatEachCommandsRanksDo) {
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"optimize", "rank 0 searches, ranks 1..K-1 evaluate"},
      {"sweep", "rank 0 owns the archive and prints the table, ranks 1..K-1 simulate the designs"},
      {"calibrate", "rank 0 fits, ranks 1..K-1 simulate the parameter sets"}};
  for (const auto& [command, ranks] : commands) {
    const Result r = liftopt(command + " --help");
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("(under `mpirun -n K`: " + ranks + ")"), std::string::npos) << command << ":\n" << r.output;
  }
}

TEST(Cli, MissingConfigFile) {
  const Result r = liftopt("geometry /nonexistent/mill.toml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("liftopt: error: /nonexistent/mill.toml: no such file"), std::string::npos) << r.output;
}

TEST(Cli, UnknownKeyFromTheCommandLine) {
  const Result r = liftopt("geometry " + config("tehran_lab_mill.toml") + " --set lifters.heigth_m=0.01");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--set lifters.heigth_m=0.01: lifters.heigth_m: unknown key"), std::string::npos) << r.output;
}

TEST(Cli, BadInputWritesNoOutputFile) {
  const auto json = scratch() / "never.json";
  std::filesystem::remove(json);
  const Result r = liftopt("evaluate " + config("tehran_lab_mill.toml") + " --set mill.speed_rpm=-5 --json " + json.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("mill.speed_rpm: out of range (got -5"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(json));
}

// A folder whose permission bits allow writing but where no file can be made (/proc; root passes every access()
// check) is refused before the run, not after it when the result is written.
TEST(Cli, AnOutputFolderWhereNoFileCanBeMadeIsRefusedBeforeTheRun) {
  const auto t0 = std::chrono::steady_clock::now();
  const Result r = liftopt("evaluate " + config("tehran_lab_mill.toml") + " --quiet --json /proc/liftopt_never.json");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--json /proc/liftopt_never.json: folder /proc "), std::string::npos) << r.output;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5) << r.output;  // no DEM run
  EXPECT_FALSE(std::filesystem::exists("/proc/liftopt_never.json"));
}

TEST(Cli, UnknownProfileListsTheKnownOnes) {
  const Result r = liftopt("geometry " + config("tehran_lab_mill.toml") + " --set lifters.profile=hexagonal");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("allowed: rectangular, trapezoidal, triangular, ladder, semicircle, tilted_roof"), std::string::npos)
      << r.output;
}

TEST(Cli, SweepRejectsABadGridBeforeAnyRun) {
  const Result r = liftopt("sweep " + config("tehran_lab_mill.toml") + " --grid lifters.count=4,x --csv ''");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("design [count=x]"), std::string::npos) << r.output;
}

TEST(Cli, CalibrateNeedsAFitOrCoefficientOnly) {
  const Result r = liftopt("calibrate " + config("tehran_lab_mill.toml") + " --measured " + config("tehran_measured.csv"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("say what to fit (--fit materials.NAME.FIELD[=LO:HI], repeatable) or give --coefficient-only"), std::string::npos)
      << r.output;
}

TEST(Cli, CalibrateChecksEverySetupBeforeAnyRun) {
  const auto csv = scratch() / "typo.csv";
  std::ofstream(csv) << "setup,lifters.count,lifters.heigth_m,measured_net_power_W\nA,4,0.006,12\n";
  const auto json = scratch() / "never_calibrated.json";
  std::filesystem::remove(json);
  const Result r = liftopt("calibrate " + config("tehran_lab_mill.toml") + " --measured " + csv.string() +
                           " --coefficient-only --json " + json.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find(csv.string() + ":2: column lifters.heigth_m: not a config key"), std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(json));
}

// A tiny fit (40 balls, 2 setups, 4 parameter sets) on disk, then the same command with --resume: every finished
// evaluation is reused from the archive, none is simulated again, and the answer is the same. One measured
// revolution is one batch, so every power's standard error is undefined (NaN): the archive must carry that too.
// One measured revolution is one batch: no setup's power has a standard error, so neither has the loss. The table,
// the JSON and the CSV say "unknown" (no ±, null, an empty field), never an exact "± 0".
TEST(Cli, CalibrateOfOneRevolutionRunsClaimsNoStandardError) {
  const auto csv_in = scratch() / "one_rev_measured.csv";
  std::ofstream(csv_in) << "setup,mill.speed_rpm,measured_net_power_W\nslow,60,0.95\nfast,80,1.25\n";
  const auto json = scratch() / "one_rev.json", csv = scratch() / "one_rev.csv";
  const Result r = liftopt("calibrate " + config("tehran_lab_mill.toml") +
                           " --set media.big.count=0 --set media.small.count=40 --set mill.length_m=0.04 --set lifters.count=0"
                           " --set run.measured_revolutions=1 --set run.spinup_revolutions=0.5 --set run.threads=1 --coefficient-only --jobs 2"
                           " --measured " + csv_in.string() + " --json " + json.string() + " --csv " + csv.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto loss_line = r.output.substr(r.output.find("loss (mean squared relative error)"));
  EXPECT_EQ(loss_line.substr(0, loss_line.find('\n')).find("±"), std::string::npos) << r.output;
  EXPECT_FALSE(claims_an_exact_figure(r.output)) << r.output;
  EXPECT_EQ(r.output.find("± one standard error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("setups at the config's values (no standard errors: they need 2 or more whole measured revolutions)"),
            std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_TRUE(j.at("loss_stderr").is_null()) << j.dump(2);
  for (const auto& s : j.at("setups")) EXPECT_TRUE(s.at("predicted_stderr_W").is_null()) << j.dump(2);
  std::ifstream c(csv);
  std::string header, row;
  std::getline(c, header);
  int rows = 0;
  while (std::getline(c, row)) {
    // "slow","mill.speed_rpm=60",measured,predicted,predicted_stderr_W,...: no field holds a comma; the fifth is empty
    std::vector<std::string> fields(1);
    for (char ch : row) {
      if (ch == ',') fields.emplace_back();
      else fields.back().push_back(ch);
    }
    ASSERT_GE(fields.size(), 5u) << row;
    EXPECT_EQ(fields[4], "") << row;
    ++rows;
  }
  EXPECT_EQ(rows, 2);
}

TEST(Cli, CalibrateResumesWithoutRerunningFinishedEvaluations) {
  const std::string cmd =
      tiny_fit("tiny", "--set run.measured_revolutions=1 --set run.spinup_revolutions=0.5 --set run.threads=1") + " --jobs 2";
  const Result first = liftopt(cmd);
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_NE(first.output.find("[4/4]"), std::string::npos) << first.output;
  const Result again = liftopt(cmd);
  EXPECT_EQ(again.status, 2);  // an archive of that name exists: refuse to mix fits
  EXPECT_NE(again.output.find("continue it with --resume"), std::string::npos) << again.output;
  const Result resumed = liftopt(cmd + " --resume");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(resumed.output.find("/4] "), std::string::npos) << resumed.output;  // no progress line: nothing simulated again
  for (const Result* run : {&first, &resumed}) EXPECT_FALSE(claims_an_exact_figure(run->output)) << run->output;  // unknown, not exact
  const auto fitted = [](const std::string& out) { return out.substr(out.find("fitted values"), 120); };
  EXPECT_EQ(fitted(first.output), fitted(resumed.output));
}

// A window of one revolution is one batch: evaluate prints its figures without ± and its summary line says so
// (it said "1 revolutions", and that ± is one standard error over them, above figures that carried none), while
// two revolutions give standard errors and keep the line.
TEST(Cli, EvaluateOfOneRevolutionSaysItHasNoStandardErrors) {
  const Result one = liftopt(tiny_evaluate() + "1");
  ASSERT_EQ(one.status, 0) << one.output;
  EXPECT_NE(one.output.find("(1 revolution after 0.5 of spin-up); no standard errors: they need 2 or more whole measured revolutions\n"),
            std::string::npos) << one.output;
  EXPECT_EQ(one.output.find("±"), std::string::npos) << one.output;
  const Result two = liftopt(tiny_evaluate() + "2");
  ASSERT_EQ(two.status, 0) << two.output;
  EXPECT_NE(two.output.find("(2 revolutions after 0.5 of spin-up); ± is one standard error over revolutions\n"), std::string::npos)
      << two.output;
}

// The regime line's figures carry their units, as every other printed number does: the mass fractions are
// named as such and the charge angle's scatter is in degrees (they were bare numbers).
TEST(Cli, EvaluateRegimeLineGivesItsNumbersTheirUnits) {
  const Result r = liftopt(tiny_evaluate() + "2");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::size_t at = r.output.find("  regime ");
  ASSERT_NE(at, std::string::npos) << r.output;
  const std::string line = r.output.substr(at, r.output.find('\n', at) - at);
  EXPECT_TRUE(std::regex_search(line, std::regex(R"(\(mass fractions airborne [0-9.e+-]+, turning with shell [0-9.e+-]+ \(above axis )"
                                                 R"([0-9.e+-]+\); charge angle [0-9.e+-]+ deg \(sd [0-9.e+-]+ deg\)\)$)")))
      << line;
}

// A problem with a line of --design FILE quotes the line's key and value as written, as --set does: the message
// said "lifters.heigt_m=0.0080000000000000002" for "lifters.heigt_m = 0.008".
TEST(Cli, EvaluateDesignFileProblemsQuoteTheValueAsWritten) {
  const auto design = scratch() / "typo_design.txt";
  std::ofstream(design) << "lifters.count = 8\nlifters.heigt_m = 0.008\n";
  const Result r = liftopt("evaluate " + config("tehran_lab_mill.toml") + " --design " + design.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(design.string() + ":2: lifters.heigt_m=0.008: lifters.heigt_m: unknown key (known: "), std::string::npos)
      << r.output;
}

// What is checked about a run.* key only once the charge is placed (the time step against the critical one, a
// stop target the lifters' batches can never meet) names where the key was set, as every other check does: the
// --set that gave it, or the file's line and column. Both messages named only the file.
TEST(Cli, EvaluateRunChecksAfterReadingNameTheKeysPosition) {
  const Result step = liftopt("evaluate " + config("tehran_lab_mill.toml") + " --set run.timestep_s=0.01");
  EXPECT_EQ(step.status, 2) << step.output;
  EXPECT_NE(step.output.find("liftopt: error: --set run.timestep_s=0.01: run.timestep_s: 0.01 s is 273 of the critical time step"),
            std::string::npos) << step.output;
  // run.measured_revolutions = 3 is in the file; --set lifters.count=11 leaves one batch a revolution
  std::ifstream in(config("tehran_lab_mill.toml"));
  std::string text;
  int line = 0, column = 0;
  for (int n = 1; std::getline(in, text) && line == 0; ++n)
    if (text.rfind("measured_revolutions", 0) == 0) line = n, column = static_cast<int>(text.find('=')) + 3;
  ASSERT_GT(line, 0) << "run.measured_revolutions not found in the lab mill's config";
  const Result batches = liftopt("evaluate " + config("tehran_lab_mill.toml") + " --set run.target_relative_stderr=0.02 --set lifters.count=11");
  EXPECT_EQ(batches.status, 2) << batches.output;
  EXPECT_NE(batches.output.find("tehran_lab_mill.toml:" + std::to_string(line) + ":" + std::to_string(column) +
                                ": run.measured_revolutions: lifter count 11 repeats only over a whole revolution"),
            std::string::npos) << batches.output;
}

// A surrogate fit's budget under 4 is refused before the fit's head, which named an archive as "(new)" that the
// refusal then never made; the message gives the value and what is allowed.
TEST(Cli, CalibrateRefusesATooSmallBudgetBeforeNamingAnArchive) {
  std::string cmd = tiny_fit("small_budget", "--set run.measured_revolutions=1");
  cmd.replace(cmd.find("--budget 4"), std::string("--budget 4").size(), "--budget 2");
  const Result r = liftopt(cmd);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("calibrate: --budget 2: too small for the surrogate fit (got 2; allowed: 4 or more"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("archive "), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(scratch() / "small_budget.calibrate.db"));
}

// A fit whose every DEM run fails: the surrogate path names each failure on its progress line, and a direct fit
// that fails before any evaluation finished removes the archive it created, so nothing is in the way of the
// next run (no --resume or --overwrite needed).
TEST(Cli, FailedCalibrationRunsNameTheErrorAndAnEmptyArchiveIsNoObstacle) {
  // 10 ms is far too short for 40 dropped balls to come to rest: every run is a RunError
  const std::string cmd = tiny_fit("failing", "--set run.settle_max_s=0.01 --set run.threads=1");
  const auto db = scratch() / "failing.calibrate.db";
  const Result surrogate = liftopt(cmd);
  EXPECT_EQ(surrogate.status, 3) << surrogate.output;
  EXPECT_NE(surrogate.output.find("[1/4] materials.glass_small.density_kg_m3=3381 -> failed: setup 'slow' (line 2): DEM run failed: "
                                  "the charge did not settle within settle_max_s = 0.01 s"), std::string::npos) << surrogate.output;
  EXPECT_EQ(surrogate.output.find("rms relative error"), std::string::npos) << surrogate.output;
  std::filesystem::remove(db);
  const Result direct = liftopt(cmd + " --method direct");
  EXPECT_EQ(direct.status, 3) << direct.output;
  EXPECT_FALSE(std::filesystem::exists(db));  // created before the first run, removed again as it stayed empty
  const Result again = liftopt(cmd + " --method direct");
  EXPECT_EQ(again.status, 3) << again.output;  // the same run error, not "an archive of that name exists"
  EXPECT_NE(again.output.find("did not settle within settle_max_s"), std::string::npos) << again.output;
  EXPECT_EQ(again.output.find("continue it with --resume"), std::string::npos) << again.output;
}

// A file in the archive's place that is not a liftopt archive is named as such and left as it was.
TEST(Cli, OptimizeLeavesAFileThatIsNoArchiveAlone) {
  const auto path = scratch() / "not_an_archive.db";
  std::ofstream(path) << "field notes\n";
  const Result r = liftopt("optimize " + config("tehran_lab_mill.toml") + " --budget 2 --archive " + path.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(path.string() + ": a file of that name exists and is not a liftopt archive"), std::string::npos) << r.output;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "field notes");
}

TEST(Cli, CalibrateRefusesFittedColumnsAndRangesTheConfigRefuses) {
  const auto csv = scratch() / "fitted_column.csv";
  std::ofstream(csv) << "setup,materials.glass_big.restitution,measured_net_power_W\nA,0.5,12\n";
  const Result r = liftopt("calibrate " + config("tehran_lab_mill.toml") + " --measured " + csv.string() +
                           " --fit materials.glass_big.restitution=0.1:1.2");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("column materials.glass_big.restitution is fitted (--fit materials.glass_big.restitution)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("at the upper end of the --fit ranges: --fit materials.glass_big.restitution = 1.2: "
                          "materials.glass_big.restitution: out of range (got 1.2; allowed (0, 1])"),
            std::string::npos)
      << r.output;
}

// Output paths are checked before the DEM runs, so a typo in a folder name costs no simulation time.
TEST(Cli, EvaluateChecksOutputFoldersBeforeTheRun) {
  const Result r = liftopt("evaluate " + config("tehran_lab_mill.toml") + " --json /nonexistent-folder/lab.json");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--json /nonexistent-folder/lab.json: folder /nonexistent-folder does not exist"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("net power"), std::string::npos) << r.output;  // nothing was simulated
}

// Every command checks every output it will write, with the allowed extensions, before any simulation and before
// its first file: a bad path is an input error (exit 2), never the run-failure code 3.
TEST(Cli, EveryOutputPathIsCheckedWithItsExtension) {
  const std::string lab = config("tehran_lab_mill.toml");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"geometry " + lab + " --stl missing/x.stl", "--stl missing/x.stl: folder missing does not exist (allowed: a file in an existing, writable folder)"},
      {"geometry " + lab + " --stl x.obj", "--stl x.obj: unknown file extension '.obj' (allowed: .stl)"},
      {"geometry " + lab + " --picture x.gif", "--picture x.gif: unknown file extension '.gif' (allowed: .png, .svg)"},
      {"evaluate " + lab + " --json lab.txt", "--json lab.txt: unknown file extension '.txt' (allowed: .json)"},
      {"evaluate " + lab + " --csv " + scratch().string(), "--csv " + scratch().string() + ": no file extension (allowed: .csv)"},
      {"evaluate " + lab + " --snapshot x.jpg", "--snapshot x.jpg: unknown file extension '.jpg' (allowed: .png, .svg)"},
      {"sweep " + lab + " --grid lifters.count=4,6 --csv x.json", "--csv x.json: unknown file extension '.json' (allowed: .csv)"},
      {"trajectory " + lab + " --csv x.txt", "--csv x.txt: unknown file extension '.txt' (allowed: .csv)"},
      {"optimize " + lab + " --plot x.pdf", "--plot x.pdf: unknown file extension '.pdf' (allowed: .svg, .png)"},
      {"optimize --problem zdt1 --json x.csv", "--json x.csv: unknown file extension '.csv' (allowed: .json)"},
      {"calibrate " + lab + " --measured " + config("tehran_measured.csv") + " --coefficient-only --json x.txt",
       "--json x.txt: unknown file extension '.txt' (allowed: .json)"},
  };
  for (const auto& [args, message] : cases) {
    SCOPED_TRACE(args);
    const Result r = liftopt(args);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("liftopt: error: " + message), std::string::npos) << r.output;
  }
}

// optimize checked --csv, --plot and --json only after the whole search: now before it, and no archive is made.
TEST(Cli, OptimizeChecksItsOutputsBeforeTheSearch) {
  const auto db = scratch() / "never_searched.search.db";
  std::filesystem::remove(db);
  const Result r = liftopt("optimize " + config("tehran_lab_mill.toml") + " --budget 2 --csv /nonexistent-folder/p.csv --archive " + db.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--csv /nonexistent-folder/p.csv: folder /nonexistent-folder does not exist"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(db));
}

// pareto wrote the CSV and then failed on the plot's extension: now nothing is written.
TEST(Cli, ParetoWritesNothingWhenThePlotPathIsBad) {
  const auto db = scratch() / "zdt1_for_pareto.db";
  const auto csv = scratch() / "zdt1_front.csv";
  std::filesystem::remove(db);
  std::filesystem::remove(csv);
  ASSERT_EQ(liftopt("optimize --problem zdt1 --budget 12 --archive " + db.string()).status, 0);
  const Result r = liftopt("pareto " + db.string() + " --csv " + csv.string() + " --plot x.gif");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--plot x.gif: unknown file extension '.gif' (allowed: .svg, .png)"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(csv));
}

// 1e-12 m ran for minutes; the floor keeps a mesh at a few MB.
TEST(Cli, ChordToleranceBelowTheFloorIsRefused) {
  const Result r = liftopt("geometry " + config("tehran_lab_mill.toml") + " --chord-tolerance 1e-12 --stl " + (scratch() / "fine.stl").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--chord-tolerance 1.00e-12: below the floor of 1.00e-06 m (allowed: >= max(1e-6 m, 1e-6 x the mill diameter))"),
            std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(scratch() / "fine.stl"));
}

// The step count no longer overflows: 1e-20 s is refused with the run's length, exit 2, before any DEM step.
TEST(Cli, EvaluateRefusesARunThatWouldNeverEnd) {
  const Result r = liftopt("evaluate " + config("tehran_lab_mill.toml") + " --quiet --set run.timestep_s=1e-20");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("run.max_particle_steps: the run would take"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("net power"), std::string::npos) << r.output;
}

namespace {
/// 40 small balls in a 40 mm slice without lifters, half a revolution of spin-up and one measured: about 1 s.
const std::string kTinyRun = " --set media.big.count=0 --set media.small.count=40 --set mill.length_m=0.04 --set lifters.count=0"
                             " --set run.measured_revolutions=1 --set run.spinup_revolutions=0.5 --set run.threads=1";
}  // namespace

// A fixed step of 3.6e-5 s is 0.98 of the lab mill's critical 3.66e-5 s: legal (warned), and the energy books
// miss by about -12 %, far beyond the 5 % tolerance, where the automatic 0.2 of it closes to about 0.1 %. The
// report, stderr and the JSON flag the first, which exits 3 (a run gone numerically wrong) with its files
// written for diagnosis, or 0 when run.allow_energy_mismatch allows it; the second passes.
TEST(Cli, EvaluateFlagsAnEnergyBalanceBeyondTheTolerance) {
  const auto json = scratch() / "energy_flagged.json";
  const Result bad = liftopt("evaluate " + config("tehran_lab_mill.toml") + kTinyRun + " --set run.timestep_s=3.6e-5 --quiet --json " + json.string());
  ASSERT_EQ(bad.status, 3) << bad.output;
  const Result allowed = liftopt("evaluate " + config("tehran_lab_mill.toml") + kTinyRun +
                                 " --set run.timestep_s=3.6e-5 --set run.allow_energy_mismatch=true --quiet");
  EXPECT_EQ(allowed.status, 0) << allowed.output;
  EXPECT_NE(allowed.output.find("ENERGY BALANCE FAILED"), std::string::npos) << allowed.output;
  EXPECT_NE(bad.output.find("warning: run.timestep_s: 3.60e-05 s is 0.983 of the critical time step 3.66e-05 s"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("ENERGY BALANCE FAILED: energy balance misses by -"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("(tolerance 5 %, run.energy_balance_tolerance): the run is numerically suspect"), std::string::npos) << bad.output;
  std::ifstream in(json);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"ok\": false"), std::string::npos) << text;
  EXPECT_NE(text.find("\"tolerance\": 0.05"), std::string::npos) << text;

  const Result good = liftopt("evaluate " + config("tehran_lab_mill.toml") + kTinyRun + " --quiet");
  ASSERT_EQ(good.status, 0) << good.output;
  EXPECT_NE(good.output.find("% of the work; tolerance 5 %)"), std::string::npos) << good.output;
  EXPECT_EQ(good.output.find("ENERGY BALANCE FAILED"), std::string::npos) << good.output;
}

// In a search such a run is a failed evaluation (its figures would mislead the surrogate), named in the archive,
// unless run.allow_energy_mismatch = true. A tolerance of 1e-6 makes any run miss it.
TEST(Cli, OptimizeFailsAnEvaluationWhoseEnergyBalanceMisses) {
  const auto db = scratch() / "energy.search.db";
  const auto csv = scratch() / "energy.csv";
  const std::string base = "optimize " + config("tehran_lab_mill.toml") + kTinyRun +
                           " --set run.energy_balance_tolerance=1e-6 --budget 1 --initial 1 --plot '' --csv " + csv.string() +
                           " --archive " + db.string();
  std::filesystem::remove(db);
  const Result failed = liftopt(base);
  ASSERT_EQ(failed.status, 0) << failed.output;
  EXPECT_NE(failed.output.find("0 ok, 1 failed"), std::string::npos) << failed.output;
  std::ifstream in(csv);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("energy balance misses by"), std::string::npos) << text;
  EXPECT_NE(text.find("set run.allow_energy_mismatch = true to keep such runs"), std::string::npos) << text;
  std::filesystem::remove(db);
  const Result allowed = liftopt(base + " --set run.allow_energy_mismatch=true");
  ASSERT_EQ(allowed.status, 0) << allowed.output;
  EXPECT_NE(allowed.output.find("1 ok, 0 failed"), std::string::npos) << allowed.output;
}

TEST(Cli, GeometryRefusesAPitchBelowTheFloorAndWritesNoStl) {
  const auto stl = scratch() / "tiny_pitch.stl";
  std::filesystem::remove(stl);
  const Result r = liftopt("geometry " + config("tehran_lab_mill.toml") + " --set lifters.helical_pitch_m=1e-9 --stl " + stl.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("[helical_pitch_too_short]"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(stl));
}

// --measured /dev/zero read 4.2 GB before failing: now it must be a regular file of at most 64 MiB, in UTF-8
// (a Latin-1 label failed the JSON with exit 4 after every DEM run).
TEST(Cli, CalibrateMeasuredFileMustBeASmallRegularUtf8File) {
  const std::string base = "calibrate " + config("tehran_lab_mill.toml") + " --coefficient-only --measured ";
  Result r = liftopt(base + "/dev/zero");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--measured /dev/zero: not a regular file (allowed: a CSV file of at most 64 MiB)"), std::string::npos) << r.output;
  r = liftopt(base + scratch().string());
  EXPECT_NE(r.output.find(": not a regular file"), std::string::npos) << r.output;
  const auto big = scratch() / "huge_measured.csv";
  { std::ofstream(big) << "setup,measured_net_power_W\n"; }
  std::filesystem::resize_file(big, 65ull << 20);  // sparse: nothing is written
  r = liftopt(base + big.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("huge_measured.csv: 65 MiB (allowed: a CSV file of at most 64 MiB)"), std::string::npos) << r.output;
  std::filesystem::remove(big);
  const auto latin1 = scratch() / "latin1_measured.csv";
  std::ofstream(latin1) << "setup,mill.speed_rpm,measured_net_power_W\nvitesse r\xe9" "duite,60,0.95\n";
  r = liftopt(base + latin1.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(latin1.string() + ":2:10: byte \\xE9 is not UTF-8 (allowed: UTF-8 text; save the CSV as UTF-8)"), std::string::npos)
      << r.output;
}

// A run length refused for the base config is refused before the search starts, not once per design.
TEST(Cli, OptimizeRefusesAnEndlessRunBeforeTheSearch) {
  const auto db = scratch() / "endless.search.db";
  std::filesystem::remove(db);
  const Result r = liftopt("optimize " + config("tehran_lab_mill.toml") + " --set run.timestep_s=1e-20 --budget 2 --archive " + db.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("run.max_particle_steps: the run would take"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(db));
}

TEST(Cli, OutputPathThatIsAFolderAndAMissingMeasuredFile) {
  const auto folder = scratch() / "looks_like.csv";
  std::filesystem::create_directories(folder);
  Result r = liftopt("trajectory " + config("tehran_lab_mill.toml") + " --csv " + folder.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--csv " + folder.string() + ": is a folder (allowed: a file name, e.g. out.csv)"), std::string::npos) << r.output;
  r = liftopt("calibrate " + config("tehran_lab_mill.toml") + " --coefficient-only --measured /nonexistent/m.csv");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--measured /nonexistent/m.csv: no such file"), std::string::npos) << r.output;
}

// sweep ran every design into the refusal and exited 0 with a table of "failed": now exit 2 before the first.
TEST(Cli, SweepRefusesAnEndlessRunBeforeTheFirstDesign) {
  const Result r = liftopt("sweep " + config("tehran_lab_mill.toml") + " --grid lifters.count=4,6 --set run.timestep_s=1e-20 --csv ''");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("design [count=4]: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("run.max_particle_steps: the run would take"), std::string::npos) << r.output;
}

TEST(Cli, CalibrateRefusesAnEndlessRunBeforeAnySetupRuns) {
  const Result r = liftopt("calibrate " + config("tehran_lab_mill.toml") + " --coefficient-only --set run.timestep_s=1e-20 --measured " +
                           config("tehran_measured.csv"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("run.max_particle_steps: the run would take"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("simulating every setup"), std::string::npos) << r.output;
}

// The report scales the run's power per metre of mill length and, given mill.belly_length_m, to the whole mill
// a slice stands for; the JSON carries the same figures, and the belly length leaves the design's identity alone.
TEST(Cli, EvaluatePrintsPowerPerMetreAndForTheWholeMill) {
  const auto json = scratch() / "per_metre.json";
  const Result r = liftopt("evaluate " + config("tehran_lab_mill.toml") + kTinyRun +
                           " --set mill.belly_length_m=6 --quiet --json " + json.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("net power per metre of mill length "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("for the whole mill (belly length 6 m) "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Morrell C-model charge motion "), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  const double per_length = j["net_power_per_length_W_m"].get<double>();
  EXPECT_NEAR(per_length, j["net_power_W"].get<double>() / 0.04, 1e-9 * std::abs(per_length)) << j.dump();
  EXPECT_NEAR(j["net_power_whole_mill_W"].get<double>(), 6 * per_length, 1e-9 * std::abs(per_length));
  EXPECT_GT(j["empirical_power_estimates"]["morrell_charge_motion_W"].get<double>(), 0);
}
