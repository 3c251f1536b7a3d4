#include "study/ask_tell_setup.hpp"

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "optimizer/archive.hpp"

namespace liftopt::study {

namespace opt = liftopt::optimizer;

AskTellSetup ask_tell_setup(const std::string& archive, const std::string& command, const std::string& given_config,
                            const std::vector<std::string>& given_overrides, bool seed_given, std::uint64_t seed,
                            double lock_wait_s) {
  AskTellSetup s;
  s.seed = seed;
  std::error_code ec;
  const bool exists = std::filesystem::exists(archive, ec);
  if (!given_config.empty()) {
    s.config = std::filesystem::absolute(given_config).lexically_normal().string();
    s.overrides = given_overrides;
    s.from_arguments = true;
  } else if (!given_overrides.empty()) {
    throw core::InputError(command + ": --set needs --config (the archive's own settings are used without it)");
  }
  if (!exists) {
    if (!s.from_arguments)
      throw core::InputError("archive " + archive + ": no such file; the first ask of a search needs --config CONFIG (and its --set texts) to create it");
    return s;
  }
  const opt::ArchiveContents a = opt::read_archive_locked(archive, lock_wait_s);
  if (!seed_given) {
    const auto it = a.identity.find("search.seed");
    const std::string stored = it == a.identity.end() ? "" : it->second;
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(stored.c_str(), &end, 10);
    if (stored.empty() || *end != '\0' || errno == ERANGE)
      throw core::InputError("archive " + archive + ": identity search.seed '" + stored + "' is not a seed; give --seed");
    s.seed = v;
  }
  if (s.from_arguments) return s;
  const auto c = a.meta.find(ask_meta_config);
  if (c == a.meta.end() || c->second.empty())
    throw core::InputError("archive " + archive + ": it does not name its config (it was not made by liftopt ask): give --config CONFIG " +
                           "and the --set texts it was made with; " + command + " stores them for the next time");
  s.config = c->second;
  const auto o = a.meta.find(ask_meta_overrides);
  const nlohmann::json list = nlohmann::json::parse(o == a.meta.end() ? "[]" : o->second, nullptr, false);
  if (!list.is_array()) throw core::InputError("archive " + archive + ": meta " + ask_meta_overrides + " is not a JSON array of --set texts");
  for (const auto& x : list) {
    if (!x.is_string()) throw core::InputError("archive " + archive + ": meta " + ask_meta_overrides + " holds " + x.dump() + ", not a --set text");
    s.overrides.push_back(x.get<std::string>());
  }
  return s;
}

}  // namespace liftopt::study
