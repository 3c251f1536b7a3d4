#pragma once
#include <string>
#include <string_view>

/// The fuzz target of the config reader: TOML text in, through app::load_config and study::layout_problems.
namespace liftopt::fuzz {

/// What one input did.
struct Outcome {
  enum class Kind {
    accepted,     ///< a valid config (layout problems or not)
    input_error,  ///< core::InputError: the reader refused it, as it should refuse bad input
    finding,      ///< anything else: another exception type (std::bad_alloc included)
  } kind = Kind::accepted;
  std::string message;  ///< input_error: its first problem; finding: "<exception type>: <what>"
};

/// Writes `text` to a file in `scratch_dir` and reads it as a config. Lines `#set KEY=VALUE` in the text are
/// passed as --set overrides, so the fuzzer reaches the override path too. Never throws.
Outcome fuzz_config(std::string_view text, const std::string& scratch_dir);

}  // namespace liftopt::fuzz
