#pragma once
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "optimizer/executor.hpp"

/// An evaluator that runs a user's own simulation (EDEM, Rocky, LIGGGHTS, a script) as an outside command, the
/// way Dakota drives an analysis code through files: for each design it makes a work folder, writes the design
/// request there (study/design_request.hpp), runs the command and reads the result document it leaves
/// (optimizer/result_document.hpp). Knows nothing of mills: the caller says what a request holds.
///
/// Each failure is a failed evaluation with its own reason, tagged so that people and tools can tell them apart;
/// the search goes on:
///   [timeout]            the command ran past timeout_s (its whole process group was killed)
///   [exit_status]        it exited with a non-zero status, or [signal] was killed by a signal; the last lines of
///                        its stderr (kept in the work folder as stderr.txt) follow
///   [no_result]          it exited 0 and left no result file
///   [malformed_result]   the result is not JSON, not a result document, or has a bad number
///   [missing_objective]  the result lacks a searched objective
///   [simulation_error]   the result is {"error": "..."}: the simulation's own reason follows
namespace liftopt::optimizer {

struct CommandEvaluatorSettings {
  /// Run with /bin/sh -c in the work folder. {request}, {result}, {work_dir} and {config_dir} are replaced by the
  /// shell-quoted paths (the request file, where the result is expected, the work folder, the config's folder).
  std::string command;
  double timeout_s = 0;              ///< 0: no time-out
  std::string work_root;             ///< folder of the work folders (made when missing)
  std::string config_dir;            ///< for {config_dir}
  std::vector<std::string> objectives;  ///< archive names ("net_power:min"): what the result must hold
  int stderr_tail_lines = 20;        ///< lines of stderr quoted in an [exit_status] or [signal] reason
  double kill_grace_s = 2;           ///< after a time-out, SIGTERM, then SIGKILL this much later
};

/// The request document of a design (without "id" and "work_dir", which the evaluator adds).
using RequestBuilder = std::function<nlohmann::json(const Design&, std::uint64_t seed)>;

/// The evaluator. A work folder is WORK_ROOT/NNNN-SEED (NNNN counts the runs in that root, kept in
/// WORK_ROOT/.next-run under an flock, so concurrent workers and a resumed search never share a folder); it
/// holds request.json, result.json, stdout.txt and stderr.txt. The command gets LIFTOPT_REQUEST,
/// LIFTOPT_RESULT and LIFTOPT_WORK_DIR in its environment. Processes it leaves behind in its process group are
/// killed when it exits. The evaluator blocks until the command ends (it runs in a worker).
Evaluator make_command_evaluator(CommandEvaluatorSettings settings, RequestBuilder request);

/// `command` with the placeholders replaced (each value shell-quoted); exposed for the identity and tests.
std::string expand_command(const std::string& command, const std::string& request, const std::string& result,
                           const std::string& work_dir, const std::string& config_dir);

/// A path quoted for /bin/sh ('...' with ' written '\'').
std::string shell_quote(const std::string& s);

/// 64-bit FNV-1a of a file's bytes as 16 hex digits (a changed script is a different evaluator); throws
/// core::InputError when the file cannot be read.
std::string file_fingerprint(const std::string& path);

}  // namespace liftopt::optimizer
