#include "optimizer/command_evaluator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/error.hpp"
#include "core/files.hpp"
#include "optimizer/result_document.hpp"

extern char** environ;

namespace liftopt::optimizer {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

[[noreturn]] void fail(const std::string& tag, const std::string& what) { throw core::RunError("[" + tag + "] " + what); }

/// The next run number of a work root, from WORK_ROOT/.next-run under an exclusive flock: the workers of one
/// search (processes or MPI ranks on one file system) and a resumed search count on without sharing a folder.
long next_run_number(const fs::path& root) {
  const std::string path = (root / ".next-run").string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) fail("work_dir", "cannot open " + path + ": " + std::strerror(errno));
  while (::flock(fd, LOCK_EX) != 0 && errno == EINTR) {
  }
  char buf[32] = {};
  const ssize_t got = ::pread(fd, buf, sizeof buf - 1, 0);
  long n = got > 0 ? std::strtol(buf, nullptr, 10) : 0;
  if (n < 1) n = 1;
  // a folder of that number may be there already (a root whose counter was removed): skip past it
  for (bool taken = true; taken;) {
    char prefix[32];
    std::snprintf(prefix, sizeof prefix, "%04ld-", n);
    taken = false;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(root, ec))
      if (e.path().filename().string().rfind(prefix, 0) == 0) taken = true;
    if (taken) ++n;
  }
  const std::string next = std::to_string(n + 1) + "\n";
  const bool written = ::ftruncate(fd, 0) == 0 && ::pwrite(fd, next.data(), next.size(), 0) == static_cast<ssize_t>(next.size());
  ::flock(fd, LOCK_UN);
  ::close(fd);
  if (!written) fail("work_dir", "cannot write " + path + ": " + std::strerror(errno));
  return n;
}

/// The last `lines` lines of a file (at most its last 64 KiB), "" when it is empty or missing.
std::string tail_of(const fs::path& path, int lines) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - 65536);
  in.seekg(from);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  std::size_t start = text.size();
  for (int k = 0; k < lines && start > 0; ++k) {
    const std::size_t nl = text.rfind('\n', start - 1);
    start = nl == std::string::npos ? 0 : nl;
    if (nl == std::string::npos) break;
  }
  return text.substr(start < text.size() && text[start] == '\n' ? start + 1 : start);
}

struct Outcome {
  bool timed_out = false;
  int status = 0;  ///< as waitpid gives it
};

/// Waits until `pid` has exited (left a zombie, not reaped) or `timeout_s` (< 0: for ever) has passed.
bool wait_for_exit(pid_t pid, int pidfd, double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s < 0 ? 0 : timeout_s);
  for (double pause_s = 1e-4;;) {
    siginfo_t info{};
    info.si_pid = 0;
    if (::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid) return true;
    double left_s = 1e9;
    if (timeout_s >= 0) {
      left_s = std::chrono::duration<double>(deadline - Clock::now()).count();
      if (left_s <= 0) return false;
    }
    if (pidfd >= 0) {
      // the pidfd turns readable when the process exits: no polling delay on the overhead of every evaluation
      pollfd p{pidfd, POLLIN, 0};
      const double wait_ms = std::min(left_s * 1e3, 3.6e6);
      ::poll(&p, 1, static_cast<int>(std::ceil(wait_ms)));
    } else {
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(pause_s, left_s)));
      pause_s = std::min(pause_s * 2, 0.02);
    }
  }
}

/// Runs `command` with /bin/sh -c in `dir` in a process group of its own; stdin /dev/null, stdout and stderr to
/// stdout.txt and stderr.txt there. On a time-out the group gets SIGTERM, then SIGKILL `grace_s` later; when the
/// command exits, what is left of its group is killed (a background solver would otherwise burn a core on).
Outcome run_command(const std::string& command, const fs::path& dir, const std::vector<std::string>& env_add,
                    double timeout_s, double grace_s) {
  // everything the child needs is made before fork(): a worker thread's child may only make async-signal-safe calls
  std::vector<std::string> env_text;
  for (char** e = environ; e && *e; ++e) {
    const std::string entry = *e;
    bool replaced = false;
    for (const auto& a : env_add) replaced = replaced || entry.compare(0, a.find('=') + 1, a, 0, a.find('=') + 1) == 0;
    if (!replaced) env_text.push_back(entry);
  }
  env_text.insert(env_text.end(), env_add.begin(), env_add.end());
  std::vector<char*> envp;
  for (auto& e : env_text) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string sh = "/bin/sh", dash_c = "-c", cmd = command;
  char* argv[] = {sh.data(), dash_c.data(), cmd.data(), nullptr};
  const std::string out_path = (dir / "stdout.txt").string(), err_path = (dir / "stderr.txt").string(), where = dir.string();
  const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (out < 0 || err < 0 || in < 0) {
    const std::string why = std::strerror(errno);
    for (int fd : {out, err, in})
      if (fd >= 0) ::close(fd);
    fail("work_dir", "cannot open the command's output files in " + where + ": " + why);
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const std::string why = std::strerror(errno);
    ::close(out), ::close(err), ::close(in);
    fail("exit_status", "fork() failed: " + why);
  }
  if (pid == 0) {
    ::setpgid(0, 0);
    // the shell dies with the worker that waits for it; the guard below takes the rest of its group
    if (::prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || ::getppid() != parent) ::_exit(126);
    ::dup2(in, 0), ::dup2(out, 1), ::dup2(err, 2);
    // the worker's other descriptors (the result pipe, the archive) are not the command's
    ::syscall(SYS_close_range, 3u, ~0u, 0u);
    if (::chdir(where.c_str()) != 0) ::_exit(126);
    ::execve("/bin/sh", argv, envp.data());
    static const char msg[] = "liftopt: cannot run /bin/sh\n";
    [[maybe_unused]] const ssize_t w = ::write(2, msg, sizeof msg - 1);
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here, so the group exists before any kill below whichever process runs first
  ::close(out), ::close(err), ::close(in);
  // A guard in the command's process group kills the whole group when this worker goes, however it goes: the
  // shell alone dies with the worker (PDEATHSIG), but what the shell started (a solver, a driver's children)
  // would live on, orphaned, after a search killed with SIGTERM or SIGKILL. The guard waits for the end of a
  // pipe whose only writer is this worker; a worker that dies closes it.
  int guard_pipe[2] = {-1, -1};
  pid_t guard = -1;
  if (::pipe2(guard_pipe, O_CLOEXEC) == 0) {
    guard = ::fork();
    if (guard == 0) {
      ::setpgid(0, pid);
      ::signal(SIGTERM, SIG_IGN);  // the time-out's SIGTERM is for the command; the guard stays to the SIGKILL
      ::dup2(guard_pipe[0], 3);
      ::syscall(SYS_close_range, 4u, ~0u, 0u);
      ::close(0), ::close(1), ::close(2);
      char byte;
      while (::read(3, &byte, 1) < 0 && errno == EINTR) {
      }
      ::kill(0, SIGKILL);  // the group, the guard with it
      ::_exit(0);
    }
    ::close(guard_pipe[0]);
    if (guard > 0) ::setpgid(guard, pid);
  }
  const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
  Outcome o;
  if (!wait_for_exit(pid, pidfd, timeout_s > 0 ? timeout_s : -1)) {
    o.timed_out = true;
    ::kill(-pid, SIGTERM);
    wait_for_exit(pid, pidfd, grace_s);
  }
  // the leader is a zombie or still running: its group id cannot be reused yet, so this reaches only its own
  // (the guard included)
  ::kill(-pid, SIGKILL);
  if (pidfd >= 0) ::close(pidfd);
  while (::waitpid(pid, &o.status, 0) < 0 && errno == EINTR) {
  }
  if (guard_pipe[1] >= 0) ::close(guard_pipe[1]);
  if (guard > 0)
    while (::waitpid(guard, nullptr, 0) < 0 && errno == EINTR) {
    }
  return o;
}

std::string seconds_text(double s) {
  std::ostringstream os;
  os << s;
  return os.str();
}

}  // namespace

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string expand_command(const std::string& command, const std::string& request, const std::string& result,
                           const std::string& work_dir, const std::string& config_dir) {
  const std::pair<const char*, const std::string*> names[] = {
      {"{request}", &request}, {"{result}", &result}, {"{work_dir}", &work_dir}, {"{config_dir}", &config_dir}};
  std::string out;
  for (std::size_t i = 0; i < command.size();) {
    bool matched = false;
    for (const auto& [name, value] : names) {
      const std::size_t n = std::strlen(name);
      if (command.compare(i, n, name) == 0) {
        out += shell_quote(*value);
        i += n;
        matched = true;
        break;
      }
    }
    if (!matched) out += command[i++];
  }
  return out;
}

std::string file_fingerprint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path + ": cannot be read (to fingerprint it for the archive identity)");
  std::uint64_t h = 0xcbf29ce484222325ull;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      h ^= static_cast<unsigned char>(buf[i]);
      h *= 0x100000001b3ull;
    }
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

Evaluator make_command_evaluator(CommandEvaluatorSettings s, RequestBuilder request) {
  return [s = std::move(s), request = std::move(request)](const Design& d, std::uint64_t seed) -> Evaluation {
    std::error_code ec;
    const fs::path root = fs::absolute(s.work_root).lexically_normal();
    fs::create_directories(root, ec);
    if (!fs::is_directory(root)) fail("work_dir", "cannot make the work root " + root.string() + (ec ? ": " + ec.message() : ""));
    const long n = next_run_number(root);
    char name[48];
    std::snprintf(name, sizeof name, "%04ld-%llu", n, static_cast<unsigned long long>(seed));
    const fs::path dir = root / name;
    if (!fs::create_directory(dir, ec)) fail("work_dir", "cannot make the work folder " + dir.string() + (ec ? ": " + ec.message() : " (it exists)"));
    const fs::path request_path = dir / "request.json", result_path = dir / "result.json";
    nlohmann::json req = request(d, seed);
    req["id"] = n;
    req["work_dir"] = dir.string();
    core::write_file_atomically(request_path.string(), req.dump(2) + "\n");

    const std::string command = expand_command(s.command, request_path.string(), result_path.string(), dir.string(), s.config_dir);
    const std::vector<std::string> env = {"LIFTOPT_REQUEST=" + request_path.string(), "LIFTOPT_RESULT=" + result_path.string(),
                                          "LIFTOPT_WORK_DIR=" + dir.string()};
    const Outcome o = run_command(command, dir, env, s.timeout_s, s.kill_grace_s);
    const std::string in_dir = " (work folder " + dir.string() + ")";
    auto with_stderr = [&](std::string what) {
      const std::string tail = tail_of(dir / "stderr.txt", s.stderr_tail_lines);
      return what + in_dir + (tail.empty() ? "; its stderr is empty" : "; last lines of its stderr.txt:\n" + tail);
    };
    if (o.timed_out) fail("timeout", "the command ran longer than timeout_s = " + seconds_text(s.timeout_s) + " s and was killed" + in_dir);
    if (WIFSIGNALED(o.status))
      fail("signal", with_stderr("the command was killed by signal " + std::to_string(WTERMSIG(o.status)) + " (" + strsignal(WTERMSIG(o.status)) + ")"));
    if (WIFEXITED(o.status) && WEXITSTATUS(o.status) != 0)
      fail("exit_status", with_stderr("the command exited with status " + std::to_string(WEXITSTATUS(o.status))));
    if (!fs::exists(result_path)) fail("no_result", "the command exited 0 and wrote no " + result_path.string());
    std::ifstream in(result_path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // a missing objective is told apart from a malformed document (read_result_document reports both)
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (!j.is_discarded() && j.is_object() && !j.contains("error")) {
      const auto obj = j.find("objectives");
      if (obj != j.end() && obj->is_object()) {
        std::string missing;
        for (const auto& name_k : s.objectives)
          if (!obj->contains(bare_objective_name(name_k))) missing += (missing.empty() ? "" : ", ") + bare_objective_name(name_k);
        if (!missing.empty()) {
          std::string given;
          for (auto it = obj->begin(); it != obj->end(); ++it) given += (given.empty() ? "" : ", ") + it.key();
          fail("missing_objective", result_path.string() + ": objectives: " + missing + " missing (given: " +
                                        (given.empty() ? std::string("none") : given) + "; the search needs every one of its objectives)");
        }
      }
    }
    ResultDocument r;
    try {
      r = read_result_document(text, result_path.string(), s.objectives);
    } catch (const core::InputError& e) {
      fail("malformed_result", e.what());
    }
    if (!r.ok) fail("simulation_error", "the simulation reported: " + r.error + in_dir);
    nlohmann::json extra{{"work_dir", dir.string()}};
    if (!r.evaluation.extra_json.empty()) extra["extra"] = nlohmann::json::parse(r.evaluation.extra_json);
    r.evaluation.extra_json = extra.dump();
    return r.evaluation;
  };
}

}  // namespace liftopt::optimizer
