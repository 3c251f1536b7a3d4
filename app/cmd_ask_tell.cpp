// liftopt ask / tell: a search driven from outside (a job array, a user's own simulator), one design at a time.
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/commands.hpp"
#include "app/config.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "optimizer/ask_tell.hpp"
#include "study/ask_tell_setup.hpp"
#include "study/generic_search.hpp"
#include "study/mill_search.hpp"

namespace liftopt::app {
namespace {

namespace opt = liftopt::optimizer;

// "2026-12-18 07:50 UTC"
std::string utc(double unix_s) {
  const std::time_t t = static_cast<std::time_t>(std::floor(unix_s));
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

int list_reservations(const AskOptions& o) {
  const opt::ArchiveContents a = opt::read_archive(o.archive_path);
  const auto open = opt::open_reservations(a);
  int told = 0;
  for (const auto& r : a.reservations) told += r.told();
  std::cout << "liftopt ask " << o.archive_path << ": "
            << core::counted(static_cast<long long>(open.size()), "reservation waits for its", "reservations wait for their")
            << " result, " << told
            << " told; a reservation expires " << core::format_number(a.reservation_expiry_s / 3600, 4) << " h after it was handed out\n";
  if (open.empty()) return 0;
  std::cout << "  " << std::left << std::setw(6) << "id" << std::setw(12) << "submission" << std::setw(22) << "seed" << std::setw(12)
            << "handed out" << "state\n";
  for (const auto& s : open) {
    const auto& r = s.reservation;
    std::cout << "  " << std::left << std::setw(6) << r.id << std::setw(12) << r.submission << std::setw(22) << r.seed << std::setw(12)
              << (std::to_string(r.handed_out) + "x") << (s.expired ? "expired " : "live, expires ") << utc(s.expires_at_s) << "  "
              << r.design_json << "\n";
  }
  return 0;
}

/// The mill search ask and tell hand out and store designs of. A problem of one's own ([search] and
/// [search.evaluator] only, no [mill]) is refused by name: read as a mill it drew a list of missing mill tables
/// and "unknown key" for each of its variables.
study::MillSearch mill_search_of(const study::AskTellSetup& s, const std::string& command) {
  auto source = std::make_shared<const study::SpecSource>(load_config_source(s.config, s.overrides));
  if (study::is_generic_problem(*source))
    throw core::InputError(s.config + ": " + command + " hands out and stores designs of a mill search only, and this config has no [mill] " +
                           "table: a problem of your own ([search] and [search.evaluator]) is searched by `liftopt optimize " + s.config +
                           "`, which runs its command for each design (allowed: a mill config)");
  return study::MillSearch(std::move(source));
}

}  // namespace

int run_ask(const AskOptions& o) {
  if (o.list) return list_reservations(o);
  if (!(o.expire_after_h >= 0) || !std::isfinite(o.expire_after_h))
    throw core::InputError("ask: --expire-after " + core::format_general(o.expire_after_h, 6) + " h: allowed a positive number of hours");
  const study::AskTellSetup s = study::ask_tell_setup(o.archive_path, "ask", o.config, o.overrides, o.seed_given, o.seed, o.lock_wait_s);
  const study::MillSearch search = mill_search_of(s, "ask");
  for (const auto& w : search.base().warnings) std::cerr << "liftopt: " << w << '\n';
  opt::SearchOptions so = search.search_options(s.seed);
  so.allow_version_change = o.allow_version_change;
  opt::AskTellSettings at;
  at.expire_after_h = o.expire_after_h;
  at.lock_wait_s = o.lock_wait_s;
  if (s.from_arguments) {
    at.meta[study::ask_meta_config] = s.config;
    at.meta[study::ask_meta_overrides] = nlohmann::json(s.overrides).dump();
  }
  at.note = [&](const std::string& line) { std::cerr << "liftopt ask " << o.archive_path << ": " << line << '\n'; };
  const std::vector<opt::Proposal> proposals = opt::ask(o.archive_path, search.spec(), so, static_cast<std::size_t>(o.count), at);
  std::ostringstream lines;
  int again = 0;
  for (const auto& p : proposals) {
    nlohmann::json j = search.request(p.design, p.seed);
    j["id"] = p.id;
    lines << j.dump() << '\n';
    again += p.handed_out_again;
  }
  std::cout << lines.str() << std::flush;
  // The designs are reserved and printed: the counts below are a summary, and an archive busy with the next ask
  // must not turn this ask into a failure (a script would drop the designs it already has).
  int finished = -1;
  std::size_t waiting = 0;
  try {
    const opt::ArchiveContents a = opt::read_archive_locked(o.archive_path, o.lock_wait_s);
    finished = 0;
    for (const auto& e : a.evaluations) finished += e.status != opt::Status::invalid;
    waiting = opt::open_reservations(a).size();
  } catch (const core::InputError&) {
  }
  if (finished < 0) {
    std::cerr << "liftopt ask " << o.archive_path << ": " << proposals.size() << " designs handed out (the archive was busy for the summary's counts)\n";
    return 0;
  }
  if (proposals.empty()) {
    std::cerr << "liftopt ask " << o.archive_path << ": nothing to hand out: " << core::counted(finished, "evaluation", "evaluations") << " told and " << waiting
              << " reserved of a budget of " << so.budget << " (search.budget)\n";
  } else {
    std::cerr << "liftopt ask " << o.archive_path << ": " << proposals.size() << " design" << (proposals.size() == 1 ? "" : "s")
              << " handed out (" << again << " of them expired and handed out again), to be told by "
              << utc(proposals.front().expires_at_s) << "; " << core::counted(finished, "evaluation", "evaluations") << " told, " << waiting << " reserved, budget "
              << so.budget << "\n";
  }
  return 0;
}

int run_tell(const TellOptions& o) {
  std::error_code ec;
  if (!std::filesystem::exists(o.result_path, ec)) throw core::InputError(o.result_path + ": no such file (the --result of tell)");
  if (!std::filesystem::is_regular_file(o.result_path, ec)) throw core::InputError(o.result_path + ": not a regular file (the --result of tell)");
  std::ifstream in(o.result_path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in && !in.eof()) throw core::InputError(o.result_path + ": cannot be read");
  const study::AskTellSetup s = study::ask_tell_setup(o.archive_path, "tell", "", {}, false, 1, o.lock_wait_s);
  const study::MillSearch search = mill_search_of(s, "tell");
  const opt::ResultDocument doc = opt::read_result_document(text.str(), o.result_path, search.spec().objectives);
  opt::AskTellSettings at;
  at.lock_wait_s = o.lock_wait_s;
  opt::SearchOptions so = search.search_options(s.seed);
  so.allow_version_change = o.allow_version_change;
  const opt::Told t = opt::tell(o.archive_path, search.spec(), so, o.id, doc, at);
  std::ostringstream line;
  line << "liftopt tell " << o.archive_path << ": reservation " << o.id << " stored as evaluation " << t.record.id << " ("
       << opt::status_name(t.record.status);
  if (t.record.status == opt::Status::ok) {
    const auto& obs = search.objectives();
    for (std::size_t k = 0; k < obs.size(); ++k)
      line << (k ? ", " : ": ") << obs[k].name << " " << core::format_estimate(obs[k].reported(t.record.means[k]), t.record.stderrs[k], 4)
           << " " << obs[k].unit;
  } else {
    line << ": " << t.record.error.substr(0, 160);
  }
  line << "); " << core::counted(t.finished, "evaluation", "evaluations") << " told, " << t.reserved << " reserved\n";
  std::cout << line.str();
  return 0;
}

}  // namespace liftopt::app
