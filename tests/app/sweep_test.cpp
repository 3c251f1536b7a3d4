// liftopt sweep as a user meets it: each design named in its output, a failure or a crash of one design is one
// failed design, a sweep resumes from its archive, and a killed sweep leaves no worker behind.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "run_liftopt.hpp"

namespace {

using namespace std::chrono_literals;

std::string config(const std::string& name) { return std::string(LIFTOPT_SOURCE_DIR) + "/configs/" + name; }

std::filesystem::path scratch() { return cli_testing::scratch_folder("sweep_test"); }

void remove_archive(const std::filesystem::path& db) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db.string() + suffix);
}

/// 40 small balls in a 40 mm slice of the lab mill: a design runs in about 0.3 s on one thread.
const std::string tiny = "--set media.big.count=0 --set media.small.count=40 --set mill.length_m=0.04 --set run.threads=1 "
                         "--set run.spinup_revolutions=0.5 ";

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// liftopt started in the background (stdout and stderr to `log`); the test is its children's subreaper, so the
/// workers of a killed liftopt come to it and can be reaped.
struct Background {
  pid_t pid = -1;
  explicit Background(const std::vector<std::string>& args, const std::filesystem::path& log) {
    ::prctl(PR_SET_CHILD_SUBREAPER, 1);
    pid = ::fork();
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      std::vector<char*> argv{const_cast<char*>(LIFTOPT_BINARY)};
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(LIFTOPT_BINARY, argv.data());
      ::_exit(127);
    }
  }
  /// The PIDs of its child processes (the sweep's workers).
  std::vector<pid_t> children() const {
    std::ifstream in("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children");
    std::vector<pid_t> out;
    for (pid_t c; in >> c;) out.push_back(c);
    return out;
  }
  /// Waits until it has `n` children (at most 20 s); returns them.
  std::vector<pid_t> wait_for_children(std::size_t n) const {
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    std::vector<pid_t> c = children();
    while (c.size() < n && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(20ms);
      c = children();
    }
    return c;
  }
  int wait() {
    int status = 0;
    ::waitpid(pid, &status, 0);
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  ~Background() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
    while (::waitpid(-1, nullptr, WNOHANG) > 0) {
    }
    ::prctl(PR_SET_CHILD_SUBREAPER, 0);
  }
};

/// True while `pid` runs (a zombie, or no such process, is dead).
bool alive(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!f || !std::getline(f, line)) return false;
  const auto paren = line.rfind(')');
  return paren != std::string::npos && paren + 2 < line.size() && line[paren + 2] != 'Z' && line[paren + 2] != 'X';
}

std::vector<std::string> split_args(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string a; in >> a;) v.push_back(a);
  return v;
}

}  // namespace

// Three designs, one of each outcome: a settle limit of 10 ms is far too short for 40 dropped balls (a RunError
// in that design only), a 0.5 m lifter in a 0.25 m mill is an invalid layout (never simulated), and 10 s is
// enough. Each JSON entry names its design with typed values, and carries its status and, where not ok, why.
TEST(Sweep, EachEntryNamesItsDesignAndStatus) {
  const auto db = scratch() / "outcomes.sweep.db";
  remove_archive(db);
  const auto json = scratch() / "outcomes.json", csv = scratch() / "outcomes.csv";
  const cli_testing::Result r = cli_testing::run(
      "sweep " + config("tehran_lab_mill.toml") + " " + tiny + "--set run.measured_revolutions=1 --set lifters.count=4 " +
      "--grid run.settle_max_s=0.01,10 --grid lifters.height_m=0.006,0.5 --grid 'lifters.profile=\"rectangular\"' --jobs 2 --archive " + db.string() + " --json " +
      json.string() + " --csv " + csv.string());
  EXPECT_EQ(r.status, 3) << r.output;  // not every design is ok
  const nlohmann::json all = nlohmann::json::parse(read(json));
  ASSERT_EQ(all.size(), 4u) << all.dump(2);
  std::map<std::pair<double, double>, nlohmann::json> by_design;
  for (const auto& e : all) {
    ASSERT_TRUE(e["design"]["run.settle_max_s"].is_number()) << e["design"];
    ASSERT_TRUE(e["design"]["lifters.height_m"].is_number()) << e["design"];
    EXPECT_EQ(e["design"]["lifters.profile"], "rectangular") << e["design"];  // a TOML string, without its quotes
    EXPECT_EQ(e["design"].size(), 3u) << e["design"];  // the swept keys only
    by_design[{e["design"]["run.settle_max_s"].get<double>(), e["design"]["lifters.height_m"].get<double>()}] = e;
  }
  const nlohmann::json& ok = by_design[{10, 0.006}];
  EXPECT_EQ(ok["status"], "ok") << ok.dump();
  EXPECT_TRUE(ok["net_power_W"].is_number());
  EXPECT_FALSE(ok.contains("error"));
  const nlohmann::json& failed = by_design[{0.01, 0.006}];
  EXPECT_EQ(failed["status"], "failed");
  EXPECT_NE(failed["error"].get<std::string>().find("did not settle within settle_max_s = 0.01 s"), std::string::npos) << failed;
  for (double settle : {0.01, 10.0}) {
    const nlohmann::json& invalid = by_design[{settle, 0.5}];
    EXPECT_EQ(invalid["status"], "invalid");
    EXPECT_NE(invalid["error"].get<std::string>().find("[lifter_too_tall]"), std::string::npos) << invalid;
  }
  const std::string table = read(csv);
  EXPECT_NE(table.find("run.settle_max_s,lifters.height_m,lifters.profile,status,"), std::string::npos) << table;
  EXPECT_NE(table.find("\n10,0.006,rectangular,ok,"), std::string::npos) << table;
  EXPECT_NE(table.find("\n0.01,0.006,rectangular,failed,"), std::string::npos) << table;
  EXPECT_NE(table.find("\n0.01,0.5,rectangular,invalid,"), std::string::npos) << table;
}

/// The fields of one CSV line: commas inside a double-quoted field do not split it.
std::size_t csv_fields(const std::string& line) {
  std::size_t n = 1;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) ++n;
  }
  return n;
}

// A design that did not run (here two invalid layouts, never simulated) leaves its objective and regime fields
// empty and keeps wall_seconds and error in their own columns: every line has the header's field count.
TEST(Sweep, RowsOfDesignsThatDidNotRunKeepTheHeadersColumns) {
  const auto db = scratch() / "columns.sweep.db";
  remove_archive(db);
  const auto csv = scratch() / "columns.csv";
  const cli_testing::Result r = cli_testing::run("sweep " + config("tehran_lab_mill.toml") + " " + tiny +
                                                 "--set lifters.count=4 --grid lifters.height_m=0.5,0.6 --archive " + db.string() +
                                                 " --csv " + csv.string());
  EXPECT_EQ(r.status, 3) << r.output;
  std::istringstream in(read(csv));
  std::string header;
  ASSERT_TRUE(std::getline(in, header));
  EXPECT_TRUE(header.ends_with(",regime,wall_seconds,error")) << header;
  int rows = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    EXPECT_EQ(csv_fields(line), csv_fields(header)) << header << "\n" << line;
    EXPECT_NE(line.find(",invalid,"), std::string::npos) << line;
    EXPECT_TRUE(line.ends_with("\"")) << line;  // the last field is the quoted error
  }
  EXPECT_EQ(rows, 2);
}

/// A tiny sweep of one revolution into the fresh archive `name`.sweep.db, with its evaluations in `json`, up to
/// the values of its one swept key, lifters.count (the caller appends them and any option).
std::string count_sweep(const std::string& name, const std::filesystem::path& json) {
  const auto db = scratch() / (name + ".sweep.db");
  remove_archive(db);
  return "sweep " + config("tehran_lab_mill.toml") + " " + tiny + "--set run.measured_revolutions=1 " + "--archive " + db.string() +
         " --json " + json.string() + " --csv '' --grid lifters.count=";
}

// A sweep stores each finished design in its archive; the same command refuses to overwrite it, and with
// --resume and a grown grid runs only the new design and reports the stored ones exactly as before.
TEST(Sweep, ResumesFromItsArchiveRunningOnlyNewDesigns) {
  const auto json = scratch() / "resume.json";
  const std::string base = count_sweep("resume", json);
  const cli_testing::Result first = cli_testing::run(base + "0,4");
  ASSERT_EQ(first.status, 0) << first.output;
  const nlohmann::json before = nlohmann::json::parse(read(json));
  const cli_testing::Result again = cli_testing::run(base + "0,4");
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_NE(again.output.find("continue it with --resume"), std::string::npos) << again.output;
  const cli_testing::Result grown = cli_testing::run(base + "0,4,6 --resume");
  ASSERT_EQ(grown.status, 0) << grown.output;
  EXPECT_NE(grown.output.find("3 designs (2 already in"), std::string::npos) << grown.output;
  EXPECT_NE(grown.output.find("count=0: "), std::string::npos);
  EXPECT_NE(grown.output.find(" (stored)"), std::string::npos) << grown.output;
  const nlohmann::json after = nlohmann::json::parse(read(json));
  ASSERT_EQ(after.size(), 3u);
  EXPECT_EQ(after[0], before[0]);  // the stored evaluation, not a new run
  EXPECT_EQ(after[1], before[1]);
  EXPECT_EQ(after[2]["design"]["lifters.count"], 6);
  EXPECT_EQ(after[2]["status"], "ok");
}

// The refusal of an existing archive says "replace it with --overwrite": sweep takes that option (it did not, so
// the advice was an unknown option) and runs the new grid alone into a fresh archive.
TEST(Sweep, OverwriteReplacesAStoredSweep) {
  const auto json = scratch() / "overwrite.json";
  const std::string base = count_sweep("overwrite", json);
  const cli_testing::Result first = cli_testing::run(base + "0,4");
  ASSERT_EQ(first.status, 0) << first.output;
  const cli_testing::Result replaced = cli_testing::run(base + "6 --overwrite");
  ASSERT_EQ(replaced.status, 0) << replaced.output;
  EXPECT_NE(replaced.output.find("1 design, 1 to simulate"), std::string::npos) << replaced.output;
  const nlohmann::json after = nlohmann::json::parse(read(json));
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(after[0]["design"]["lifters.count"], 6);
  const cli_testing::Result resumed = cli_testing::run(base + "6 --resume");  // the archive holds the new sweep only
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("1 design (1 already in"), std::string::npos) << resumed.output;
  const cli_testing::Result both = cli_testing::run(base + "6 --resume --overwrite");
  EXPECT_EQ(both.status, 2) << both.output;
  EXPECT_NE(both.output.find("--resume excludes --overwrite"), std::string::npos) << both.output;
}

// A worker killed from outside (as the out-of-memory killer would) fails its design, not the sweep: the other
// design still runs and both are reported.
TEST(Sweep, AKilledWorkerIsOneFailedDesign) {
  const auto db = scratch() / "killed.sweep.db";
  remove_archive(db);
  const auto json = scratch() / "killed.json", log = scratch() / "killed.log";
  // 300 measured revolutions take about 90 s; 1 takes 0.3 s
  Background sweep(split_args("sweep " + config("tehran_lab_mill.toml") + " " + tiny +
                              "--grid run.measured_revolutions=300,1 --jobs 1 --csv " + (scratch() / "killed.csv").string() + " --archive " + db.string() +
                              " --json " + json.string()),
                   log);
  const std::vector<pid_t> workers = sweep.wait_for_children(1);
  ASSERT_EQ(workers.size(), 1u) << read(log);
  ::kill(workers[0], SIGKILL);
  EXPECT_EQ(sweep.wait(), 3) << read(log);
  const nlohmann::json all = nlohmann::json::parse(read(json));
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0]["status"], "failed");
  EXPECT_NE(all[0]["error"].get<std::string>().find("killed by signal 9"), std::string::npos) << all[0];
  EXPECT_EQ(all[1]["status"], "ok");
  EXPECT_EQ(all[1]["design"]["run.measured_revolutions"], 1);
}

// kill -9 of a sweep running two long designs: its two workers are gone within 2 s (the kernel sends the
// parent-death signal at once; the 2 s are the slack of a busy 2-core machine).
TEST(Sweep, WorkersDieWithAKilledSweep) {
  const auto db = scratch() / "orphans.sweep.db";
  remove_archive(db);
  Background sweep(split_args("sweep " + config("tehran_lab_mill.toml") + " " + tiny +
                              "--grid run.measured_revolutions=300,301 --jobs 2 --csv " + (scratch() / "orphans.csv").string() + " --archive " + db.string()),
                   scratch() / "orphans.log");
  const std::vector<pid_t> workers = sweep.wait_for_children(2);
  ASSERT_EQ(workers.size(), 2u) << read(scratch() / "orphans.log");
  ::kill(sweep.pid, SIGKILL);
  sweep.wait();
  const auto grace = std::chrono::steady_clock::now() + 2s;
  auto any_alive = [&] {
    while (::waitpid(-1, nullptr, WNOHANG) > 0) {
    }
    return std::any_of(workers.begin(), workers.end(), alive);
  };
  while (any_alive() && std::chrono::steady_clock::now() < grace) std::this_thread::sleep_for(20ms);
  for (pid_t w : workers) {
    EXPECT_FALSE(alive(w)) << "worker " << w << " outlived the killed sweep";
    ::kill(w, SIGKILL);
  }
}

// The table's heading claims ± only when some design has a standard error: one measured revolution gives none,
// and the heading says so (it said "± one standard error over revolutions" above bare figures). Two revolutions
// keep the claim. No line of the table ends in blanks (each ended in its last column's padding).
TEST(Sweep, TheTableHeadingClaimsStandardErrorsOnlyWhenThereAreSome) {
  const auto json = scratch() / "heading.json";
  const auto table = [&](const std::string& revolutions) {
    const cli_testing::Result r = cli_testing::run(count_sweep("heading", json) + "0,4 --set run.measured_revolutions=" + revolutions);
    EXPECT_EQ(r.status, 0) << r.output;
    return r.output.substr(std::min(r.output.find("\nliftopt sweep "), r.output.size()));
  };
  const std::string one = table("1"), two = table("2");
  EXPECT_NE(one.find("tehran_lab_mill.toml (no standard errors: they need 2 or more whole measured revolutions)\ndesign "), std::string::npos) << one;
  EXPECT_EQ(one.find("±"), std::string::npos) << one;
  EXPECT_NE(two.find("tehran_lab_mill.toml (± one standard error over revolutions)\ndesign "), std::string::npos) << two;
  for (const std::string* t : {&one, &two}) EXPECT_EQ(t->find(" \n"), std::string::npos) << *t;
}
