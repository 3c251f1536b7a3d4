// liftopt ask / tell on a mill config as a user's driver script meets them: design request lines with their id,
// a hand-written result told once, the archive remembering its config, and a changed config refused.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cmath>
#include <ctime>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "optimizer/archive.hpp"
#include "run_liftopt.hpp"

namespace {

using cli_testing::Result;
Result run_cli(const std::string& args) { return cli_testing::run(args); }

std::string config(const std::string& name) { return std::string(LIFTOPT_SOURCE_DIR) + "/configs/" + name; }

std::filesystem::path scratch() { return cli_testing::scratch_folder("asktell_cli"); }
std::string fresh(const std::string& name) { return cli_testing::fresh_archive(scratch(), name); }

// The design request lines of an ask's output (stderr's summary line is mixed in by the runner).
std::vector<nlohmann::json> requests(const std::string& output) {
  std::vector<nlohmann::json> out;
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] == '{') out.push_back(nlohmann::json::parse(line));
  return out;
}

std::string write(const std::string& name, const std::string& text) {
  const auto p = scratch() / name;
  std::ofstream(p) << text;
  return p.string();
}

// the short run of the other CLI tests (nothing is simulated by ask or tell; the settings are the search's)
const std::string kTinyRun = " --set media.big.count=0 --set media.small.count=40 --set mill.length_m=0.04"
                             " --set run.measured_revolutions=1 --set run.spinup_revolutions=0.5 --set run.threads=1";

}  // namespace

TEST(AskTellCli, AskPrintsDesignRequestsAndTellStoresAHandWrittenResult) {
  const std::string db = fresh("lab.search.db");
  const Result first = run_cli("ask " + db + " --config " + config("tehran_lab_mill.toml") + kTinyRun + " --count 2");
  ASSERT_EQ(first.status, 0) << first.output;
  const auto lines = requests(first.output);
  ASSERT_EQ(lines.size(), 2u) << first.output;
  EXPECT_EQ(lines[0]["id"], 1);
  EXPECT_EQ(lines[1]["id"], 2);
  EXPECT_NE(lines[0]["seed"], lines[1]["seed"]);
  EXPECT_EQ(lines[0]["objectives"],
            nlohmann::json::array({"net_power:min", "kinetic_energy:max", "milling_rate:max", "cataracting_fraction:max"}));
  EXPECT_TRUE(lines[0]["design"].contains("lifters.count"));
  EXPECT_EQ(lines[0]["resolved_config"]["media"]["small"]["count"], 40);  // the --set texts are in it
  EXPECT_NE(first.output.find("2 designs handed out (0 of them expired and handed out again)"), std::string::npos) << first.output;

  const std::string good = write("good.json",
                                 R"({"objectives": {"net_power": {"mean": 812.4, "stderr": 3.1}, "kinetic_energy": 5.2,
                                      "milling_rate": 0.8, "cataracting_fraction": {"mean": 0.3, "stderr": null}},
                                     "extra": {"solver": "my-dem 2.1"}})");
  const Result told = run_cli("tell " + db + " --id 1 --result " + good);
  ASSERT_EQ(told.status, 0) << told.output;
  EXPECT_NE(told.output.find("reservation 1 stored as evaluation 1 (ok: net_power 812.4 ± 3.1 W"), std::string::npos) << told.output;
  EXPECT_NE(told.output.find("1 evaluation told, 1 reserved"), std::string::npos) << told.output;
  const Result again = run_cli("tell " + db + " --id 1 --result " + good);
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_NE(again.output.find("tell --id 1: this reservation was told already (its result is evaluation 1)"), std::string::npos) << again.output;
  const Result unknown = run_cli("tell " + db + " --id 7 --result " + good);
  EXPECT_EQ(unknown.status, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("tell --id 7: no such reservation (ask has handed out ids 1 to 2)"), std::string::npos) << unknown.output;

  const std::string bad = write("bad.json", R"({"objectives": {"net_power": "812", "kinetic_energy": 5.2, "milling_rate": 0.8, "cataracting_fraction": 0.3}})");
  const Result malformed = run_cli("tell " + db + " --id 2 --result " + bad);
  EXPECT_EQ(malformed.status, 2) << malformed.output;
  EXPECT_NE(malformed.output.find(bad + ": objectives.net_power: is a string"), std::string::npos) << malformed.output;
  const std::string failed = write("failed.json", R"({"error": "the solver diverged at t = 1.2 s"})");
  const Result told_failed = run_cli("tell " + db + " --id 2 --result " + failed);
  ASSERT_EQ(told_failed.status, 0) << told_failed.output;
  EXPECT_NE(told_failed.output.find("(failed: the solver diverged at t = 1.2 s)"), std::string::npos) << told_failed.output;

  // the archive remembers the config and its --set texts: later asks need only the archive
  const Result later = run_cli("ask " + db);
  ASSERT_EQ(later.status, 0) << later.output;
  const auto more = requests(later.output);
  ASSERT_EQ(more.size(), 1u) << later.output;
  EXPECT_EQ(more[0]["id"], 3);
  EXPECT_EQ(more[0]["resolved_config"]["media"]["small"]["count"], 40);
  const Result list = run_cli("ask " + db + " --list");
  ASSERT_EQ(list.status, 0) << list.output;
  EXPECT_NE(list.output.find("1 reservation waits for its result, 2 told; a reservation expires 24 h after it was handed out"),
            std::string::npos) << list.output;
  EXPECT_NE(list.output.find("live, expires"), std::string::npos) << list.output;

  const auto a = liftopt::optimizer::read_archive(db);
  ASSERT_EQ(a.evaluations.size(), 2u);
  EXPECT_EQ(a.evaluations[0].means[0], 812.4);
  EXPECT_EQ(a.evaluations[0].means[1], -5.2);  // maximised: stored negated, as the search sees it
  EXPECT_TRUE(std::isnan(a.evaluations[0].stderrs[1]));
  EXPECT_EQ(a.evaluations[0].seed, lines[0]["seed"].get<std::uint64_t>());
  EXPECT_EQ(a.evaluations[0].extra_json, R"({"solver":"my-dem 2.1"})");
  EXPECT_EQ(a.evaluations[1].status, liftopt::optimizer::Status::failed);
}

TEST(AskTellCli, AskOnAnArchiveWhoseConfigChangedIsRefusedListingTheDifference) {
  const std::string db = fresh("changed.search.db");
  const auto copy = scratch() / "changed_mill.toml";
  std::filesystem::copy_file(config("tehran_lab_mill.toml"), copy, std::filesystem::copy_options::overwrite_existing);
  ASSERT_EQ(run_cli("ask " + db + " --config " + copy.string() + kTinyRun).status, 0);
  {  // the user edits the config between two asks
    std::ifstream in(copy);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find("speed_rpm = 71");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 14, "speed_rpm = 65");
    std::ofstream(copy) << text;
  }
  const Result r = run_cli("ask " + db);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("ask refused: these settings differ from the ones its evaluations were made with (use the archive's settings, "
                          "or start a new search in another archive)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("config.mill.speed_rpm: archive 71"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("this run 65"), std::string::npos) << r.output;
  // a --set that differs too, listed with it
  const Result both = run_cli("ask " + db + " --config " + copy.string() + kTinyRun + " --set media.small.count=30");
  EXPECT_EQ(both.status, 2) << both.output;
  EXPECT_NE(both.output.find("config.mill.speed_rpm: archive 71"), std::string::npos) << both.output;
  EXPECT_NE(both.output.find("config.media.small.count: archive 40, this run 30"), std::string::npos) << both.output;
  EXPECT_EQ(liftopt::optimizer::read_archive(db).reservations.size(), 1u);  // nothing reserved by the refused asks
  // a new archive without --config is refused naming what is needed
  const Result none = run_cli("ask " + fresh("none.search.db"));
  EXPECT_EQ(none.status, 2) << none.output;
  EXPECT_NE(none.output.find("no such file; the first ask of a search needs --config CONFIG"), std::string::npos) << none.output;
}

// optimize --resume on an archive driven by ask/tell: the told evaluation is kept, the live reservation counts in
// the budget and is not run, and the archive takes its tell afterwards. One tiny DEM run.
TEST(AskTellCli, OptimizeResumeKeepsToldAndLiveReservations) {
  const std::string db = fresh("mixed.search.db");
  const std::string base = config("tehran_lab_mill.toml") + kTinyRun + " --set search.budget=3";
  const Result asked = run_cli("ask " + db + " --config " + base + " --count 2");
  ASSERT_EQ(asked.status, 0) << asked.output;
  ASSERT_EQ(requests(asked.output).size(), 2u);
  const std::string good = write("mixed.json", R"({"objectives": {"net_power": 1.5, "kinetic_energy": 0.02, "milling_rate": 0.1, "cataracting_fraction": 0.0}})");
  ASSERT_EQ(run_cli("tell " + db + " --id 1 --result " + good).status, 0);
  const Result opt = run_cli("optimize " + base + " --archive " + db + " --resume --plot '' --csv ''");
  ASSERT_EQ(opt.status, 0) << opt.output;
  EXPECT_NE(opt.output.find("1 design handed out by liftopt ask waits for its result: 0 expired (run first, each with its seed), 1 live"),
            std::string::npos) << opt.output;
  EXPECT_NE(opt.output.find("[2/3]"), std::string::npos) << opt.output;  // one DEM run: the told one and the live one count
  EXPECT_EQ(opt.output.find("[3/3]"), std::string::npos) << opt.output;
  auto a = liftopt::optimizer::read_archive(db);
  ASSERT_EQ(a.evaluations.size(), 2u);
  EXPECT_NE(a.evaluations[1].design, a.reservations[1].design);
  const Result late = run_cli("tell " + db + " --id 2 --result " + good);
  ASSERT_EQ(late.status, 0) << late.output;
  EXPECT_NE(late.output.find("3 evaluations told, 0 reserved"), std::string::npos) << late.output;
  const Result done = run_cli("ask " + db);
  EXPECT_EQ(done.status, 0) << done.output;
  EXPECT_TRUE(requests(done.output).empty());
  EXPECT_NE(done.output.find("nothing to hand out: 3 evaluations told and 0 reserved of a budget of"), std::string::npos) << done.output;
}

// While another process holds the archive (here: the test, by the lock file's flock), ask waits --wait seconds
// and then gives up with exit 2 naming the wait; released, the same ask succeeds.
TEST(AskTellCli, AskWaitsForABusyArchiveAndGivesUpAfterWait) {
  const std::string db = fresh("busy.search.db");
  const std::string cmd = "ask " + db + " --config " + config("tehran_lab_mill.toml") + kTinyRun;
  ASSERT_EQ(run_cli(cmd).status, 0);
  const int fd = ::open((db + ".lock").c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const Result busy = run_cli(cmd + " --wait 0.5");
  EXPECT_EQ(busy.status, 2) << busy.output;
  EXPECT_NE(busy.output.find("is in use by another liftopt for longer than 1 s"), std::string::npos) << busy.output;
  const Result busy_tell = run_cli("tell " + db + " --id 1 --wait 0 --result " + write("busy.json", R"({"error": "x"})"));
  EXPECT_EQ(busy_tell.status, 2) << busy_tell.output;
  EXPECT_NE(busy_tell.output.find("is in use by another liftopt ("), std::string::npos) << busy_tell.output;
  ::close(fd);
  const Result free = run_cli(cmd + " --wait 0.5");
  ASSERT_EQ(free.status, 0) << free.output;
  EXPECT_EQ(requests(free.output).size(), 1u);
}

// Many tasks of a job array asking at once, the first of them creating the archive: every one gets its design
// (none is told "damaged" or "not a liftopt archive" while another is creating or writing it), and no two the same.
TEST(AskTellCli, ManyAsksAtOnceOnANewArchiveAllGetTheirOwnDesign) {
  const std::string db = fresh("crowd.db");
  const auto dir = scratch() / "crowd";
  std::filesystem::create_directories(dir);
  std::string script;
  for (int i = 0; i < 20; ++i)
    script += "(" + std::string(LIFTOPT_BINARY) + " ask " + db + " --config " + config("tehran_lab_mill.toml") +
              " --set search.budget=40 --set search.initial_designs=30 --wait 60 > " + (dir / std::to_string(i)).string() +
              ".out 2>&1; echo $? > " + (dir / std::to_string(i)).string() + ".rc) & ";
  ASSERT_EQ(std::system(("sh -c '" + script + "wait'").c_str()), 0);
  std::set<std::int64_t> ids;
  for (int i = 0; i < 20; ++i) {
    std::ifstream rc(dir / (std::to_string(i) + ".rc")), out(dir / (std::to_string(i) + ".out"));
    int status = -1;
    rc >> status;
    const std::string text((std::istreambuf_iterator<char>(out)), std::istreambuf_iterator<char>());
    EXPECT_EQ(status, 0) << text;
    for (const auto& r : requests(text)) ids.insert(r["id"].get<std::int64_t>());
  }
  EXPECT_EQ(ids.size(), 20u);
}

namespace {

// A problem that is not a mill (one variable x1 on [0, 1], objectives f1 = x1 and f2 = 1 - x1, a shell model), so
// that a resume runs in milliseconds; its config path.
std::string generic_problem(const std::string& name) {
  const auto dir = scratch() / name;
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "model.sh") << "x=$(sed -n 's/^ *\"x1\": \\([-0-9.e]*\\),*$/\\1/p' \"$LIFTOPT_REQUEST\")\n"
                                     "awk -v x=\"$x\" 'BEGIN { printf \"{\\\"objectives\\\": {\\\"f1\\\": %.17g, \\\"f2\\\": %.17g}}\", x, 1 - x }' > \"$LIFTOPT_RESULT\"\n";
  std::ofstream(dir / "problem.toml") << "[search]\nobjectives = [\"f1:min\", \"f2:min\"]\nbudget = 2\nbatch = 1\ninitial_designs = 2\n"
                                         "x1 = { min = 0.0, max = 1.0 }\n\n[search.evaluator]\ncommand = \"/bin/sh {config_dir}/model.sh\"\n";
  return (dir / "problem.toml").string();
}

// Stores reservations of `values` (x1 each) in the archive at `db` as an outside driver (or an older liftopt)
// would, handed out at `reserved_at_s`, from submission `first` on; returns their ids.
std::vector<std::int64_t> reserve(const std::string& db, const std::vector<std::vector<double>>& values, double reserved_at_s,
                                  std::int64_t first) {
  namespace opt = liftopt::optimizer;
  opt::Archive archive(db, opt::read_archive(db).definition, true);
  std::vector<std::int64_t> ids;
  for (const auto& v : values) {
    opt::Reservation r;
    r.design.values = v;
    r.design_json = nlohmann::json{{"x1", v[0]}}.dump();
    r.submission = first++;
    r.seed = 1000 + static_cast<std::uint64_t>(r.submission);
    r.reserved_at_s = reserved_at_s;
    archive.reserve(r);
    ids.push_back(r.id);
  }
  return ids;
}

}  // namespace

// optimize --resume's count of the designs handed out by ask counts what runs or waits: of four open
// reservations, one is the same design as an evaluation (ended as told by it), two are twins (run once), one is
// live. The line said "4 designs ... 3 expired (run first ...)" while one design ran.
TEST(AskTellCli, ResumeCountsOnlyTheReservationsThatRunOrWait) {
  const std::string cfg = generic_problem("resume_count");
  const std::string db = fresh("resume_count.search.db");
  const std::string common = "optimize " + cfg + " --archive " + db + " --csv '' --plot '' ";
  ASSERT_EQ(run_cli(common).status, 0);
  const double evaluated = liftopt::optimizer::read_archive(db).evaluations.at(0).design.values.at(0);
  const double now = static_cast<double>(std::time(nullptr));
  const auto expired = reserve(db, {{evaluated}, {0.3}, {0.3 + 1e-7}}, now - 48 * 3600.0, 2);
  reserve(db, {{0.7}}, now, 5);
  const Result r = run_cli(common + "--resume --budget 4");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("reservation " + std::to_string(expired[0]) + " "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2 designs handed out by liftopt ask wait for their result: 1 expired (run first, each with its seed; "
                          "1 more the same design as it, ended with its result), 1 live"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("4 designs handed out"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[3/4]"), std::string::npos) << r.output;  // the twins' one run; the live one counts
  EXPECT_EQ(r.output.find("[4/4]"), std::string::npos) << r.output;
  EXPECT_EQ(liftopt::optimizer::read_archive(db).evaluations.size(), 3u);
}

// tell for a reservation whose design is not one of the search (a lifter height of 0.02 m on [0.004, 0.012] m,
// written by an outside driver) exits 2 as tell's other refusals do, naming the id, the design and the reason,
// stores none of the result and ends the reservation as invalid; its place in the budget is free again.
TEST(AskTellCli, TellOfAReservationOutsideItsDomainExitsTwoAndStoresNoResult) {
  namespace opt = liftopt::optimizer;
  const std::string db = fresh("tell_invalid.search.db");
  ASSERT_EQ(run_cli("ask " + db + " --config " + config("tehran_lab_mill.toml") + kTinyRun + " --set search.budget=2").status, 0);
  opt::Reservation r;
  {
    opt::Archive archive(db, opt::read_archive(db).definition, true);
    r.design.values = {4, 0, 5, 0.02};  // 4 rectangular lifters (no face angle), 0.02 m high
    r.design_json = R"({"lifters.count": 4, "lifters.profile": "rectangular", "lifters.face_angle_deg": 5, "lifters.height_m": 0.02})";
    r.submission = 1;
    r.seed = 1001;
    r.reserved_at_s = static_cast<double>(std::time(nullptr));
    archive.reserve(r);
  }
  const std::string good = write("tell_invalid.json", R"({"objectives": {"net_power": 812.4, "kinetic_energy": 5.2, "milling_rate": 0.8,
                                                           "cataracting_fraction": 0.3}})");
  const Result told = run_cli("tell " + db + " --id " + std::to_string(r.id) + " --result " + good);
  EXPECT_EQ(told.status, 2) << told.output;
  EXPECT_NE(told.output.find("liftopt: error: archive " + db + ": tell --id " + std::to_string(r.id) + ": reservation " + std::to_string(r.id) + " " +
                             r.design_json + " is not a design of this search (design variable 'lifters.height_m' is outside its domain (got 0.02; " +
                             "allowed 0.004 to 0.012)): ended as told by invalid row 1 and this result is not stored"),
            std::string::npos)
      << told.output;
  // the task retried: told why again, from the invalid row
  const Result again = run_cli("tell " + db + " --id " + std::to_string(r.id) + " --result " + good);
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_NE(again.output.find("tell --id " + std::to_string(r.id) + ": this reservation " + r.design_json +
                              " was ended as invalid, never run, and takes no result: it is not a design of this search (design variable "
                              "'lifters.height_m' is outside its domain (got 0.02; allowed 0.004 to 0.012); invalid row 1)"),
            std::string::npos)
      << again.output;
  const auto a = opt::read_archive(db);
  ASSERT_EQ(a.evaluations.size(), 1u);
  EXPECT_EQ(a.evaluations[0].status, opt::Status::invalid);
  ASSERT_EQ(a.reservations.size(), 2u);
  EXPECT_TRUE(a.reservations[1].told());
  const Result next = run_cli("ask " + db);
  ASSERT_EQ(next.status, 0) << next.output;
  EXPECT_EQ(requests(next.output).size(), 1u) << next.output;
}

// ask serves mill searches only: a problem of one's own (examples/zdt1_evaluator.toml: [search] and
// [search.evaluator], no [mill]) is refused by name, pointing at optimize, before any archive is made. It was read
// as a mill: missing [mill], [materials] and [[media]], and "unknown key" for each of its variables x1..x6.
TEST(AskTellCli, AskRefusesAProblemOfOnesOwnByName) {
  const std::string db = fresh("own_problem.search.db");
  const std::string own = std::string(LIFTOPT_SOURCE_DIR) + "/examples/zdt1_evaluator.toml";
  const Result r = run_cli("ask " + db + " --config " + own + " --count 2");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(own + ": ask hands out and stores designs of a mill search only, and this config has no [mill] table"),
            std::string::npos) << r.output;
  EXPECT_NE(r.output.find("searched by `liftopt optimize " + own + "`"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("unknown key"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(db));
}
