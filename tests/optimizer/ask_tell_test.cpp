// Ask / tell over a search archive: reservations that never collide, expire and come back with their seed,
// mix with run_search, and refuse what cannot be right.
#include "optimizer/ask_tell.hpp"

#include <gtest/gtest.h>

#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "core/error.hpp"
#include "search_testing.hpp"

namespace opt = liftopt::optimizer;

namespace {

using opt::testing::temp_path;

opt::SearchSpec spec() {
  return {opt::DesignSpace({{"a", opt::Continuous{0, 1}, {}}, {"b", opt::Continuous{0, 1}, {}}}), {"f1", "f2"}};
}

// deterministic: the same design and seed give the same result in every test process
opt::Evaluation simple(const opt::Design& d) {
  const double a = d.values[0], b = d.values[1];
  return {{a, (1 + b) * (1 - std::sqrt(a))}, {0, 0}, ""};
}

opt::ResultDocument ok_result(const opt::Design& d) {
  opt::ResultDocument r;
  r.ok = true;
  r.evaluation = simple(d);
  return r;
}

// the shared small search with an initial design of 6, seed 7, in threads, under the evaluator's name
opt::SearchOptions quick(int budget) {
  auto o = opt::testing::quick(budget);
  o.initial_designs = 6;
  o.seed = 7;
  o.executor = opt::ExecutorKind::threads;
  o.identity["evaluator"] = "\"simple\"";
  return o;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const liftopt::core::InputError& e) {
    std::string all;
    for (const auto& p : e.problems()) all += p + "\n";
    return all;
  }
  return "(no error)";
}

}  // namespace

// Two processes asking at the same moment (released together from a barrier in shared memory), in the initial
// design and again in the GP phase: every design and every id is handed out once, and all are in the archive.
TEST(AskTell, TwoProcessesAskingAtOnceNeverGetTheSameDesign) {
  const std::string path = temp_path("race.db");
  const auto o = quick(40);
  // shared: a start flag, then per child 4 designs (2 values) + 4 ids + 4 seeds
  struct Shared {
    std::atomic<int> go;
    double values[2][4][2];
    long long ids[2][4];
    unsigned long long seeds[2][4];
    int got[2];
  };
  auto* sh = static_cast<Shared*>(mmap(nullptr, sizeof(Shared), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0));
  ASSERT_NE(sh, MAP_FAILED);
  auto round = [&](int phase) {
    new (&sh->go) std::atomic<int>(0);
    pid_t child[2];
    for (int c = 0; c < 2; ++c) {
      child[c] = fork();
      ASSERT_GE(child[c], 0);
      if (child[c] == 0) {
        while (sh->go.load() == 0) std::this_thread::yield();
        try {
          const auto p = opt::ask(path, spec(), o, 4);
          sh->got[c] = static_cast<int>(p.size());
          for (std::size_t i = 0; i < p.size(); ++i) {
            sh->values[c][i][0] = p[i].design.values[0];
            sh->values[c][i][1] = p[i].design.values[1];
            sh->ids[c][i] = p[i].id;
            sh->seeds[c][i] = p[i].seed;
          }
        } catch (...) {
          _exit(2);
        }
        _exit(0);
      }
    }
    sh->go.store(1);
    for (int c = 0; c < 2; ++c) {
      int status = 0;
      ASSERT_EQ(::waitpid(child[c], &status, 0), child[c]);
      ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "phase " << phase << ": child " << c << " failed";
      ASSERT_EQ(sh->got[c], 4) << "phase " << phase;
    }
    std::set<std::vector<double>> designs;
    std::set<long long> ids;
    std::set<unsigned long long> seeds;
    for (int c = 0; c < 2; ++c)
      for (int i = 0; i < 4; ++i) {
        designs.insert({sh->values[c][i][0], sh->values[c][i][1]});
        ids.insert(sh->ids[c][i]);
        seeds.insert(sh->seeds[c][i]);
      }
    EXPECT_EQ(designs.size(), 8u) << "phase " << phase << ": a design was handed out twice";
    EXPECT_EQ(ids.size(), 8u) << "phase " << phase;
    EXPECT_EQ(seeds.size(), 8u) << "phase " << phase;
  };
  round(0);  // 6 initial designs and 2 more
  const auto a = opt::read_archive(path);
  ASSERT_EQ(a.reservations.size(), 8u);
  for (const auto& r : a.reservations) opt::tell(path, spec(), o, r.id, ok_result(r.design));
  round(1);  // GP proposals with 8 told
  const auto b = opt::read_archive(path);
  EXPECT_EQ(b.evaluations.size(), 8u);
  EXPECT_EQ(opt::open_reservations(b).size(), 8u);
  std::set<std::vector<double>> all;
  for (const auto& e : b.evaluations) all.insert(e.design.values);
  for (const auto& r : b.reservations) all.insert(r.design.values);
  EXPECT_EQ(all.size(), 16u);
  munmap(sh, sizeof(Shared));
}

TEST(AskTell, TellRefusesAnUnknownAndAnAlreadyToldId) {
  const std::string path = temp_path("refuse.db");
  const auto o = quick(10);
  EXPECT_NE(error_of([&] { opt::tell(path, spec(), o, 1, ok_result({{0.5, 0.5}})); }).find("tell --id 1: no such reservation (ask has handed out none yet)"),
            std::string::npos);
  const auto p = opt::ask(path, spec(), o, 2);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_NE(error_of([&] { opt::tell(path, spec(), o, 9, ok_result(p[0].design)); }).find("tell --id 9: no such reservation (ask has handed out ids 1 to 2)"),
            std::string::npos);
  opt::ResultDocument failed;
  failed.error = "the solver diverged at t = 1.2 s";
  const opt::Told t = opt::tell(path, spec(), o, p[0].id, failed);
  EXPECT_EQ(t.record.status, opt::Status::failed);
  EXPECT_EQ(t.reserved, 1);
  const std::string again = error_of([&] { opt::tell(path, spec(), o, p[0].id, ok_result(p[0].design)); });
  EXPECT_NE(again.find("tell --id 1: this reservation was told already (its result is evaluation 1)"), std::string::npos) << again;
  // a result with the wrong number of objectives is refused before the archive is touched
  opt::ResultDocument short_one;
  short_one.ok = true;
  short_one.evaluation.means = {0.1};
  EXPECT_NE(error_of([&] { opt::tell(path, spec(), o, p[1].id, short_one); }).find("the result has 1 objective values; the search has 2"),
            std::string::npos);
  const auto a = opt::read_archive(path);
  ASSERT_EQ(a.evaluations.size(), 1u);
  EXPECT_EQ(a.evaluations[0].error, "the solver diverged at t = 1.2 s");
  EXPECT_EQ(a.evaluations[0].seed, p[0].seed);
}

// Driving one archive by ask/tell for the first 4 evaluations and by run_search for the rest gives the archive a
// run_search-only search gives (a deterministic evaluator): the same designs in the same order with the same
// seeds and values. Each proposal round restarts from the search seed as a resume does, so this holds while the
// switch to run_search falls in the initial design; ask/tell into the GP phase keeps the initial design, every
// seed (a function of the submission index only) and the first GP proposal after it, and never repeats a design.
TEST(AskTell, HalfAskTellHalfRunSearchIsTheSameArchiveAsRunSearchAlone) {
  const opt::Evaluator ev = [](const opt::Design& d, std::uint64_t) { return simple(d); };
  auto o = quick(14);
  o.archive_path = temp_path("alone.db");
  const auto alone = opt::run_search(spec(), ev, o).evaluations;
  ASSERT_EQ(alone.size(), 14u);

  const std::string mixed = temp_path("mixed.db");
  for (int i = 0; i < 4; ++i) {
    const auto p = opt::ask(mixed, spec(), o, 1);
    ASSERT_EQ(p.size(), 1u);
    opt::tell(mixed, spec(), o, p[0].id, ok_result(p[0].design));
  }
  auto resume = o;
  resume.archive_path = mixed;
  resume.resume = true;
  const auto both = opt::run_search(spec(), ev, resume).evaluations;
  ASSERT_EQ(both.size(), alone.size());
  for (std::size_t i = 0; i < alone.size(); ++i) {
    EXPECT_EQ(both[i].design, alone[i].design) << i;
    EXPECT_EQ(both[i].seed, alone[i].seed) << i;
    EXPECT_EQ(both[i].means, alone[i].means) << i;
  }

  // ask/tell through the initial design and 3 GP rounds, then run_search
  const std::string deep = temp_path("deep.db");
  for (int i = 0; i < 9; ++i) {
    const auto p = opt::ask(deep, spec(), o, 1);
    ASSERT_EQ(p.size(), 1u);
    EXPECT_EQ(p[0].seed, opt::evaluation_seed(o.seed, static_cast<std::uint64_t>(i)));
    opt::tell(deep, spec(), o, p[0].id, ok_result(p[0].design));
  }
  resume.archive_path = deep;
  const auto later = opt::run_search(spec(), ev, resume).evaluations;
  ASSERT_EQ(later.size(), 14u);
  std::set<std::vector<double>> distinct;
  for (std::size_t i = 0; i < later.size(); ++i) {
    distinct.insert(later[i].design.values);
    EXPECT_EQ(later[i].seed, alone[i].seed) << i;
    if (i <= 6) {  // 6 initial + the first proposal
      EXPECT_EQ(later[i].design, alone[i].design) << i;
    }
  }
  EXPECT_EQ(distinct.size(), 14u);
  EXPECT_EQ(opt::read_archive(deep).reservations.size(), 9u);
}

// A reservation never told is handed out again after its expiry, before anything new, with its design, seed and
// id; a live one is not.
TEST(AskTell, ExpiredReservationIsHandedOutAgainWithItsSeed) {
  const std::string path = temp_path("expire.db");
  const auto o = quick(20);
  const double t0 = 1.8e9;  // Unix seconds (2027)
  opt::AskTellSettings at;
  at.now_s = t0;
  const auto first = opt::ask(path, spec(), o, 2, at);
  ASSERT_EQ(first.size(), 2u);
  at.now_s = t0 + 23 * 3600.0;
  const auto second = opt::ask(path, spec(), o, 1, at);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_FALSE(second[0].handed_out_again);
  EXPECT_EQ(second[0].id, 3);
  at.now_s = t0 + 24.5 * 3600.0;  // the first two expired (24 h), the third not
  const auto third = opt::ask(path, spec(), o, 3, at);
  ASSERT_EQ(third.size(), 3u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(third[i].handed_out_again);
    EXPECT_EQ(third[i].id, first[i].id);
    EXPECT_EQ(third[i].seed, first[i].seed);
    EXPECT_EQ(third[i].design, first[i].design);
  }
  EXPECT_EQ(third[2].id, 4);
  EXPECT_FALSE(third[2].handed_out_again);
  EXPECT_EQ(third[2].seed, opt::evaluation_seed(o.seed, 3));
  // an expiry of 1 h, given once, is stored and applies to later asks too: id 3 (handed out at 23 h) is expired
  // at 24.6 h, ids 1, 2 and 4 (handed out at 24.5 h) are not
  at.expire_after_h = 1;
  at.now_s = t0 + 24.6 * 3600.0;
  const auto fourth = opt::ask(path, spec(), o, 1, at);
  ASSERT_EQ(fourth.size(), 1u);
  EXPECT_EQ(fourth[0].id, 3);
  EXPECT_TRUE(fourth[0].handed_out_again);
  opt::AskTellSettings later;
  later.now_s = t0 + 25.55 * 3600.0;  // 1.05 h after 24.5 h: ids 1, 2 and 4 expired, 3 not
  const auto fifth = opt::ask(path, spec(), o, 4, later);
  ASSERT_EQ(fifth.size(), 4u);
  EXPECT_EQ(fifth[0].id, 1);
  EXPECT_EQ(fifth[1].id, 2);
  EXPECT_EQ(fifth[2].id, 4);
  EXPECT_EQ(fifth[3].id, 5);
  EXPECT_FALSE(fifth[3].handed_out_again);
  const auto list = opt::open_reservations(opt::read_archive(path), later.now_s);
  ASSERT_EQ(list.size(), 5u);
  EXPECT_EQ(list[0].reservation.handed_out, 3);
  EXPECT_EQ(opt::read_archive(path).reservation_expiry_s, 3600.0);
}

// The budget counts told and reserved evaluations.
TEST(AskTell, BudgetCountsToldAndReservedEvaluations) {
  const std::string path = temp_path("budget.db");
  const auto o = quick(5);
  const auto p = opt::ask(path, spec(), o, 3);
  ASSERT_EQ(p.size(), 3u);
  opt::tell(path, spec(), o, p[0].id, ok_result(p[0].design));
  EXPECT_EQ(opt::ask(path, spec(), o, 10).size(), 2u);
  EXPECT_TRUE(opt::ask(path, spec(), o, 10).empty());
}

// optimize --resume on an archive with reservations: the expired ones are run first with their seeds and told,
// the live ones are never run and stay reserved for their tell, and the budget counts them.
TEST(AskTell, RunSearchRunsExpiredReservationsAndLeavesLiveOnes) {
  const std::string path = temp_path("resume.db");
  auto o = quick(12);
  const auto live = opt::ask(path, spec(), o, 1);
  opt::AskTellSettings long_ago;  // handed out 48 h ago: expired
  long_ago.now_s = opt::unix_now_s() - 48 * 3600.0;
  const auto expired = opt::ask(path, spec(), o, 2, long_ago);
  ASSERT_EQ(expired.size(), 2u);
  ASSERT_EQ(live.size(), 1u);
  std::mutex mutex;
  std::map<std::vector<double>, std::uint64_t> run;
  const opt::Evaluator ev = [&](const opt::Design& d, std::uint64_t seed) {
    std::lock_guard<std::mutex> lock(mutex);
    run[d.values] = seed;
    return simple(d);
  };
  o.archive_path = path;
  o.resume = true;
  const auto r = opt::run_search(spec(), ev, o);
  EXPECT_EQ(r.evaluations.size(), 11u);  // 12 minus the live reservation
  for (const auto& e : expired) {
    ASSERT_TRUE(run.count(e.design.values));
    EXPECT_EQ(run[e.design.values], e.seed);
  }
  EXPECT_FALSE(run.count(live[0].design.values)) << "a live reservation was run by run_search";
  const auto a = opt::read_archive(path);
  ASSERT_EQ(a.reservations.size(), 3u);
  EXPECT_FALSE(a.reservations[0].told());
  EXPECT_TRUE(a.reservations[1].told());
  EXPECT_TRUE(a.reservations[2].told());
  std::set<std::uint64_t> seeds;
  for (const auto& e : a.evaluations) seeds.insert(e.seed);
  seeds.insert(live[0].seed);
  EXPECT_EQ(seeds.size(), 12u);
  opt::tell(path, spec(), o, live[0].id, ok_result(live[0].design));
  EXPECT_EQ(opt::read_archive(path).evaluations.size(), 12u);
  EXPECT_TRUE(opt::ask(path, spec(), o, 1).empty());
}

// ask and tell wait for the lock of another process instead of being refused at once, and give up after the
// wait with the holder's process id.
TEST(AskTell, AskWaitsForTheLockAndGivesUpAfterItsWait) {
  const std::string path = temp_path("lock.db");
  const auto o = quick(10);
  ASSERT_EQ(opt::ask(path, spec(), o, 1).size(), 1u);
  {
    std::vector<double> ref;
    auto so = o;
    so.archive_path = path;
    so.resume = true;
    const auto held = opt::open_search_archive(spec(), so, ref);
    opt::AskTellSettings brief;
    brief.lock_wait_s = 0.3;
    const std::string e = error_of([&] { opt::ask(path, spec(), o, 1, brief); });
    EXPECT_NE(e.find("is in use by another liftopt for longer than 1 s (process " + std::to_string(::getpid())), std::string::npos) << e;
  }
  // released 0.3 s after a waiting ask started: it gets its design
  std::vector<double> ref;
  auto so = o;
  so.archive_path = path;
  so.resume = true;
  auto held = opt::open_search_archive(spec(), so, ref);
  std::thread release([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    held.reset();
  });
  opt::AskTellSettings patient;
  patient.lock_wait_s = 20;
  EXPECT_EQ(opt::ask(path, spec(), o, 1, patient).size(), 1u);
  release.join();
}

// A different identity (settings of the evaluator) or seed is refused listing each difference.
TEST(AskTell, AskOnAnArchiveOfOtherSettingsIsRefusedListingTheDifferences) {
  const std::string path = temp_path("identity.db");
  auto o = quick(10);
  ASSERT_EQ(opt::ask(path, spec(), o, 1).size(), 1u);
  o.identity["evaluator"] = "\"other\"";
  o.seed = 8;
  const std::string e = error_of([&] { opt::ask(path, spec(), o, 1); });
  EXPECT_NE(e.find("ask refused: these settings differ"), std::string::npos) << e;
  EXPECT_NE(e.find("evaluator: archive \"simple\", this run \"other\""), std::string::npos) << e;
  EXPECT_NE(e.find("search.seed: archive 7, this run 8"), std::string::npos) << e;
}

// A reservation whose inactive variable holds another value than the canonical one (as one written by an outside
// driver, or by a liftopt whose space had no such condition yet, can) is told as the search stores its own designs:
// canonical. A second reservation of that design, differing only in the inactive variable, is the same design
// (DesignSpace::same): its result is refused as any result for a design already evaluated is, not stored as a
// second evaluation of it.
TEST(AskTell, ToldDesignIsStoredCanonicalAndItsInactiveTwinIsTheSameDesign) {
  const opt::SearchSpec conditional{opt::DesignSpace({{"profile", opt::Categorical{{"bar", "wedge"}}, {}},
                                                      {"height", opt::Continuous{0, 1}, opt::WhenChoice{"profile", {"bar"}}},
                                                      {"speed", opt::Continuous{0, 1}, {}}}),
                                    {"f1", "f2"}};
  const opt::Design wedge{{1, 0, 0.3}};  // a wedge has no height: the canonical value is the lower bound, 0
  ASSERT_EQ(conditional.space.canonical(wedge), wedge);
  auto o = quick(10);
  o.archive_path = temp_path("inactive.db");
  std::vector<std::int64_t> ids;
  {
    std::vector<double> ref;
    const auto archive = opt::open_search_archive(conditional, o, ref);
    for (const double height : {0.75, 0.4}) {
      opt::Reservation r;
      r.design = wedge;
      r.design.values[1] = height;
      r.design_json = conditional.space.to_json(r.design);
      r.submission = static_cast<std::int64_t>(ids.size());
      r.seed = opt::evaluation_seed(o.seed, static_cast<std::uint64_t>(r.submission));
      r.reserved_at_s = opt::unix_now_s();
      archive->reserve(r);
      ids.push_back(r.id);
    }
  }
  const opt::Told told = opt::tell(o.archive_path, conditional, o, ids[0], ok_result(wedge));
  EXPECT_EQ(told.record.design.values, wedge.values);
  auto a = opt::read_archive(o.archive_path);
  ASSERT_EQ(a.evaluations.size(), 1u);
  EXPECT_EQ(a.evaluations[0].design.values, wedge.values);
  EXPECT_EQ(a.evaluations[0].design_json, conditional.space.to_json(wedge));

  std::string refused = "(no error)";
  try {
    opt::tell(o.archive_path, conditional, o, ids[1], ok_result(wedge));
  } catch (const liftopt::core::RunError& e) {
    refused = e.what();
  }
  EXPECT_NE(refused.find("reservation " + std::to_string(ids[1]) + "'s design is stored already as evaluation " +
                         std::to_string(a.evaluations[0].id)),
            std::string::npos)
      << refused;
  a = opt::read_archive(o.archive_path);
  EXPECT_EQ(a.evaluations.size(), 1u);
  ASSERT_EQ(a.reservations.size(), 2u);
  EXPECT_FALSE(a.reservations[1].told());
}

namespace {

// profile (bar, wedge), the bar's height (inactive for a wedge) and speed: a wedge's height is canonical at 0
opt::SearchSpec conditional_spec(opt::Constraint constraint = {}) {
  return {opt::DesignSpace({{"profile", opt::Categorical{{"bar", "wedge"}}, {}},
                            {"height", opt::Continuous{0, 1}, opt::WhenChoice{"profile", {"bar"}}},
                            {"speed", opt::Continuous{0, 1}, {}}},
                           std::move(constraint)),
          {"f1", "f2"}};
}

// The design as an outside driver may have written it: as the space writes it, or, for a choice index the space
// does not have, every value as a number.
std::string as_written(const opt::SearchSpec& s, const opt::Design& d) {
  try {
    return s.space.to_json(d);
  } catch (const std::out_of_range&) {
  }
  std::string j = "{";
  for (std::size_t i = 0; i < d.values.size(); ++i) j += (i ? ", \"" : "\"") + s.space.variables()[i].name + "\": " + std::to_string(d.values[i]);
  return j + "}";
}

opt::Evaluation conditional_simple(const opt::Design& d) {
  return {{d.values[2], 1 - d.values[2] + 0.5 * d.values[1] + 0.1 * d.values[0]}, {0, 0}, ""};
}

// Reserves `designs` as an outside driver (or an older liftopt) would write them: as given, not canonicalised,
// handed out at `reserved_at_s`, with submission indices from `first_submission` on. Returns their ids.
std::vector<std::int64_t> reserve_as_given(const opt::SearchSpec& s, opt::SearchOptions o, const std::vector<opt::Design>& designs,
                                           double reserved_at_s, std::int64_t first_submission) {
  o.resume = true;
  std::vector<double> ref;
  const auto archive = opt::open_search_archive(s, o, ref);
  std::vector<std::int64_t> ids;
  for (const auto& d : designs) {
    opt::Reservation r;
    r.design = d;
    r.design_json = as_written(s, d);
    r.submission = first_submission + static_cast<std::int64_t>(ids.size());
    r.seed = opt::evaluation_seed(o.seed, static_cast<std::uint64_t>(r.submission));
    r.reserved_at_s = reserved_at_s;
    archive->reserve(r);
    ids.push_back(r.id);
  }
  return ids;
}

// What a resumed run_search ran (design values -> how often) and the notes it gave.
struct Resumed {
  std::map<std::vector<double>, int> runs;
  std::vector<std::string> notes;
  opt::SearchResult result;
};

Resumed resume_search(const opt::SearchSpec& s, opt::SearchOptions o) {
  Resumed out;
  std::mutex mutex;
  const opt::Evaluator ev = [&](const opt::Design& d, std::uint64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    ++out.runs[d.values];
    return conditional_simple(d);
  };
  o.resume = true;
  o.progress = [&](const opt::Progress& p) {
    if (!p.record) out.notes.push_back(p.note);
  };
  out.result = opt::run_search(s, ev, o);
  return out;
}

const opt::Design wedge{{1, 0, 0.3}};  // canonical: a wedge has no height

}  // namespace

// An expired reservation holding a non-canonical value in an inactive variable (written by an outside driver or
// an older liftopt) is run and stored by optimize --resume as tell stores it: canonical.
TEST(AskTell, RunSearchRunsAndStoresAnExpiredReservationCanonical) {
  const auto s = conditional_spec();
  ASSERT_EQ(s.space.canonical(wedge), wedge);
  auto o = quick(8);
  o.archive_path = temp_path("resume_canonical.db");
  opt::Design stored = wedge;
  stored.values[1] = 0.75;
  const auto ids = reserve_as_given(s, o, {stored}, opt::unix_now_s() - 48 * 3600.0, 0);
  const Resumed r = resume_search(s, o);
  EXPECT_EQ(r.runs.count(stored.values), 0u) << "the evaluator was given the inactive height 0.75";
  EXPECT_EQ(r.runs.count(wedge.values) ? r.runs.at(wedge.values) : 0, 1);
  const auto a = opt::read_archive(o.archive_path);
  ASSERT_EQ(a.reservations.size(), 1u);
  ASSERT_TRUE(a.reservations[0].told());
  const auto told = std::find_if(a.evaluations.begin(), a.evaluations.end(),
                                 [&](const opt::EvaluationRecord& e) { return e.id == a.reservations[0].evaluation_id; });
  ASSERT_NE(told, a.evaluations.end());
  EXPECT_EQ(told->design.values, wedge.values);
  EXPECT_EQ(told->design_json, s.space.to_json(wedge));
  for (const auto& e : a.evaluations) EXPECT_NE(e.design.values, stored.values) << "stored non-canonical: " << e.design_json;
  EXPECT_EQ(a.reservations[0].id, ids[0]);
}

// Reservations whose design is the same as an evaluated one (one exactly its values, expired; one differing only
// in the inactive height, live) are not run again by optimize --resume: each is ended as told by that
// evaluation, with a note naming both, and the design stays stored once (the archive stays readable).
TEST(AskTell, RunSearchEndsReservationsOfAnEvaluatedDesignAsToldByThatEvaluation) {
  const auto s = conditional_spec();
  auto o = quick(8);
  o.archive_path = temp_path("resume_evaluated_twin.db");
  opt::Design first = wedge, live_twin = wedge;
  first.values[1] = 0.75;
  live_twin.values[1] = 0.4;
  const auto told_id = reserve_as_given(s, o, {first}, opt::unix_now_s(), 0);
  opt::ResultDocument result;
  result.ok = true;
  result.evaluation = conditional_simple(wedge);
  const std::int64_t evaluation = opt::tell(o.archive_path, s, o, told_id[0], result).record.id;
  const auto expired = reserve_as_given(s, o, {wedge}, opt::unix_now_s() - 48 * 3600.0, 1);
  const auto live = reserve_as_given(s, o, {live_twin}, opt::unix_now_s(), 2);

  const Resumed r = resume_search(s, o);
  EXPECT_EQ(r.runs.count(wedge.values), 0u) << "an evaluated design was run again";
  EXPECT_EQ(r.runs.count(live_twin.values), 0u);
  const auto a = opt::read_archive(o.archive_path);
  ASSERT_EQ(a.reservations.size(), 3u);
  for (const auto& res : a.reservations) {
    EXPECT_TRUE(res.told()) << "reservation " << res.id;
    EXPECT_EQ(res.evaluation_id, evaluation) << "reservation " << res.id;
  }
  int stored = 0;
  for (const auto& e : a.evaluations) stored += s.space.same(e.design, wedge);
  EXPECT_EQ(stored, 1);
  ASSERT_EQ(r.notes.size(), 2u);
  for (const auto id : {expired[0], live[0]}) {
    const std::string start = "reservation " + std::to_string(id) + " ";
    const auto note = std::find_if(r.notes.begin(), r.notes.end(), [&](const std::string& n) { return n.rfind(start, 0) == 0; });
    ASSERT_NE(note, r.notes.end()) << start;
    EXPECT_NE(note->find("is the same design as evaluation " + std::to_string(evaluation) + " (ok): ended as told by it, not run again"),
              std::string::npos)
        << *note;
  }
  // the ended reservations are not in the budget: the search ran its 8 evaluations besides the told one
  EXPECT_EQ(r.result.ok, 8);
}

// Two expired reservations that are twins of each other (they differ only in the inactive height) are run once
// by optimize --resume; both end as told by that one evaluation, the later with a note.
TEST(AskTell, RunSearchRunsTwinReservationsOnceAndEndsBothWithItsResult) {
  const auto s = conditional_spec();
  auto o = quick(8);
  o.archive_path = temp_path("resume_twins.db");
  opt::Design a_twin = wedge, b_twin = wedge;
  a_twin.values[1] = 0.75;
  b_twin.values[1] = 0.4;
  const auto ids = reserve_as_given(s, o, {a_twin, b_twin}, opt::unix_now_s() - 48 * 3600.0, 0);
  const Resumed r = resume_search(s, o);
  int wedge_runs = 0;
  for (const auto& [values, n] : r.runs) wedge_runs += s.space.same(opt::Design{values}, wedge) ? n : 0;
  EXPECT_EQ(wedge_runs, 1);
  const auto a = opt::read_archive(o.archive_path);
  ASSERT_EQ(a.reservations.size(), 2u);
  ASSERT_TRUE(a.reservations[0].told());
  ASSERT_TRUE(a.reservations[1].told());
  EXPECT_EQ(a.reservations[0].evaluation_id, a.reservations[1].evaluation_id);
  int stored = 0;
  for (const auto& e : a.evaluations) stored += s.space.same(e.design, wedge);
  EXPECT_EQ(stored, 1);
  // what waits is counted as it runs: one design, its twin ended with its result
  ASSERT_EQ(r.notes.size(), 2u);
  EXPECT_EQ(r.notes[0], "1 design handed out by liftopt ask waits for its result: 1 expired (run first, each with its seed; 1 more the "
                        "same design as it, ended with its result), 0 live (counted as running and in the budget, not run here; tell "
                        "their results after this search)");
  EXPECT_EQ(r.notes[1].rfind("reservation " + std::to_string(ids[1]) + " ", 0), 0u) << r.notes[1];
  EXPECT_NE(r.notes[1].find("is the same design as reservation " + std::to_string(ids[0]) + ", run here: ended as told by its evaluation " +
                            std::to_string(a.reservations[0].evaluation_id)),
            std::string::npos)
      << r.notes[1];
  EXPECT_EQ(r.result.ok, 8);
}

// Expired reservations that are no design of the search, once their inactive variables are canonical (a speed
// outside its domain, a profile choice the space does not have, a design its constraint refuses), are never
// given to the evaluator, neither as stored nor clamped into the space: optimize --resume ends each as told by
// an invalid row holding its reason, with a note naming the reservation, its design and the reason, and the
// evaluation told before is kept as it was. A live one is ended too: its tell would store a result the search
// cannot use. None of them counts in the budget.
TEST(AskTell, RunSearchEndsAnInvalidReservationWithItsReasonAndNeverRunsIt) {
  const auto s = conditional_spec([](const opt::Design& d) { return d.values[2] > 0.9 ? std::string("speed above 0.9 is refused") : std::string(); });
  auto o = quick(1);  // the told evaluation fills the budget: whatever runs is a reservation
  o.archive_path = temp_path("resume_invalid.db");
  const auto told_id = reserve_as_given(s, o, {wedge}, opt::unix_now_s(), 0);
  opt::ResultDocument result;
  result.ok = true;
  result.evaluation = conditional_simple(wedge);
  const opt::EvaluationRecord told = opt::tell(o.archive_path, s, o, told_id[0], result).record;
  const opt::Design too_fast{{1, 0.6, 1.5}};   // speed 1.5 on [0, 1]; the wedge's height 0.6 is inactive
  const opt::Design no_choice{{2, 0, 0.3}};    // profile choice 2 of bar, wedge
  const opt::Design refused{{0, 0.5, 0.95}};   // a bar the constraint refuses
  const opt::Design refused_live{{0, 0.2, 0.97}};
  const auto expired = reserve_as_given(s, o, {too_fast, no_choice, refused}, opt::unix_now_s() - 48 * 3600.0, 1);
  const auto live = reserve_as_given(s, o, {refused_live}, opt::unix_now_s(), 4);

  const Resumed r = resume_search(s, o);
  EXPECT_TRUE(r.runs.empty()) << "the evaluator was given " << r.runs.size() << " designs";
  const auto a = opt::read_archive(o.archive_path);
  ASSERT_EQ(a.reservations.size(), 5u);
  ASSERT_FALSE(a.evaluations.empty());
  EXPECT_EQ(a.evaluations[0].id, told.id);
  EXPECT_EQ(a.evaluations[0].design, told.design);
  EXPECT_EQ(a.evaluations[0].means, told.means);
  const std::vector<std::pair<std::int64_t, std::string>> reasons = {
      {expired[0], "design variable 'speed' is outside its domain (got 1.5; allowed 0 to 1)"},
      {expired[1], "design variable 'profile' holds no choice (got index 2; allowed 0 to 1: bar, wedge)"},
      {expired[2], "speed above 0.9 is refused"},
      {live[0], "speed above 0.9 is refused"}};
  for (const auto& [id, reason] : reasons) {
    const auto res = std::find_if(a.reservations.begin(), a.reservations.end(), [&](const opt::Reservation& x) { return x.id == id; });
    ASSERT_NE(res, a.reservations.end());
    ASSERT_TRUE(res->told()) << "reservation " << id << " left open";
    const auto row = std::find_if(a.evaluations.begin(), a.evaluations.end(), [&](const opt::EvaluationRecord& e) { return e.id == res->evaluation_id; });
    ASSERT_NE(row, a.evaluations.end()) << "reservation " << id;
    EXPECT_EQ(row->status, opt::Status::invalid) << "reservation " << id;
    EXPECT_EQ(row->error, reason);
    const std::string start = "reservation " + std::to_string(id) + " " + res->design_json + " is not a design of this search (" + reason +
                              "): ended as told by invalid row " + std::to_string(row->id) + ", never run";
    EXPECT_TRUE(std::any_of(r.notes.begin(), r.notes.end(), [&](const std::string& n) { return n == start; })) << start;
  }
  EXPECT_EQ(r.result.ok, 1);
  EXPECT_EQ(r.result.invalid, 4);
  // no reservation waits: the search says nothing of waiting ones
  for (const auto& n : r.notes) EXPECT_EQ(n.find("handed out by liftopt ask"), std::string::npos) << n;
}

namespace {

// A search that refuses a speed above 0.9, and designs that are none of it, each with the reason it is refused.
opt::SearchSpec refusing_spec() {
  return conditional_spec([](const opt::Design& d) { return d.values[2] > 0.9 ? std::string("speed above 0.9 is refused") : std::string(); });
}
struct NoDesign {
  opt::Design design;
  std::string reason;
};
const std::vector<NoDesign> no_designs = {
    {opt::Design{{1, 0.6, 1.5}}, "design variable 'speed' is outside its domain (got 1.5; allowed 0 to 1)"},  // the wedge's 0.6 is inactive
    {opt::Design{{2, 0, 0.3}}, "design variable 'profile' holds no choice (got index 2; allowed 0 to 1: bar, wedge)"},
    {opt::Design{{0, 0.5, 0.95}}, "speed above 0.9 is refused"}};
std::vector<opt::Design> designs_of(const std::vector<NoDesign>& v) {
  std::vector<opt::Design> out;
  for (const auto& x : v) out.push_back(x.design);
  return out;
}

}  // namespace

// ask meets expired reservations that are no design of the search (a speed outside its domain, a profile choice
// the space does not have, a design its constraint refuses): it does not hand them out again, neither as stored
// nor clamped into the space, but ends each as told by an invalid row holding its reason, in its transaction,
// with one line naming the reservation, its design and the reason. In their place it hands out what it would
// otherwise: the valid expired reservation again, then new designs; the ended ones are not in the budget.
TEST(AskTell, AskEndsAnExpiredInvalidReservationWithItsReasonAndHandsOutAFreshDesign) {
  const auto s = refusing_spec();
  auto o = quick(3);
  o.archive_path = temp_path("ask_invalid.db");
  const auto invalid = reserve_as_given(s, o, designs_of(no_designs), opt::unix_now_s() - 48 * 3600.0, 0);
  const auto valid = reserve_as_given(s, o, {opt::Design{{0, 0.4, 0.5}}}, opt::unix_now_s() - 48 * 3600.0, 3);
  std::vector<std::string> notes;
  opt::AskTellSettings at;
  at.note = [&](const std::string& line) { notes.push_back(line); };
  const auto p = opt::ask(o.archive_path, s, o, 5, at);
  // the budget of 3: the valid expired reservation and 2 new designs
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0].id, valid[0]);
  EXPECT_TRUE(p[0].handed_out_again);
  for (std::size_t i = 1; i < p.size(); ++i) {
    EXPECT_FALSE(p[i].handed_out_again);
    EXPECT_EQ(s.space.invalid_reason(p[i].design), "") << p[i].design_json;
    EXPECT_GT(p[i].id, valid[0]);
    EXPECT_GT(p[i].submission, 3) << "the submission index (and seed) of a reservation handed out before";
  }
  for (const auto& x : p) EXPECT_EQ(std::count(invalid.begin(), invalid.end(), x.id), 0) << "reservation " << x.id << " was handed out again";
  const auto a = opt::read_archive(o.archive_path);
  ASSERT_EQ(notes.size(), 3u);
  for (std::size_t i = 0; i < invalid.size(); ++i) {
    const auto res = std::find_if(a.reservations.begin(), a.reservations.end(), [&](const opt::Reservation& x) { return x.id == invalid[i]; });
    ASSERT_NE(res, a.reservations.end());
    ASSERT_TRUE(res->told()) << "reservation " << invalid[i] << " left open";
    EXPECT_EQ(res->handed_out, 1) << "reservation " << invalid[i] << " was handed out again";
    const auto row = std::find_if(a.evaluations.begin(), a.evaluations.end(), [&](const opt::EvaluationRecord& e) { return e.id == res->evaluation_id; });
    ASSERT_NE(row, a.evaluations.end()) << "reservation " << invalid[i];
    EXPECT_EQ(row->status, opt::Status::invalid);
    EXPECT_EQ(row->error, no_designs[i].reason);
    EXPECT_EQ(notes[i], "reservation " + std::to_string(invalid[i]) + " " + res->design_json + " is not a design of this search (" + no_designs[i].reason +
                            "): ended as told by invalid row " + std::to_string(row->id) + ", not handed out again");
  }
  // the next ask has nothing to hand out and ends nothing more
  notes.clear();
  EXPECT_TRUE(opt::ask(o.archive_path, s, o, 1, at).empty());
  EXPECT_TRUE(notes.empty());
}

// tell for a live reservation that is no design of the search (a speed outside its domain, a profile choice the
// space does not have, a design its constraint refuses) never stores its result, neither under the design it
// names nor under the one clamping gives: it ends the reservation as told by an invalid row holding the reason
// (as optimize --resume does) and refuses the result with an error naming the id, the design and the reason. A
// failed result is refused the same way. The budget has their places again: the next ask hands out new designs.
TEST(AskTell, TellOfAnInvalidReservationStoresNoResultAndEndsItWithItsReason) {
  const auto s = refusing_spec();
  auto o = quick(3);
  o.archive_path = temp_path("tell_invalid.db");
  const auto ids = reserve_as_given(s, o, designs_of(no_designs), opt::unix_now_s(), 0);
  opt::ResultDocument failed;
  failed.error = "the solver diverged at t = 1.2 s";
  for (std::size_t i = 0; i < ids.size(); ++i) {
    opt::ResultDocument result = failed;
    if (i != 1) {
      result.ok = true;
      result.evaluation = conditional_simple(s.space.canonical(no_designs[i].design));
    }
    const std::string e = error_of([&] { opt::tell(o.archive_path, s, o, ids[i], result); });
    const auto a = opt::read_archive(o.archive_path);
    const auto& res = a.reservations.at(i);
    ASSERT_EQ(res.id, ids[i]);
    ASSERT_TRUE(res.told()) << "reservation " << ids[i] << " left open";
    const auto row = std::find_if(a.evaluations.begin(), a.evaluations.end(), [&](const opt::EvaluationRecord& r) { return r.id == res.evaluation_id; });
    ASSERT_NE(row, a.evaluations.end());
    EXPECT_EQ(row->status, opt::Status::invalid);
    EXPECT_EQ(row->error, no_designs[i].reason);
    EXPECT_EQ(e, "archive " + o.archive_path + ": tell --id " + std::to_string(ids[i]) + ": reservation " + std::to_string(ids[i]) + " " +
                     res.design_json + " is not a design of this search (" + no_designs[i].reason + "): ended as told by invalid row " +
                     std::to_string(row->id) + " and this result is not stored; the next ask hands out a design of the search in its place\n");
  }
  const auto a = opt::read_archive(o.archive_path);
  for (const auto& e : a.evaluations) EXPECT_EQ(e.status, opt::Status::invalid) << "a result was stored: " << e.design_json;
  EXPECT_EQ(opt::ask(o.archive_path, s, o, 5).size(), 3u);
}

// A tell for a live reservation that optimize --resume ended as invalid (it is no design of the search) is
// refused saying so, with the reason its invalid row holds, not as "told already" with the row's evaluation id
// as though a result had been stored; so is a second tell of one that tell itself ended. Nothing is stored.
TEST(AskTell, TellOfAReservationEndedAsInvalidSaysWhyFromItsInvalidRow) {
  const auto s = refusing_spec();
  auto o = quick(2);
  o.archive_path = temp_path("tell_ended_invalid.db");
  const auto ids = reserve_as_given(s, o, designs_of(no_designs), opt::unix_now_s(), 0);
  const Resumed r = resume_search(s, o);
  ASSERT_EQ(r.result.invalid, 3);
  const auto before = opt::read_archive(o.archive_path);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto& res = before.reservations.at(i);
    ASSERT_EQ(res.id, ids[i]);
    ASSERT_TRUE(res.told());
    opt::ResultDocument result;
    result.ok = true;
    result.evaluation = conditional_simple(s.space.canonical(no_designs[i].design));
    const std::string e = error_of([&] { opt::tell(o.archive_path, s, o, ids[i], result); });
    EXPECT_EQ(e, "archive " + o.archive_path + ": tell --id " + std::to_string(ids[i]) + ": this reservation " + res.design_json +
                     " was ended as invalid, never run, and takes no result: it is not a design of this search (" + no_designs[i].reason +
                     "; invalid row " + std::to_string(res.evaluation_id) + ")\n");
    EXPECT_EQ(error_of([&] { opt::tell(o.archive_path, s, o, ids[i], result); }), e) << "a second tell is told the same";
  }
  EXPECT_EQ(opt::read_archive(o.archive_path).evaluations.size(), before.evaluations.size());
  // one tell ended itself
  const auto live = reserve_as_given(s, o, {opt::Design{{1, 0, 1.7}}}, opt::unix_now_s(), 10);
  opt::ResultDocument failed;
  failed.error = "the solver diverged at t = 1.2 s";
  EXPECT_NE(error_of([&] { opt::tell(o.archive_path, s, o, live[0], failed); }).find("is not stored"), std::string::npos);
  EXPECT_NE(error_of([&] { opt::tell(o.archive_path, s, o, live[0], failed); }).find("was ended as invalid, never run, and takes no result: it is not a "
                                                                                   "design of this search (design variable 'speed' is outside its domain (got 1.7; allowed 0 to 1); invalid row"),
            std::string::npos);
}
