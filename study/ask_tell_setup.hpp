#pragma once
#include <cstdint>
#include <string>
#include <vector>

/// Which search an archive driven by ask / tell holds: the config and --set texts it was made from (stored in its
/// meta table by the first ask, so later asks and tells, from the command line or from Python, need only the
/// archive) and its seed.
namespace liftopt::study {

/// Meta keys of an archive made or continued by ask: the config's absolute path and the --set texts (JSON array).
inline constexpr const char* ask_meta_config = "ask.config";
inline constexpr const char* ask_meta_overrides = "ask.set";

/// The search of an archive: the config and --set texts given, or the ones it stores; the seed given, or the one
/// it stores.
struct AskTellSetup {
  std::string config;
  std::vector<std::string> overrides;
  std::uint64_t seed = 1;
  bool from_arguments = false;  ///< the config was given (store it with the next ask)
};

/// `given_config` empty: the stored config and --set texts (refused when the archive has none, or is missing).
/// `command` names the caller in messages ("ask", "tell", "Search"). The archive is read under its lock, waited
/// for up to `lock_wait_s` seconds (another ask may be creating or writing it). Throws core::InputError.
AskTellSetup ask_tell_setup(const std::string& archive, const std::string& command, const std::string& given_config,
                            const std::vector<std::string>& given_overrides, bool seed_given, std::uint64_t seed,
                            double lock_wait_s);

}  // namespace liftopt::study
