// A user's own simulation behind [search.evaluator]: the command evaluator's failure modes as the archive
// records them, the config's checks, the archive identity on resume, and the problem that is not a mill.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "optimizer/archive.hpp"
#include "run_liftopt.hpp"

namespace {

namespace fs = std::filesystem;
using cli_testing::Result;
Result run_cli(const std::string& args) { return cli_testing::run(args); }

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("liftopt_external_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

fs::path write(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

/// The work folder of run `n` under `root` (NNNN-SEED).
fs::path run_folder(const fs::path& root, int n) {
  char prefix[16];
  std::snprintf(prefix, sizeof prefix, "%04d-", n);
  for (const auto& e : fs::directory_iterator(root))
    if (e.path().filename().string().rfind(prefix, 0) == 0) return e.path();
  return {};
}

/// A problem that is not a mill: one variable, objectives f1 and f2, the given command.
std::string generic_config(const std::string& command, const std::string& more_evaluator_keys = "") {
  return "[search]\nobjectives = [\"f1:min\", \"f2:min\"]\nbudget = 8\nbatch = 1\ninitial_designs = 8\n"
         "x1 = { min = 0.0, max = 1.0 }\n\n[search.evaluator]\ncommand = " + nlohmann::json(command).dump() + "\n" +
         more_evaluator_keys;
}

/// A shell driver: reads the run's id from the request and answers as the test asks.
const char* const failing_driver = R"(#!/bin/sh
id=$(sed -n 's/^ *"id": \([0-9]*\),*$/\1/p' "$LIFTOPT_REQUEST")
case "$id" in
  1) (sleep 2; touch "$LIFTOPT_WORK_DIR/survived") & wait ;;
  2) echo "boom on stderr" >&2; exit 3 ;;
  3) exit 0 ;;
  4) echo "this is not json" > "$LIFTOPT_RESULT" ;;
  5) echo '{"objectives": {"f1": 1.5}}' > "$LIFTOPT_RESULT" ;;
  6) echo '{"error": "the solver diverged at t = 1.2 s"}' > "$LIFTOPT_RESULT" ;;
  *) echo "{\"objectives\": {\"f1\": $id, \"f2\": {\"mean\": 1, \"stderr\": 0.5}}}" > "$LIFTOPT_RESULT" ;;
esac
)";

}  // namespace

TEST(ExternalEvaluator, EachFailureIsItsOwnReasonInTheArchiveAndTheSearchGoesOn) {
  const fs::path dir = scratch("failures");
  const fs::path driver = write(dir / "driver.sh", failing_driver);
  const fs::path cfg = write(dir / "problem.toml", generic_config("/bin/sh {config_dir}/driver.sh", "timeout_s = 0.5\n"));
  const fs::path db = dir / "problem.search.db";
  const auto t0 = std::chrono::steady_clock::now();
  const Result r = run_cli("optimize " + cfg.string() + " --archive " + db.string() + " --csv '' --plot ''");
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_LT(wall_s, 30) << "the time-out did not stop the first run";
  const auto a = liftopt::optimizer::read_archive(db.string());
  ASSERT_EQ(a.evaluations.size(), 8u) << r.output;
  const std::vector<std::string> tags = {"[timeout]", "[exit_status]", "[no_result]", "[malformed_result]",
                                         "[missing_objective]", "[simulation_error]"};
  for (std::size_t i = 0; i < tags.size(); ++i) {
    EXPECT_EQ(a.evaluations[i].status, liftopt::optimizer::Status::failed) << i;
    EXPECT_EQ(a.evaluations[i].error.rfind(tags[i], 0), 0u) << tags[i] << " vs " << a.evaluations[i].error;
  }
  EXPECT_NE(a.evaluations[1].error.find("exited with status 3"), std::string::npos) << a.evaluations[1].error;
  EXPECT_NE(a.evaluations[1].error.find("boom on stderr"), std::string::npos) << a.evaluations[1].error;
  EXPECT_NE(a.evaluations[3].error.find("not valid JSON"), std::string::npos) << a.evaluations[3].error;
  EXPECT_NE(a.evaluations[4].error.find("f2 missing"), std::string::npos) << a.evaluations[4].error;
  EXPECT_NE(a.evaluations[5].error.find("the solver diverged at t = 1.2 s"), std::string::npos) << a.evaluations[5].error;
  // the two runs that answered are ok, their stderr given as the result says
  for (std::size_t i = 6; i < 8; ++i) {
    EXPECT_EQ(a.evaluations[i].status, liftopt::optimizer::Status::ok) << a.evaluations[i].error;
    ASSERT_EQ(a.evaluations[i].stderrs.size(), 2u);
    EXPECT_TRUE(std::isnan(a.evaluations[i].stderrs[0]));  // a plain number: unknown
    EXPECT_EQ(a.evaluations[i].stderrs[1], 0.5);
  }
  // the time-out killed the command's whole process group: its background job never finished
  const fs::path first = run_folder(dir / "problem.search.runs", 1);
  ASSERT_FALSE(first.empty());
  // its job would have touched the file 2 s after the search started
  if (wall_s < 2.5) std::this_thread::sleep_for(std::chrono::duration<double>(2.5 - wall_s));
  EXPECT_FALSE(fs::exists(first / "survived"));
  EXPECT_TRUE(fs::exists(run_folder(dir / "problem.search.runs", 2) / "stderr.txt"));
}

TEST(ExternalEvaluator, BadEvaluatorKeysAreRefusedWithFileAndLine) {
  const fs::path dir = scratch("bad_keys");
  const fs::path cfg = write(dir / "problem.toml",
                             "[search]\nobjectives = [\"f1:min\"]\nx1 = { min = 0.0, max = 1.0 }\n\n[search.evaluator]\n"
                             "comand = \"/bin/true\"\ntimeout_s = -5\nstderr_lines = 1.5\n");
  const Result r = run_cli("optimize " + cfg.string() + " --archive " + (dir / "a.db").string() + " --csv '' --plot ''");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(cfg.string() + ":6:1: search.evaluator.comand: unknown key (known: command, timeout_s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(": search.evaluator.command: missing required key"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(cfg.string() + ":7:13: search.evaluator.timeout_s: must be a number of seconds > 0 (got -5"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(cfg.string() + ":8:16: search.evaluator.stderr_lines: must be an integer"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "a.db"));
}

TEST(ExternalEvaluator, AScriptNextToTheConfigNamedWithoutItsFolderIsRefused) {
  const fs::path dir = scratch("relative");
  write(dir / "model.py", "print(1)\n");
  const fs::path cfg = write(dir / "problem.toml", generic_config("/usr/bin/python3 model.py"));
  const Result r = run_cli("optimize " + cfg.string() + " --archive " + (dir / "a.db").string() + " --csv '' --plot ''");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("search.evaluator.command: 'model.py' is a file next to the config, but the command runs in each "
                          "design's work folder"), std::string::npos) << r.output;
}

// A placeholder is replaced by a path already quoted for the shell: inside quotes it would carry the quotes into
// the path ("'/.../request.json'") and every run would fail, so it is refused before anything runs.
TEST(ExternalEvaluator, APlaceholderInsideQuotesIsRefused) {
  const fs::path dir = scratch("quoted");
  for (const std::string command : {"/bin/ls \"{request}\"", "/bin/sh -c 'cat {result}'"}) {
    const fs::path cfg = write(dir / "problem.toml", generic_config(command));
    const Result r = run_cli("optimize " + cfg.string() + " --archive " + (dir / "a.db").string() + " --csv '' --plot ''");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("search.evaluator.command: {re"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("is inside quotes"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "a.db"));
  }
  // bare, it is accepted (and outside quotes a quote elsewhere in the command is no matter)
  const fs::path ok = write(dir / "ok.toml", generic_config("/bin/echo 'x' {request} > /dev/null"));
  const Result r = run_cli("optimize " + ok.string() + " --budget 1 --initial 1 --archive " + (dir / "ok.db").string() + " --csv '' --plot ''");
  EXPECT_EQ(r.output.find("is inside quotes"), std::string::npos) << r.output;
}

TEST(ExternalEvaluator, AResumeWithAnotherCommandOrAChangedScriptIsRefused) {
  const fs::path dir = scratch("resume");
  const std::string answer = "echo '{\"objectives\": {\"f1\": 1, \"f2\": 2}}' > \"$LIFTOPT_RESULT\"\n";
  write(dir / "model.sh", answer);
  const fs::path cfg = write(dir / "problem.toml", generic_config("/bin/sh {config_dir}/model.sh"));
  const std::string db = (dir / "p.db").string();
  const std::string common = "optimize " + cfg.string() + " --archive " + db + " --csv '' --plot '' ";
  ASSERT_EQ(run_cli(common + "--budget 2").status, 0);
  // the same command and script: resumed
  const Result same = run_cli(common + "--budget 3 --resume");
  EXPECT_EQ(same.status, 0) << same.output;
  // another command (from the command line)
  const Result other = run_cli(common + "--budget 4 --resume --evaluator-command '/bin/sh {config_dir}/model.sh --fast'");
  EXPECT_EQ(other.status, 2) << other.output;
  EXPECT_NE(other.output.find("evaluator.command"), std::string::npos) << other.output;
  // the same command, the script changed
  write(dir / "model.sh", "# faster\n" + answer);
  const Result changed = run_cli(common + "--budget 4 --resume");
  EXPECT_EQ(changed.status, 2) << changed.output;
  EXPECT_NE(changed.output.find("evaluator.file." + (dir / "model.sh").string()), std::string::npos) << changed.output;
  EXPECT_EQ(liftopt::optimizer::read_archive(db).evaluations.size(), 3u);
}

TEST(ExternalEvaluator, AGenericProblemHasTypedVariablesUnitsAndItsOwnRequest) {
  const fs::path dir = scratch("generic");
  write(dir / "model.py",
        "import json, os\nr = json.load(open(os.environ['LIFTOPT_REQUEST']))\nd = r['design']\n"
        "assert isinstance(d['n'], int) and d['mode'] in ('fast', 'fine') and d['level'] in (1, 2.5)\n"
        "f = d['x'] + d['n'] + (0.5 if d['mode'] == 'fine' else 0)\n"
        "json.dump({'objectives': {'cost': f, 'quality': {'mean': -f, 'stderr': 0.1}}}, open(os.environ['LIFTOPT_RESULT'], 'w'))\n");
  const fs::path cfg = write(dir / "problem.toml",
                             "[search]\nobjectives = [\"cost:min\", \"quality:max\"]\nunits = { cost = \"EUR\" }\nbudget = 5\n"
                             "initial_designs = 4\nx = { min = 0.0, max = 1.0 }\nn = { min = 1, max = 4 }\nmode = [\"fast\", \"fine\"]\n"
                             "level = [1, 2.5]\n\n[search.evaluator]\ncommand = \"/usr/bin/python3 {config_dir}/model.py\"\n"
                             "work_dir = \"my_runs\"\nversion = \"model v2\"\n");
  const Result r = run_cli("optimize " + cfg.string() + " --archive " + (dir / "p.db").string() + " --csv '' --plot '' --json " +
                           (dir / "front.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("5 ok, 0 failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cost [EUR]"), std::string::npos) << r.output;
  const nlohmann::json req = read_json(run_folder(dir / "my_runs", 1) / "request.json");
  EXPECT_EQ(req["id"], 1);
  EXPECT_EQ(req["objectives"], nlohmann::json({"cost:min", "quality:max"}));
  EXPECT_TRUE(req["design"]["n"].is_number_integer());
  EXPECT_TRUE(req["design"]["mode"].is_string());
  EXPECT_TRUE(req["design"]["level"].is_number());
  EXPECT_EQ(req["work_dir"], run_folder(dir / "my_runs", 1).string());
  EXPECT_FALSE(req.contains("resolved_config"));
  const auto a = liftopt::optimizer::read_archive((dir / "p.db").string());
  EXPECT_EQ(a.identity.at("evaluator.kind"), "\"external\"");
  EXPECT_EQ(a.identity.at("evaluator.version"), "\"model v2\"");
  EXPECT_EQ(a.identity.count("evaluator.file." + (dir / "model.py").string()), 1u);
  // a quality of -f maximised is stored minimised: +f
  EXPECT_NEAR(a.evaluations[0].means[1], a.evaluations[0].means[0], 1e-12);
}

TEST(ExternalEvaluator, AGenericProblemRefusesMillTablesAndBadVariables) {
  const fs::path dir = scratch("generic_bad");
  const fs::path cfg = write(dir / "problem.toml",
                             "[search]\nobjectives = [\"f1:min\", \"bad name:min\"]\nx1 = { min = 1.0, max = 0.0 }\n2x = [1]\n\n"
                             "[search.evaluator]\ncommand = \"/bin/true\"\n\n[run]\nseed = 3\n");
  const Result r = run_cli("optimize " + cfg.string() + " --archive " + (dir / "a.db").string() + " --csv '' --plot ''");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(cfg.string() + ":9:2: run: unknown table"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("search.objectives: bad objective (got \"bad name:min\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(cfg.string() + ":3:6: search.x1: min must be below max"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(cfg.string() + ":4:1: search.2x: a variable's name is letters"), std::string::npos) << r.output;
}

TEST(ExternalEvaluator, AMillSearchAsksTheCommandWithSetAndResolvedConfig) {
  const fs::path dir = scratch("mill");
  write(dir / "mill_model.py",
        "import json, os\nr = json.load(open(os.environ['LIFTOPT_REQUEST']))\n"
        "assert r['resolved_config']['mill']['diameter_m'] > 0 and any(s.startswith('lifters.count=') for s in r['set'])\n"
        "n = r['design']['lifters.count']\n"
        "json.dump({'objectives': {'net_power': 10.0 + n, 'kinetic_energy': {'mean': 0.5 * n, 'stderr': 0.01}}}, "
        "open(os.environ['LIFTOPT_RESULT'], 'w'))\n");
  const std::string cfg = std::string(LIFTOPT_SOURCE_DIR) + "/configs/tehran_lab_mill.toml";
  const std::string db = (dir / "mill.search.db").string();
  const auto t0 = std::chrono::steady_clock::now();
  const Result r = run_cli("optimize " + cfg + " --set 'search.objectives=[\"net_power:min\", \"kinetic_energy:max\"]' --budget 3 --initial 3 "
                           "--evaluator-command '/usr/bin/python3 " + (dir / "mill_model.py").string() + "' --archive " + db +
                           " --csv '' --plot ''");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30) << "no DEM time is spent";
  EXPECT_NE(r.output.find("3 ok, 0 failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("net_power [W]"), std::string::npos) << r.output;
  const nlohmann::json req = read_json(run_folder(dir / "mill.search.runs", 1) / "request.json");
  EXPECT_TRUE(req["set"].is_array());
  EXPECT_TRUE(req["resolved_config"].is_object());
  EXPECT_EQ(req["config"], fs::absolute(cfg).lexically_normal().string());
  const auto a = liftopt::optimizer::read_archive(db);
  EXPECT_EQ(a.identity.at("evaluator.kind"), "\"external\"");
  EXPECT_EQ(a.identity.count("config.mill.diameter_m"), 1u);  // the mill still decides what is asked
}

TEST(ExternalEvaluator, Zdt1ExampleMatchesTheBuiltInProblemWithinTwoPercent) {
  const fs::path dir = scratch("zdt1");
  const std::string example = std::string(LIFTOPT_SOURCE_DIR) + "/examples/zdt1_evaluator.toml";
  const Result builtin = run_cli("optimize --problem zdt1 --budget 40 --seed 1 --json " + (dir / "builtin.json").string());
  ASSERT_EQ(builtin.status, 0) << builtin.output;
  const Result external = run_cli("optimize " + example + " --budget 40 --seed 1 --archive " + (dir / "zdt1.search.db").string() +
                                  " --csv '' --plot '' --json " + (dir / "external.json").string());
  ASSERT_EQ(external.status, 0) << external.output;
  EXPECT_NE(external.output.find("40 ok, 0 failed"), std::string::npos) << external.output;
  const double true_hv = 0.1 + 2.0 / 3.0 + 0.11;  // ZDT1's front against (1.1, 1.1), as test_problems.cpp has it
  const double builtin_ratio = read_json(dir / "builtin.json")["hypervolume_ratio"].get<double>();
  const double external_ratio = read_json(dir / "external.json")["hypervolume"].get<double>() / true_hv;
  EXPECT_GT(builtin_ratio, 0.9);
  EXPECT_NEAR(external_ratio, builtin_ratio, 0.02 * builtin_ratio) << external.output;
}

// A search stopped with SIGTERM (scancel, timeout) while a command runs: the command's own children (here a
// sleep started by the shell) go with it, not only the shell.
TEST(ExternalEvaluator, AKilledSearchLeavesNoSimulationBehind) {
  const fs::path dir = scratch("killed");
  // a sleep of a length no other process uses, so that pgrep finds only this one
  const std::string seconds = std::to_string(300 + ::getpid() % 600) + ".25";
  const fs::path cfg = write(dir / "problem.toml", generic_config("touch {work_dir}/started; /bin/sleep " + seconds + "; echo done"));
  const std::string log = (dir / "search.log").string();
  const std::string start = "sh -c '" + std::string(LIFTOPT_BINARY) + " optimize " + cfg.string() + " --archive " +
                            (dir / "k.db").string() + " --csv \"\" --plot \"\" > " + log + " 2>&1 & echo $! > " +
                            (dir / "pid").string() + "'";
  ASSERT_EQ(std::system(start.c_str()), 0);
  bool started = false;
  for (int i = 0; i < 200 && !started; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (const auto& e : fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied))
      started = started || e.path().filename() == "started";
  }
  ASSERT_TRUE(started) << "the command never ran";
  std::ifstream pid_in(dir / "pid");
  long pid = 0;
  pid_in >> pid;
  ASSERT_GT(pid, 0);
  // "[s]leep": the pattern must not match the command line of the shell that runs pgrep
  const std::string find = "pgrep -f '[s]leep " + seconds + "' > /dev/null";
  ASSERT_EQ(std::system(find.c_str()), 0) << "the sleep is not running";
  ASSERT_EQ(::kill(static_cast<pid_t>(pid), SIGTERM), 0);
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    gone = std::system(find.c_str()) != 0;
  }
  EXPECT_TRUE(gone) << "the command's sleep outlived the search";
  if (!gone) (void)std::system(("pkill -f '[s]leep " + seconds + "'").c_str());
}
