// A mutation fuzzer for the config reader, built by the normal build (g++, no libFuzzer needed).
//
// It starts from a corpus of real configs (configs/*.toml), mutates them (bit flips, bytes, spans, whole lines,
// a value replaced by an edge value such as inf, nan, 1e308, 2147483648 or an empty array, --set override
// lines), and runs each input through app::load_config and study::layout_problems in a forked child under a time
// and memory limit. Success and core::InputError are the two right answers; anything else is a finding: another
// exception type (std::bad_alloc included), a signal (a crash), or a child over the time limit (a hang). An input
// whose outcome (its error message, digits blanked) is new joins the corpus: a new message is a new code path.
//
// Every file in --known (tests/fuzz/findings/) is replayed first; a finding with the same signature as a known one
// is reported as known and does not fail the run. New findings are written to --out and make the exit status 1.
//
//   config_fuzz --corpus configs --known tests/fuzz/findings --out /tmp/findings --seconds 300 --seed 7
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "config_fuzz.hpp"

namespace fs = std::filesystem;
using liftopt::fuzz::Outcome;

namespace {

struct Options {
  std::vector<std::string> corpus_dirs;
  std::string known_dir, out_dir;
  double seconds = 20;
  long runs = -1;  ///< < 0: until --seconds
  std::uint64_t seed = 1;
  unsigned time_limit_s = 2;
  long memory_limit_mb = 2048;
};

struct Result {
  enum class Kind { accepted, input_error, finding } kind = Kind::accepted;
  std::string message;
};

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A message with its numbers and scratch file name blanked: two inputs that differ only in a value share it.
std::string signature(const Result& r) {
  std::string s = (r.kind == Result::Kind::finding ? "finding: " : r.kind == Result::Kind::input_error ? "input: " : "ok");
  std::string m = r.message;
  const auto toml = m.find(".toml");
  if (toml != std::string::npos) m = m.substr(toml + 5);
  bool digit = false;
  for (char c : m) {
    const bool d = std::isdigit(static_cast<unsigned char>(c)) != 0;
    if (d && !digit) s += '#';
    else if (!d) s += c;
    digit = d;
  }
  return s.substr(0, 200);
}

/// Runs one input in a forked child: limits on time and memory, so a hang or a runaway allocation is a finding
/// and not the end of the fuzzer.
Result run_one(const std::string& text, const Options& o, const std::string& scratch) {
  int fds[2];
  if (::pipe(fds) != 0) return {Result::Kind::finding, "pipe failed"};
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    const rlim_t bytes = static_cast<rlim_t>(o.memory_limit_mb) << 20;
    const rlimit mem{bytes, bytes};
    ::setrlimit(RLIMIT_AS, &mem);
    ::alarm(o.time_limit_s);
    const Outcome out = liftopt::fuzz::fuzz_config(text, scratch);
    const std::string msg = std::to_string(static_cast<int>(out.kind)) + " " + out.message;
    if (::write(fds[1], msg.data(), msg.size()) < 0) ::_exit(3);
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string got;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    got.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status)) {
    if (WTERMSIG(status) == SIGALRM) return {Result::Kind::finding, "hang: over the time limit of " + std::to_string(o.time_limit_s) + " s"};
    return {Result::Kind::finding, std::string("crash: signal ") + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")"};
  }
  if (got.size() < 2) return {Result::Kind::finding, "the child exited (status " + std::to_string(WEXITSTATUS(status)) + ") without a result"};
  Result r;
  r.kind = static_cast<Result::Kind>(got[0] - '0');
  r.message = got.substr(2);
  return r;
}

/// `input` cut down line by line while its outcome keeps the signature `sig` (so a reproducer shows the one or two
/// lines that matter), at most `budget` runs.
std::string minimise(std::string input, const std::string& sig, const Options& o, const std::string& scratch, int budget = 400) {
  std::vector<std::string> v;
  std::istringstream in(input);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  auto join = [](const std::vector<std::string>& lines) {
    std::string s;
    for (const auto& l : lines) s += l + "\n";
    return s;
  };
  for (bool changed = true; changed && budget > 0;) {
    changed = false;
    for (std::size_t i = 0; i < v.size() && budget > 0; --budget) {
      std::vector<std::string> w = v;
      w.erase(w.begin() + static_cast<std::ptrdiff_t>(i));
      if (signature(run_one(join(w), o, scratch)) == sig) {
        v = std::move(w);
        changed = true;
      } else {
        ++i;
      }
    }
  }
  return join(v);
}

const std::vector<std::string> edge_values = {
    "0", "-1", "1", "2", "-0.0", "0.5", "1e308", "-1e308", "1e-308", "5e-324", "1e999", "inf", "-inf", "nan", "+nan",
    "2147483647", "2147483648", "-2147483649", "4294967296", "9223372036854775807", "-9223372036854775808", "1e19",
    "100000000", "1_000_000", "0x7fffffff", "\"\"", "\"x\"", "'rectangular'", "[]", "[1, 2]", "[inf, nan]", "{}",
    "{ min = 1, max = 0 }", "{ min = -inf, max = inf }", "{ min = nan, max = 1 }", "true", "false", "1979-05-27", "3.0e10",
    "[\"a\", \"a\"]", "[[]]"};

const std::vector<std::string> tokens = {
    "\"", "'", "[", "]", "[[", "]]", "=", "{", "}", ",", ".", "#", "\n", "\\", "\\u0000", "\"\"\"", "'''", "[[media]]\n",
    "[mill]\n", "[lifters]\n", "[run]\n", "[search]\n", "[contact]\n", "[materials.x]\n", "count = 0\n", "= 1\n",
    "diameter_m = 0\n", "\"lifters.count\" = { min = 0, max = 100000 }\n", "objectives = []\n", "name = \"\"\n"};

class Mutator {
 public:
  Mutator(std::uint64_t seed, const std::vector<std::string>& corpus) : rng_(seed) {
    // keys as --set takes them, from the corpus: section.key (media.0.key for [[media]] entries)
    for (const auto& text : corpus) {
      std::istringstream in(text);
      std::string section;
      for (std::string line; std::getline(in, line);) {
        if (line.rfind("[[", 0) == 0) section = line.substr(2, line.find("]]") - 2) + ".0";
        else if (line.rfind("[", 0) == 0) section = line.substr(1, line.find(']') - 1);
        else if (const auto eq = line.find(" = "); eq != std::string::npos && line[0] != '#' && line[0] != ' ' && !section.empty())
          keys_.push_back(section + "." + line.substr(0, eq));
      }
    }
    if (keys_.empty()) keys_.push_back("mill.diameter_m");
  }

  /// A corpus entry to start from.
  const std::string& choose(const std::vector<std::string>& corpus) { return corpus[pick(corpus.size())]; }

  std::string mutate(std::string s, const std::vector<std::string>& corpus) {
    // half the inputs one mutation away from a config that loads: those reach the layout checks
    const int n = pick(2) == 0 ? 1 : 2 + static_cast<int>(pick(3));
    for (int i = 0; i < n; ++i) s = once(std::move(s), corpus);
    if (s.size() > 64 * 1024) s.resize(64 * 1024);
    return s;
  }

 private:
  std::size_t pick(std::size_t n) { return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }

  std::vector<std::string> lines(const std::string& s) {
    std::vector<std::string> v;
    std::istringstream in(s);
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
  }
  static std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& l : v) s += l + "\n";
    return s;
  }

  std::string once(std::string s, const std::vector<std::string>& corpus) {
    switch (pick(11)) {
      case 0:  // flip a bit
        if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << pick(8));
        return s;
      case 1:  // insert a byte
        s.insert(s.begin() + static_cast<std::ptrdiff_t>(pick(s.size() + 1)), static_cast<char>(pick(256)));
        return s;
      case 2: {  // delete a span
        if (s.empty()) return s;
        const std::size_t at = pick(s.size());
        s.erase(at, 1 + pick(16));
        return s;
      }
      case 3: {  // duplicate a span
        if (s.empty()) return s;
        const std::size_t at = pick(s.size()), len = 1 + pick(32);
        s.insert(pick(s.size() + 1), s.substr(at, len));
        return s;
      }
      case 5: {  // a number scaled by 0.1 to 10: a config that still loads, with an odd layout for the geometry rules
        auto v = lines(s);
        for (int tries = 0; tries < 8 && !v.empty(); ++tries) {
          std::string& l = v[pick(v.size())];
          const auto eq = l.find(" = ");
          if (eq == std::string::npos || l[0] == '#') continue;
          char* end = nullptr;
          const double x = std::strtod(l.c_str() + eq + 3, &end);
          if (end == l.c_str() + eq + 3) continue;
          const double f = std::pow(10.0, std::uniform_real_distribution<double>(-1, 1)(rng_));
          const bool whole = std::string(l.c_str() + eq + 3, static_cast<const char*>(end)).find_first_of(".eE") == std::string::npos;
          std::ostringstream num;
          num.precision(6);
          if (whole) num << static_cast<long long>(std::llround(x * f));
          else num << x * f;
          l = l.substr(0, eq + 3) + num.str() + std::string(static_cast<const char*>(end));
          break;
        }
        return join(v);
      }
      case 4: {  // a value replaced by an edge value (the most productive: the reader's checks are on values)
        auto v = lines(s);
        for (int tries = 0; tries < 8 && !v.empty(); ++tries) {
          std::string& l = v[pick(v.size())];
          const auto eq = l.find(" = ");
          if (eq == std::string::npos || l[0] == '#') continue;
          const auto hash = l.find(" #", eq);
          l = l.substr(0, eq + 3) + edge_values[pick(edge_values.size())] + (hash == std::string::npos ? "" : l.substr(hash));
          break;
        }
        return join(v);
      }
      case 6:  // a TOML token
        s.insert(pick(s.size() + 1), tokens[pick(tokens.size())]);
        return s;
      case 7: {  // a line of another config
        const auto other = lines(corpus[pick(corpus.size())]);
        auto v = lines(s);
        if (!other.empty()) v.insert(v.begin() + static_cast<std::ptrdiff_t>(pick(v.size() + 1)), other[pick(other.size())]);
        return join(v);
      }
      case 8: {  // delete a line
        auto v = lines(s);
        if (!v.empty()) v.erase(v.begin() + static_cast<std::ptrdiff_t>(pick(v.size())));
        return join(v);
      }
      case 9: {  // duplicate a line
        auto v = lines(s);
        if (!v.empty()) v.insert(v.begin() + static_cast<std::ptrdiff_t>(pick(v.size() + 1)), v[pick(v.size())]);
        return join(v);
      }
      default:  // a --set override of a known key
        return s + "#set " + keys_[pick(keys_.size())] + "=" + edge_values[pick(edge_values.size())] + "\n";
    }
  }

  std::mt19937_64 rng_;
  std::vector<std::string> keys_;
};

int usage(const char* why) {
  std::cerr << "config_fuzz: " << why
            << "\nusage: config_fuzz --corpus DIR [--corpus DIR...] [--known DIR] [--out DIR] [--seconds S] [--runs N] [--seed N]"
               " [--time-limit S] [--memory-limit-mb MB]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage(("missing value after " + a).c_str());
    const std::string v = argv[++i];
    try {
      if (a == "--corpus") o.corpus_dirs.push_back(v);
      else if (a == "--known") o.known_dir = v;
      else if (a == "--out") o.out_dir = v;
      else if (a == "--seconds") o.seconds = std::stod(v);
      else if (a == "--runs") o.runs = std::stol(v);
      else if (a == "--seed") o.seed = std::stoull(v);
      else if (a == "--time-limit") o.time_limit_s = static_cast<unsigned>(std::stoul(v));
      else if (a == "--memory-limit-mb") o.memory_limit_mb = std::stol(v);
      else return usage(("unknown option " + a).c_str());
    } catch (const std::exception&) {
      return usage(("bad value " + v + " for " + a).c_str());
    }
  }
  std::vector<std::string> corpus;
  for (const auto& d : o.corpus_dirs) {
    std::vector<fs::path> files;
    for (const auto& f : fs::directory_iterator(d))
      if (f.path().extension() == ".toml") files.push_back(f.path());
    std::sort(files.begin(), files.end());  // a fixed seed gives the same inputs whatever the directory order
    for (const auto& f : files) corpus.push_back(read_file(f));
  }
  if (corpus.empty()) return usage("no .toml files in the --corpus folders");
  const fs::path scratch = fs::temp_directory_path() / ("liftopt_fuzz_" + std::to_string(::getpid()));
  fs::create_directories(scratch);
  if (!o.out_dir.empty()) fs::create_directories(o.out_dir);

  std::set<std::string> seen, known;
  for (const auto& c : corpus) seen.insert(signature(run_one(c, o, scratch.string())));
  int known_fixed = 0;
  if (!o.known_dir.empty() && fs::exists(o.known_dir)) {
    std::vector<fs::path> files;
    for (const auto& f : fs::directory_iterator(o.known_dir))
      if (f.path().extension() == ".toml") files.push_back(f.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      const Result r = run_one(read_file(f), o, scratch.string());
      if (r.kind == Result::Kind::finding) {
        known.insert(signature(r));
        std::cout << "known finding (not fixed yet): " << f.filename().string() << ": " << r.message << "\n";
      } else {
        ++known_fixed;
        std::cout << "known finding now handled: " << f.filename().string() << " (remove it from " << o.known_dir << ")\n";
      }
    }
  }

  Mutator mutator(o.seed, corpus);
  const auto t0 = std::chrono::steady_clock::now();
  long runs = 0;
  int new_findings = 0, known_hits = 0;
  std::map<std::string, int> kinds;
  for (; o.runs < 0 || runs < o.runs; ++runs) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >= o.seconds) break;
    const std::string input = mutator.mutate(mutator.choose(corpus), corpus);
    const Result r = run_one(input, o, scratch.string());
    ++kinds[r.kind == Result::Kind::finding ? "finding" : r.kind == Result::Kind::input_error ? "input error" : "accepted"];
    const std::string sig = signature(r);
    if (r.kind == Result::Kind::finding) {
      if (known.count(sig)) {
        ++known_hits;
      } else if (seen.insert(sig).second) {
        ++new_findings;
        std::cout << "FINDING " << new_findings << " (run " << runs << "): " << r.message << "\n";
        if (!o.out_dir.empty()) {
          const std::string small = minimise(input, sig, o, scratch.string());
          const fs::path p = fs::path(o.out_dir) / ("finding_" + std::to_string(o.seed) + "_" + std::to_string(runs) + ".toml");
          std::ofstream(p, std::ios::binary) << small;
          std::ofstream(p.string() + ".txt") << r.message << "\n";
          std::cout << "  reproducer: " << p.string() << "\n";
        }
      }
      continue;
    }
    if (seen.insert(sig).second && corpus.size() < 5000) corpus.push_back(input);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "config_fuzz: " << runs << " inputs in " << wall << " s (" << static_cast<long>(runs / std::max(wall, 1e-9))
            << " per s), seed " << o.seed << ": " << kinds["accepted"] << " accepted, " << kinds["input error"] << " input errors, "
            << seen.size() << " distinct outcomes, corpus " << corpus.size() << "; " << new_findings << " new finding(s), "
            << known_hits << " hit(s) of " << known.size() << " known, " << known_fixed << " known now handled\n";
  fs::remove_all(scratch);
  return new_findings > 0 ? 1 : 0;
}
