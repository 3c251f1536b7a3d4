#pragma once
#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

// Running the liftopt executable from a test, as a user would (shared by the command-line tests).
namespace cli_testing {

struct Result {
  int status = -1;
  std::string output;  ///< stdout and stderr together
};

/// Runs liftopt with `args` (a shell-quoted string) and captures its output and exit status; `prefix` goes
/// before the binary (e.g. setpriv to run it as another user).
inline Result run(const std::string& args, const std::string& prefix = "") {
  const std::string cmd = prefix + std::string(LIFTOPT_BINARY) + " " + args + " 2>&1";
  Result r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) r.output += buf.data();
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

}  // namespace cli_testing
