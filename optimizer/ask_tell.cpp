#include "optimizer/ask_tell.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <string>

#include "core/error.hpp"

namespace liftopt::optimizer {
namespace {

// Rolls back a transaction left by an exception.
class Transaction {
 public:
  explicit Transaction(Archive& a) : archive_(a) { archive_.begin(); }
  ~Transaction() {
    if (!done_) archive_.rollback();
  }
  void commit() {
    archive_.commit();
    done_ = true;
  }

 private:
  Archive& archive_;
  bool done_ = false;
};

// The archive of an ask or tell: always continued (a missing one is created), the lock waited for.
std::unique_ptr<Archive> open_for(const std::string& path, const SearchSpec& spec, const SearchOptions& options,
                                  const AskTellSettings& settings, const char* what, std::vector<double>& ref) {
  if (path.empty() || path == ":memory:")
    throw core::InputError(std::string(what) + ": an archive file is needed (ask and tell keep their state in it)");
  check_search(spec, options);
  if (!(settings.lock_wait_s >= 0)) throw core::InputError(std::string(what) + ": lock wait must be >= 0 s");
  SearchOptions o = options;
  o.archive_path = path;
  o.resume = true;
  o.overwrite = false;
  ArchiveOptions extra;
  extra.lock_wait_s = settings.lock_wait_s;
  extra.continuation = what;
  return open_search_archive(spec, o, ref, extra);
}

double now_of(const AskTellSettings& s) { return s.now_s > 0 ? s.now_s : unix_now_s(); }

}  // namespace

double unix_now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::vector<Proposal> ask(const std::string& archive_path, const SearchSpec& spec, const SearchOptions& options,
                          std::size_t count, const AskTellSettings& settings) {
  // a reservation has no level, and tell's outside evaluator none to run at: a multi-fidelity search runs in
  // `optimize` only
  if (options.levels.size() >= 2)
    throw core::InputError("ask: a multi-fidelity search (" + std::to_string(options.levels.size()) +
                           " fidelity levels) cannot be driven by ask/tell; run it with optimize");
  if (!(settings.expire_after_h >= 0) || !std::isfinite(settings.expire_after_h))
    throw core::InputError("ask: --expire-after " + std::to_string(settings.expire_after_h) + " h: allowed a positive number of hours");
  static const std::set<std::string> own = {"schema_version", "definition", "objectives", "variables", "identity",
                                            "created_by", "resumed_by", "upgraded_by", "reference_point",
                                            "reservation_expiry_s", "fidelity_levels"};
  for (const auto& [k, v] : settings.meta)
    if (own.count(k)) throw core::InputError("ask: meta key '" + k + "' is the archive's own");
  std::vector<double> ref;
  const std::unique_ptr<Archive> held = open_for(archive_path, spec, options, settings, "ask", ref);
  Archive& archive = *held;
  const auto& space = spec.space;
  const std::size_t m = spec.objectives.size();
  const double now = now_of(settings);

  Transaction tx(archive);
  for (const auto& [k, v] : settings.meta) archive.set_meta(k, v);
  if (settings.expire_after_h > 0) archive.set_reservation_expiry_s(settings.expire_after_h * 3600.0);
  const double expiry = archive.reservation_expiry_s();
  std::vector<EvaluationRecord> records = archive.load();
  std::vector<Reservation> reservations = archive.reservations();

  std::vector<Proposal> out;
  auto hand_out = [&](const Reservation& r, bool again) {
    Proposal p;
    p.id = r.id;
    p.design = r.design;
    p.design_json = r.design_json;
    p.seed = r.seed;
    p.submission = r.submission;
    p.handed_out_again = again;
    p.expires_at_s = now + expiry;
    out.push_back(std::move(p));
  };

  // expired reservations first, in the order they were first handed out
  DesignSet seen(space);
  std::vector<Design> running;
  std::vector<std::string> ended;
  int untold = 0;
  for (const auto& r : reservations) {
    seen.insert(r.design);
    if (r.told()) continue;
    if (r.reserved_at_s + expiry <= now) {
      // one that is no design of the search is ended rather than handed out again: its result could not be
      // stored as the design it names (its active values as stored, nothing clamped)
      Reservation c = r;
      c.design = space.canonical_inactive(r.design);
      if (auto reason = space.invalid_reason(c.design); !reason.empty()) {
        const std::int64_t row = end_reservation_as_invalid(archive, records, c, reason, "", now);
        ended.push_back("reservation " + std::to_string(r.id) + " " + r.design_json + " is not a design of this search (" + reason +
                        "): ended as told by invalid row " + std::to_string(row) + ", not handed out again");
        continue;
      }
    }
    ++untold;
    running.push_back(r.design);
    if (out.size() < count && r.reserved_at_s + expiry <= now) {
      archive.hand_out_again(r.id, now);
      hand_out(r, true);
    }
  }

  int finished = 0;
  for (const auto& r : records) {
    seen.insert(r.design);
    if (r.status != Status::invalid) ++finished;
  }
  // what the budget counts: every evaluation run and every reservation waiting for its result
  std::int64_t counted = finished + untold;
  // the next submission index, as run_search counts it, but past every reservation's: one ended without a run
  // (no design of the search, or the twin of another) keeps its index and seed, and a seed handed out once is
  // never handed out for another design
  std::int64_t next = counted;
  for (const auto& r : reservations) next = std::max(next, r.submission + 1);
  const int n_init = initial_design_count(space, options);
  if (ref.empty()) {
    ref = initial_reference_point(records, n_init, m);
    if (!ref.empty()) archive.set_reference_point(ref);
  }
  InitialDesign start = initial_design(space, n_init, options.seed, seen);
  std::deque<Design> queue;
  ProposalState state;
  state.rng.seed(splitmix64(options.seed));
  int empty_refills = 0;
  auto ok_values = [&] {
    std::vector<std::vector<double>> v;
    for (const auto& r : records)
      if (r.status == Status::ok && r.means.size() == m) v.push_back(r.means);
    return v;
  };
  while (out.size() < count && counted < options.budget) {
    if (queue.empty()) {
      if (!start.designs.empty()) {
        queue.push_back(std::move(start.designs.front()));
        start.designs.pop_front();
      } else {
        const auto q = std::min<std::size_t>(count - out.size(), static_cast<std::size_t>(options.budget - counted));
        const auto values = ok_values();
        const auto point = ref.empty() ? automatic_reference_point(values, m) : ref;
        for (auto& d : propose_batch(spec, records, running, q, point, options, state)) queue.push_back(std::move(d));
        if (queue.empty()) {
          if (++empty_refills >= 3) break;  // no new valid design left
          continue;
        }
        empty_refills = 0;
      }
    }
    Design d = space.canonical(std::move(queue.front()));
    queue.pop_front();
    if (seen.contains(d)) continue;
    if (auto reason = space.invalid_reason(d); !reason.empty()) {
      // recorded and replaced as run_search does, from the initial design's stream
      EvaluationRecord r;
      r.design = d;
      r.design_json = space.to_json(d);
      r.status = Status::invalid;
      r.error = std::move(reason);
      archive.append(r);
      seen.insert(d);
      records.push_back(std::move(r));
      if (auto n = random_new_design(space, seen, start.rng)) queue.push_front(std::move(*n));
      continue;
    }
    Reservation r;
    r.design = d;
    r.design_json = space.to_json(d);
    r.submission = next;
    r.seed = evaluation_seed(options.seed, static_cast<std::uint64_t>(next));
    r.reserved_at_s = now;
    archive.reserve(r);
    ++next;
    ++counted;
    seen.insert(d);
    running.push_back(d);
    hand_out(r, false);
  }
  tx.commit();
  if (settings.note)
    for (const auto& line : ended) settings.note(line);
  return out;
}

Told tell(const std::string& archive_path, const SearchSpec& spec, const SearchOptions& options, std::int64_t id,
          const ResultDocument& result, const AskTellSettings& settings) {
  if (options.levels.size() >= 2)
    throw core::InputError("tell: a multi-fidelity search (" + std::to_string(options.levels.size()) +
                           " fidelity levels) cannot be driven by ask/tell; run it with optimize");
  const std::size_t m = spec.objectives.size();
  if (result.ok) {
    std::vector<std::string> p;
    if (result.evaluation.means.size() != m)
      p.push_back("tell: the result has " + std::to_string(result.evaluation.means.size()) + " objective values; the search has " +
                  std::to_string(m));
    if (!result.evaluation.stderrs.empty() && result.evaluation.stderrs.size() != m)
      p.push_back("tell: the result has " + std::to_string(result.evaluation.stderrs.size()) +
                  " standard errors; allowed none or one per objective (" + std::to_string(m) + ")");
    for (double x : result.evaluation.means)
      if (!std::isfinite(x)) p.push_back("tell: an objective value is not a finite number");
    for (double se : result.evaluation.stderrs)
      if (se < 0) p.push_back("tell: a standard error is negative");
    if (!p.empty()) throw core::InputError(p);
  }
  std::vector<double> ref;
  const std::unique_ptr<Archive> held = open_for(archive_path, spec, options, settings, "tell", ref);
  Archive& archive = *held;
  const double now = now_of(settings);
  Transaction tx(archive);
  const std::vector<Reservation> reservations = archive.reservations();
  const auto it = std::find_if(reservations.begin(), reservations.end(), [&](const Reservation& r) { return r.id == id; });
  if (it == reservations.end())
    throw core::InputError("archive " + archive_path + ": tell --id " + std::to_string(id) + ": no such reservation (" +
                           (reservations.empty() ? std::string("ask has handed out none yet")
                                                 : "ask has handed out ids " + std::to_string(reservations.front().id) + " to " +
                                                       std::to_string(reservations.back().id)) +
                           ")");
  std::vector<EvaluationRecord> records = archive.load();
  if (it->told()) {
    // ended as invalid (by optimize --resume, an ask past its expiry or an earlier tell): the reason is its row's
    const auto row = std::find_if(records.begin(), records.end(), [&](const EvaluationRecord& e) { return e.id == it->evaluation_id; });
    if (row != records.end() && row->status == Status::invalid)
      throw core::InputError("archive " + archive_path + ": tell --id " + std::to_string(id) + ": this reservation " + it->design_json +
                             " was ended as invalid, never run, and takes no result: it is not a design of this search (" + row->error +
                             "; invalid row " + std::to_string(row->id) + ")");
    throw core::InputError("archive " + archive_path + ": tell --id " + std::to_string(id) +
                           ": this reservation was told already (its result is evaluation " + std::to_string(it->evaluation_id) +
                           "); a reservation takes one result, and a stored result is never replaced");
  }
  // Stored as run_search stores its own designs: canonical (a reservation written by an outside driver, or by a
  // liftopt whose space had no such condition yet, can hold another value in an inactive variable), and once: a
  // design the same as an evaluated one (DesignSpace::same) takes no second result, as the search never runs one.
  // Its active values as stored, nothing clamped: a value outside its domain is no design of the search.
  const Design design = spec.space.canonical_inactive(it->design);
  if (auto reason = spec.space.invalid_reason(design); !reason.empty()) {
    // Its result cannot be stored as the design it names, nor under the one clamping would give (no one ran
    // that). It is ended as optimize --resume and an ask past its expiry end it, so that the budget has its
    // place for a design of the search at once and a repeated tell (a job array retrying the task) is told why;
    // the result is refused all the same, so that the script that told it sees it was not stored.
    Reservation ended = *it;
    ended.design = design;
    const std::int64_t row = end_reservation_as_invalid(archive, records, ended, reason, "", now);
    tx.commit();
    throw core::InputError("archive " + archive_path + ": tell --id " + std::to_string(id) + ": reservation " + std::to_string(id) + " " +
                           it->design_json + " is not a design of this search (" + reason + "): ended as told by invalid row " +
                           std::to_string(row) + " and this result is not stored; the next ask hands out a design of the search in its place");
  }
  const auto twin = std::find_if(records.begin(), records.end(), [&](const EvaluationRecord& e) { return spec.space.same(e.design, design); });
  if (twin != records.end())
    throw core::RunError("archive " + archive_path + ": reservation " + std::to_string(id) + "'s design is stored already as evaluation " +
                         std::to_string(twin->id) + " (" + twin->design_json + "); a design takes one result, so this one is not stored");
  Told told;
  told.reservation = *it;
  EvaluationRecord& r = told.record;
  r.design = design;
  r.design_json = spec.space.to_json(design);
  r.seed = it->seed;
  // from its latest hand-out to its result: the archive's wall time of an evaluation run elsewhere
  r.wall_s = std::max(0.0, now - it->reserved_at_s);
  if (result.ok) {
    r.status = Status::ok;
    r.means = result.evaluation.means;
    r.stderrs = result.evaluation.stderrs;
    r.stderrs.resize(m, std::nan(""));
    r.extra_json = result.evaluation.extra_json;
  } else {
    r.status = Status::failed;
    r.error = result.error.empty() ? "(the simulation gave no reason)" : result.error;
  }
  archive.append(r);
  archive.mark_told(id, r.id, now);
  told.reservation.evaluation_id = r.id;
  told.reservation.told_at_s = now;
  records.push_back(r);
  if (ref.empty()) {
    ref = initial_reference_point(records, initial_design_count(spec.space, options), m);
    if (!ref.empty()) archive.set_reference_point(ref);
  }
  for (const auto& e : records) told.finished += e.status != Status::invalid;
  for (const auto& x : reservations) told.reserved += !x.told() && x.id != id;
  tx.commit();
  return told;
}

std::vector<ReservationState> open_reservations(const ArchiveContents& a, double now_s) {
  const double now = now_s > 0 ? now_s : unix_now_s();
  std::vector<ReservationState> out;
  for (const auto& r : a.reservations) {
    if (r.told()) continue;
    ReservationState s;
    s.reservation = r;
    s.expires_at_s = r.reserved_at_s + a.reservation_expiry_s;
    s.expired = s.expires_at_s <= now;
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace liftopt::optimizer
