#pragma once
#include <string>
#include <vector>

/// Output files: checked before any DEM time is spent, written whole or not at all.
namespace liftopt::core {

/// Writes `content` to `path` through a temporary file in the same folder and a rename, so a failed or
/// interrupted write never leaves a half-written file. Throws core::InputError naming the path on failure.
void write_file_atomically(const std::string& path, const std::string& content);

/// Checks, before any DEM time is spent and before any file is written, that the output file `path` of
/// `option` can be written later: its extension is one of `allowed_extensions` (e.g. {".png", ".svg"}; empty:
/// any), its folder exists and is writable, it is not a folder, and an existing file there is writable.
/// Throws core::InputError naming the option, the path and what is allowed. An empty path is fine (no output).
void check_output_path(const std::string& option, const std::string& path, const std::vector<std::string>& allowed_extensions);

/// Checks, without creating anything, that the output folder `dir` of `option` exists and is writable or can be
/// created (its nearest existing ancestor is a writable folder). Throws core::InputError naming the option and
/// the folder. An empty `dir` is fine (no output). Check every output before preparing any, so that a refused
/// one leaves no folder behind.
void check_output_folder(const std::string& option, const std::string& dir);

/// Creates the output folder `dir` (and its parents) before any DEM time is spent, after check_output_folder;
/// core::InputError on failure.
void prepare_output_folder(const std::string& option, const std::string& dir);

/// True when standard error is a terminal (progress lines are shown only there).
bool stderr_is_terminal();

}  // namespace liftopt::core
