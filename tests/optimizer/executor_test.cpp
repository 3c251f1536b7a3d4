// The process-pool executor under a parent that is killed: its workers must not outlive it.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "optimizer/executor.hpp"

namespace opt = liftopt::optimizer;
using namespace std::chrono_literals;

namespace {

/// True while `pid` runs (a zombie, or no such process, is dead).
bool alive(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!f || !std::getline(f, line)) return false;
  const auto paren = line.rfind(')');
  if (paren == std::string::npos || paren + 2 >= line.size()) return false;
  const char state = line[paren + 2];
  return state != 'Z' && state != 'X';
}

/// Reaps every exited child of this process (the workers come to us as their subreaper).
void reap_all() {
  while (::waitpid(-1, nullptr, WNOHANG) > 0) {
  }
}

}  // namespace

// A search process runs two workers (each writes its PID to a file, then sleeps 60 s as a long DEM run would) and
// is killed with SIGKILL, which it cannot catch or clean up after. Both workers must be gone within 2 s: the
// kernel delivers the parent-death signal at once, so 2 s is only the slack of a busy 2-core machine.
TEST(ProcessPool, WorkersDieWithAKilledParent) {
  const auto dir = std::filesystem::temp_directory_path() / ("liftopt_orphans_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // As subreaper this test inherits the orphans, so it can tell a dead worker (a zombie it reaps) from a live one.
  ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0);

  const pid_t search = ::fork();
  ASSERT_GE(search, 0);
  if (search == 0) {
    opt::Evaluator sleeper = [dir](const opt::Design&, std::uint64_t seed) {
      const auto tmp = dir / ("worker_" + std::to_string(seed) + ".tmp");
      std::ofstream(tmp) << ::getpid() << "\n";
      std::filesystem::rename(tmp, dir / ("worker_" + std::to_string(seed) + ".pid"));
      std::this_thread::sleep_for(60s);
      return opt::Evaluation{{0.0}, {0.0}, ""};
    };
    auto pool = opt::make_process_pool(sleeper, 2);
    pool->submit({1, {{0.0}}, 1});
    pool->submit({2, {{0.0}}, 2});
    pool->wait();
    ::_exit(0);
  }

  std::vector<pid_t> workers;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (workers.size() < 2 && std::chrono::steady_clock::now() < deadline) {
    workers.clear();
    for (int k : {1, 2}) {
      std::ifstream in(dir / ("worker_" + std::to_string(k) + ".pid"));
      pid_t pid = 0;
      if (in >> pid) workers.push_back(pid);
    }
    if (workers.size() < 2) std::this_thread::sleep_for(20ms);
  }
  ::kill(search, SIGKILL);
  ::waitpid(search, nullptr, 0);
  ASSERT_EQ(workers.size(), 2u) << "the workers never started";

  const auto grace = std::chrono::steady_clock::now() + 2s;
  auto any_alive = [&] {
    reap_all();
    for (pid_t w : workers)
      if (alive(w)) return true;
    return false;
  };
  while (any_alive() && std::chrono::steady_clock::now() < grace) std::this_thread::sleep_for(20ms);
  for (pid_t w : workers) EXPECT_FALSE(alive(w)) << "worker " << w << " outlived its killed parent";

  for (pid_t w : workers) ::kill(w, SIGKILL);  // leave nothing running whatever the outcome
  std::this_thread::sleep_for(50ms);
  reap_all();
  ::prctl(PR_SET_CHILD_SUBREAPER, 0);
  std::filesystem::remove_all(dir);
}

// The pool still returns what its workers computed, and a worker that crashes is one failed evaluation.
TEST(ProcessPool, ACrashIsOneFailedEvaluation) {
  opt::Evaluator e = [](const opt::Design& d, std::uint64_t) {
    if (d.values[0] > 0.5) std::abort();
    return opt::Evaluation{{d.values[0] * 2}, {0.0}, "{\"x\":1}"};
  };
  auto pool = opt::make_process_pool(e, 2);
  pool->submit({1, {{0.25}}, 1});
  pool->submit({2, {{0.75}}, 2});
  std::vector<opt::JobResult> got = {pool->wait(), pool->wait()};
  std::sort(got.begin(), got.end(), [](auto& a, auto& b) { return a.ticket < b.ticket; });
  ASSERT_TRUE(got[0].ok) << got[0].error;
  EXPECT_EQ(got[0].evaluation.means, std::vector<double>{0.5});
  EXPECT_EQ(got[0].evaluation.extra_json, "{\"x\":1}");
  EXPECT_FALSE(got[1].ok);
  EXPECT_NE(got[1].error.find("killed by signal 6"), std::string::npos) << got[1].error;
}
