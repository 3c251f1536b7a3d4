// Every output path of every command that writes files, given a place it cannot write to: an input error (exit 2)
// naming the option and the path, before any DEM time is spent, with no file left behind. The base config is the
// full Tehran lab mill (590 balls): one evaluate of it took 25 s on this 2-core machine, sweep, optimize and
// calibrate run several designs of it, and the --problem search has a budget of 400, so a check that came after
// the work would miss the 5 s allowed here. geometry, trajectory and pareto run no DEM: for them a late check
// shows as a different message or a file written.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <unistd.h>

#include "run_liftopt.hpp"

namespace fs = std::filesystem;

namespace {

std::string source(const std::string& relative) { return std::string(LIFTOPT_SOURCE_DIR) + "/" + relative; }

/// One output option of one command.
struct Output {
  std::string name;     ///< test name part, e.g. "optimize_archive"
  std::string command;  ///< the command line before the outputs; {archive} is a finished search's archive
  std::string option;   ///< e.g. "--archive"
  std::string file;     ///< a good file (or folder) name for it, e.g. "out.db"
  bool folder = false;  ///< the option names a folder the command creates (--plots, --vtk)
  /// The command's other outputs with good names, so that nothing goes to the working folder.
  std::map<std::string, std::string> others;
  std::string written;  ///< the file the command writes and names in its message, if not `file`
};

/// Where the path points.
enum class Place {
  missing_folder,  ///< a file in a folder that does not exist (a folder option creates its missing parents)
  read_only,       ///< a file in an existing folder without write permission (chmod 0555)
  under_a_file,    ///< a file "in" an existing regular file
  read_only_file,  ///< an existing file without write permission (chmod 0444; for a folder option a 0555 folder)
};
const char* place_names[] = {"MissingFolder", "ReadOnlyFolder", "UnderAFile", "ReadOnlyFile"};

struct Case {
  Output output;
  Place place;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.output.option << " of `" << c.output.command << "`, " << place_names[static_cast<int>(c.place)]; }

std::vector<Output> outputs() {
  const std::string mill = source("configs/tehran_lab_mill.toml");
  const std::string geometry = "geometry " + mill;
  const std::string evaluate = "evaluate " + mill + " --quiet";
  const std::string sweep = "sweep " + mill + " --grid lifters.count=4,6";
  const std::string trajectory = "trajectory " + mill;
  const std::string optimize = "optimize " + mill;
  const std::string problem = "optimize --problem zdt1 --budget 400";
  const std::string pareto = "pareto {archive}";
  const std::string calibrate = "calibrate " + mill + " --measured " + source("configs/tehran_measured.csv") +
                                " --fit materials.glass_small.friction --budget 4";
  const std::map<std::string, std::string> ev{{"--json", "e.json"}, {"--csv", "e.csv"}, {"--snapshot", "e.png"},
                                              {"--plots", "plots"}, {"--vtk", "vtk"}};
  const std::map<std::string, std::string> sw{{"--json", "s.json"}, {"--csv", "s.csv"}, {"--archive", "s.db"}};
  const std::map<std::string, std::string> op{{"--json", "o.json"}, {"--csv", "o.csv"}, {"--plot", "o.svg"}, {"--archive", "o.db"}};
  const std::map<std::string, std::string> pr{{"--json", "p.json"}, {"--archive", "p.db"}};
  const std::map<std::string, std::string> pa{{"--json", "p.json"}, {"--csv", "p.csv"}, {"--plot", "p.svg"}};
  const std::map<std::string, std::string> ca{{"--json", "c.json"}, {"--csv", "c.csv"}, {"--archive", "c.db"}};
  const std::map<std::string, std::string> ge{{"--stl", "g.stl"}, {"--picture", "g.svg"}};
  // name, command, option, file name, the other outputs; then the folder flag and the name written, if not the file name
  const auto out = [](std::string name, std::string command, std::string option, std::string file,
                      std::map<std::string, std::string> others, bool folder = false, std::string written = "") {
    return Output{std::move(name), std::move(command), std::move(option), std::move(file), folder, std::move(others), std::move(written)};
  };
  return {
      out("geometry_stl", geometry, "--stl", "out.stl", ge),
      out("geometry_picture_svg", geometry, "--picture", "out.svg", ge),
      out("geometry_picture_png", geometry, "--picture", "out.png", ge),
      out("evaluate_json", evaluate, "--json", "out.json", ev),
      out("evaluate_csv", evaluate, "--csv", "out.csv", ev),
      out("evaluate_snapshot", evaluate, "--snapshot", "out.png", ev),
      out("evaluate_snapshots", evaluate + " --snapshots 3", "--snapshot", "out.svg", ev, false, "out-000.svg"),
      out("evaluate_plots", evaluate, "--plots", "plots", ev, true),
      out("evaluate_vtk", evaluate, "--vtk", "vtk", ev, true),
      out("sweep_csv", sweep, "--csv", "out.csv", sw),
      out("sweep_json", sweep, "--json", "out.json", sw),
      out("sweep_archive", sweep, "--archive", "out.db", sw),
      out("trajectory_csv", trajectory, "--csv", "out.csv", {}),
      out("optimize_archive", optimize, "--archive", "out.db", op),
      out("optimize_json", optimize, "--json", "out.json", op),
      out("optimize_csv", optimize, "--csv", "out.csv", op),
      out("optimize_plot", optimize, "--plot", "out.svg", op),
      out("optimize_problem_archive", problem, "--archive", "out.db", pr),
      out("optimize_problem_json", problem, "--json", "out.json", pr),
      out("pareto_json", pareto, "--json", "out.json", pa),
      out("pareto_csv", pareto, "--csv", "out.csv", pa),
      out("pareto_plot", pareto, "--plot", "out.png", pa),
      out("calibrate_json", calibrate, "--json", "out.json", ca),
      out("calibrate_csv", calibrate, "--csv", "out.csv", ca),
      out("calibrate_archive", calibrate, "--archive", "out.db", ca),
  };
}

std::vector<Case> cases() {
  std::vector<Case> out;
  for (const Output& o : outputs())
    for (const Place p : {Place::missing_folder, Place::read_only, Place::under_a_file, Place::read_only_file})
      // A folder option creates its missing parents (documented), so a missing folder is no error for it.
      if (!(o.folder && p == Place::missing_folder)) out.push_back({o, p});
  return out;
}

std::string case_name(const testing::TestParamInfo<Case>& i) {
  return i.param.output.name + "_" + place_names[static_cast<int>(i.param.place)];
}

/// Every file and folder under `dir`.
std::set<std::string> tree(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) out.insert(fs::relative(e.path(), dir).string());
  return out;
}

/// Permissions bind every user but root, and CI runs as root: there the read-only cases run liftopt as the
/// unprivileged user nobody (setpriv, util-linux), with the folders it must write made writable for it.
/// Empty: run as this user. nullopt: root without setpriv, so the case cannot be checked.
/// Also nullopt when nobody cannot run the binary or read the shipped configs (a checkout under a private home).
std::optional<std::string> unprivileged_prefix() {
  if (::geteuid() != 0) return std::string();
  if (!fs::exists("/usr/bin/setpriv")) return std::nullopt;
  const std::string prefix = "/usr/bin/setpriv --reuid=65534 --regid=65534 --clear-groups ";
  static const bool usable = [&] {
    const std::string readable = prefix + "/usr/bin/test -r " + source("configs/tehran_lab_mill.toml");
    return cli_testing::run("--version", prefix).status == 0 && std::system(readable.c_str()) == 0;
  }();
  if (!usable) return std::nullopt;
  return prefix;
}

/// Lets the user nobody write `p` (a folder or a file) when the test runs as root.
void open_for_nobody(const fs::path& p) {
  if (::geteuid() != 0) return;
  std::error_code ec;
  fs::permissions(p, fs::is_directory(p, ec) ? fs::perms(0777) : fs::perms(0666), ec);
}

class OutputPath : public testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    // Per process and per test: ctest runs tests of several worktrees at once on one /tmp.
    dir_ = fs::temp_directory_path() / ("liftopt_output_paths_" + std::to_string(::getpid()) + "_" + GetParam().output.name + "_" +
                                        std::to_string(static_cast<int>(GetParam().place)));
    std::error_code ec;
    fs::remove_all(dir_, ec);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    for (const auto& d : {dir_ / "read_only", dir_ / "old"})
      if (fs::exists(d, ec)) fs::permissions(d, fs::perms::owner_all, ec);
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

TEST_P(OutputPath, IsAnInputErrorBeforeAnyRunAndWritesNothing) {
  const Case& c = GetParam();
  const bool permissions = c.place == Place::read_only || c.place == Place::read_only_file;
  const std::optional<std::string> prefix = permissions ? unprivileged_prefix() : std::string();
  if (!prefix) GTEST_SKIP() << "root writes to read-only files and folders, and cannot run liftopt as nobody here";

  std::string command = c.output.command;
  if (const auto at = command.find("{archive}"); at != std::string::npos) {
    // a finished (tiny) search to read the front from
    const fs::path archive = dir_ / "input" / "search.db";
    fs::create_directories(archive.parent_path());
    const cli_testing::Result made =
        cli_testing::run("optimize --problem zdt1 --budget 6 --initial 6 --archive " + archive.string());
    ASSERT_EQ(made.status, 0) << made.output;
    if (!prefix->empty())  // the reader (as nobody) opens the archive and its WAL files
      for (const auto& e : fs::recursive_directory_iterator(archive.parent_path())) open_for_nobody(e.path());
    if (!prefix->empty()) open_for_nobody(archive.parent_path());
    command.replace(at, 9, archive.string());
  }
  fs::path bad;  // the path given
  const std::string written = c.output.written.empty() ? c.output.file : c.output.written;
  switch (c.place) {
    case Place::missing_folder: bad = dir_ / "no_such_folder" / c.output.file; break;
    case Place::read_only:
      fs::create_directories(dir_ / "read_only");
      fs::permissions(dir_ / "read_only", fs::perms(0555));
      bad = dir_ / "read_only" / c.output.file;
      break;
    case Place::under_a_file:
      std::ofstream(dir_ / "a_file") << "not a folder\n";
      bad = dir_ / "a_file" / c.output.file;
      break;
    case Place::read_only_file:
      fs::create_directories(dir_ / "old");
      bad = dir_ / "old" / c.output.file;
      if (c.output.folder) {
        fs::create_directories(bad);
        fs::permissions(bad, fs::perms(0555));
      } else {
        std::ofstream(bad.parent_path() / written) << "an earlier result\n";
        fs::permissions(bad.parent_path() / written, fs::perms(0444));
      }
      break;
  }
  const fs::path good = dir_ / "good";
  fs::create_directories(good);
  if (!prefix->empty()) open_for_nobody(good);
  for (const auto& [option, file] : c.output.others)
    if (option != c.output.option) command += " " + option + " " + (good / file).string();
  command += " " + c.output.option + " " + bad.string();
  const std::set<std::string> before = tree(dir_);

  const auto start = std::chrono::steady_clock::now();
  const cli_testing::Result r = cli_testing::run(command, *prefix);
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  EXPECT_EQ(r.status, 2) << command << "\n" << r.output;
  EXPECT_NE(r.output.find("liftopt: error: " + c.output.option + " " + (bad.parent_path() / written).string() + ": "), std::string::npos)
      << command << "\n" << r.output;
  EXPECT_LT(elapsed_s, 5.0) << command << "\n" << r.output;
  EXPECT_EQ(tree(dir_), before) << command << "\n" << r.output;
  if (c.place == Place::read_only_file && !c.output.folder) {
    std::ifstream in(bad.parent_path() / written);
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "an earlier result");
  }
}

INSTANTIATE_TEST_SUITE_P(Commands, OutputPath, testing::ValuesIn(cases()), case_name);

}  // namespace

namespace {

/// A command whose default output goes to the working folder, and the option and file name of that default.
struct DefaultOutput {
  std::string name, command, option, file;
};
void PrintTo(const DefaultOutput& d, std::ostream* os) { *os << d.option << " " << d.file << " of `" << d.command << "`"; }

std::vector<DefaultOutput> default_outputs() {
  const std::string mill = source("configs/tehran_lab_mill.toml");
  const std::string sweep = "sweep " + mill + " --grid lifters.count=4,6";
  const std::string calibrate = "calibrate " + mill + " --measured " + source("configs/tehran_measured.csv") +
                                " --fit materials.glass_small.friction --budget 4";
  return {{"sweep_csv", sweep, "--csv", "sweep.csv"},
          {"sweep_archive", sweep + " --csv ''", "--archive", "tehran_lab_mill.sweep.db"},
          {"optimize_csv", "optimize " + mill, "--csv", "pareto.csv"},
          {"optimize_plot", "optimize " + mill + " --csv ''", "--plot", "pareto.svg"},
          {"optimize_archive", "optimize " + mill + " --csv '' --plot ''", "--archive", "tehran_lab_mill.search.db"},
          {"pareto_csv", "pareto {archive}", "--csv", "pareto.csv"},
          {"pareto_plot", "pareto {archive} --csv ''", "--plot", "pareto.svg"},
          {"calibrate_archive", calibrate, "--archive", "tehran_lab_mill.calibrate.db"}};
}

class DefaultOutputPath : public testing::TestWithParam<DefaultOutput> {};

// Without the option the file goes to the working folder; a read-only one is refused as a given path would be.
TEST_P(DefaultOutputPath, InAReadOnlyWorkingFolderIsAnInputErrorBeforeAnyRun) {
  const std::optional<std::string> prefix = unprivileged_prefix();
  if (!prefix) GTEST_SKIP() << "root writes into read-only folders, and cannot run liftopt as nobody here";
  const DefaultOutput& d = GetParam();
  const fs::path base = fs::temp_directory_path() / ("liftopt_default_outputs_" + std::to_string(::getpid()) + "_" + d.name);
  std::error_code ec;
  fs::remove_all(base, ec);
  const fs::path work = base / "work";
  fs::create_directories(work);
  std::string command = d.command;
  if (const auto at = command.find("{archive}"); at != std::string::npos) {
    const fs::path archive = base / "search.db";
    const cli_testing::Result made = cli_testing::run("optimize --problem zdt1 --budget 6 --initial 6 --archive " + archive.string());
    ASSERT_EQ(made.status, 0) << made.output;
    if (!prefix->empty())
      for (const auto& e : fs::directory_iterator(base))
        if (e.path() != work) open_for_nobody(e.path());
    if (!prefix->empty()) open_for_nobody(base);
    command.replace(at, 9, archive.string());
  }
  fs::permissions(work, fs::perms(0555));
  const fs::path cwd = fs::current_path();
  fs::current_path(work);  // the child inherits it; each test runs in its own process under ctest
  const auto start = std::chrono::steady_clock::now();
  const cli_testing::Result r = cli_testing::run(command, *prefix);
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fs::current_path(cwd);

  EXPECT_EQ(r.status, 2) << command << "\n" << r.output;
  EXPECT_NE(r.output.find("liftopt: error: " + d.option + " " + d.file + ": folder . is not writable"), std::string::npos)
      << command << "\n" << r.output;
  EXPECT_LT(elapsed_s, 5.0) << command << "\n" << r.output;
  EXPECT_TRUE(fs::is_empty(work)) << command << "\n" << r.output;
  fs::permissions(work, fs::perms::owner_all, ec);
  fs::remove_all(base, ec);
}

INSTANTIATE_TEST_SUITE_P(Commands, DefaultOutputPath, testing::ValuesIn(default_outputs()),
                         [](const testing::TestParamInfo<DefaultOutput>& i) { return i.param.name; });

}  // namespace
