// liftopt.Search: a search archive driven from a notebook, one batch of designs at a time. The same archive, meta
// keys and rules as `liftopt ask` / `liftopt tell` (app/cmd_ask_tell.cpp), so the two can take turns on it.
#include "python/search.hpp"

#include <pybind11/stl.h>

#include <memory>
#include <optional>

#include "app/config.hpp"
#include "core/error.hpp"
#include "optimizer/ask_tell.hpp"
#include "python/convert.hpp"
#include "study/ask_tell_setup.hpp"
#include "study/mill_search.hpp"

namespace liftopt::python {
namespace {

namespace opt = liftopt::optimizer;

class Search {
 public:
  Search(const py::object& archive, const py::object& config, const py::object& overrides, const py::object& seed,
         double expire_after_h, double wait_s)
      : archive_(path_text(archive)), expire_after_h_(expire_after_h), wait_s_(wait_s) {
    if (!(expire_after_h >= 0)) throw core::InputError("Search: expire_after_h = " + std::to_string(expire_after_h) + " (allowed: hours >= 0; 0 keeps the stored expiry)");
    if (!(wait_s >= 0)) throw core::InputError("Search: wait_s = " + std::to_string(wait_s) + " (allowed: seconds >= 0)");
    // the overrides as the --set texts the archive stores (so `liftopt ask ARCHIVE` re-creates the same search)
    std::vector<std::string> texts;
    if (!overrides.is_none()) {
      if (config.is_none()) throw core::InputError("Search: overrides need config (the archive's own settings are used without it)");
      for (const auto& [key, value] : overrides.cast<py::dict>()) {
        const std::string k = py::str(key);
        texts.push_back(k + "=" + to_node(value, "overrides " + k).literal());
      }
    }
    const bool seed_given = !seed.is_none();
    const std::uint64_t s = seed_given ? seed.cast<std::uint64_t>() : 1;
    setup_ = study::ask_tell_setup(archive_, "Search", config.is_none() ? "" : path_text(config), texts, seed_given, s, wait_s_);
    search_ = std::make_unique<study::MillSearch>(std::make_shared<const study::SpecSource>(app::load_config_source(setup_.config, setup_.overrides)));
    warn(search_->base().warnings);
  }

  /// The next `count` designs, reserved: each the design request (study/design_request.hpp) plus its "id".
  py::list ask(int count) {
    if (count < 1) throw core::InputError("Search.ask: count = " + std::to_string(count) + " (allowed: 1 or more)");
    opt::AskTellSettings at;
    at.expire_after_h = expire_after_h_;
    at.lock_wait_s = wait_s_;
    if (setup_.from_arguments) {
      at.meta[study::ask_meta_config] = setup_.config;
      at.meta[study::ask_meta_overrides] = nlohmann::json(setup_.overrides).dump();
    }
    std::vector<opt::Proposal> proposals;
    std::vector<std::string> ended;  // warned of once the GIL is held again
    at.note = [&](const std::string& line) { ended.push_back("ask " + archive_ + ": " + line); };
    {
      py::gil_scoped_release release;  // a GP fit after the initial design
      proposals = opt::ask(archive_, search_->spec(), search_->search_options(setup_.seed), static_cast<std::size_t>(count), at);
    }
    warn(ended);
    py::list out;
    for (const auto& p : proposals) {
      nlohmann::json j = search_->request(p.design, p.seed);
      j["id"] = p.id;
      out.append(to_python(j));
    }
    return out;
  }

  /// Stores the result of reservation `id`: a result document as a dict ({"objectives": {...}} or {"error": ...}).
  py::dict tell(std::int64_t id, const py::dict& result) {
    const std::string text = py::module_::import("json").attr("dumps")(result).cast<std::string>();
    const opt::ResultDocument doc = opt::read_result_document(text, "Search.tell result", search_->spec().objectives);
    opt::AskTellSettings at;
    at.lock_wait_s = wait_s_;
    opt::Told t;
    {
      py::gil_scoped_release release;  // it may wait up to wait_s for the archive's lock
      t = opt::tell(archive_, search_->spec(), search_->search_options(setup_.seed), id, doc, at);
    }
    py::dict d;
    d["evaluation_id"] = t.record.id;
    d["status"] = opt::status_name(t.record.status);
    d["error"] = t.record.error.empty() ? py::object(py::none()) : py::object(py::str(t.record.error));
    d["finished"] = t.finished;
    d["reserved"] = t.reserved;
    return d;
  }

  /// The reservations not yet told, oldest first.
  py::list reservations() const {
    py::list out;
    for (const auto& s : opt::open_reservations(opt::read_archive_locked(archive_, wait_s_))) {
      py::dict d;
      d["id"] = s.reservation.id;
      d["submission"] = s.reservation.submission;
      d["seed"] = s.reservation.seed;
      d["design"] = to_python(nlohmann::json::parse(s.reservation.design_json, nullptr, false));
      d["handed_out"] = s.reservation.handed_out;
      d["expired"] = s.expired;
      d["expires_at_s"] = s.expires_at_s;
      out.append(d);
    }
    return out;
  }

  py::list objectives() const {
    py::list out;
    for (const auto& o : search_->objectives()) {
      py::dict d;
      d["name"] = o.name;
      d["direction"] = o.maximize ? "max" : "min";
      d["unit"] = o.unit;
      out.append(d);
    }
    return out;
  }
  std::vector<std::string> variables() const { return search_->variable_keys(); }
  std::string archive() const { return archive_; }
  std::string config() const { return setup_.config; }
  std::uint64_t seed() const { return setup_.seed; }

 private:
  std::string archive_;
  double expire_after_h_ = 0, wait_s_ = 10;
  study::AskTellSetup setup_;
  std::unique_ptr<study::MillSearch> search_;
};

}  // namespace

void register_search(py::module_& m) {
  py::class_<Search>(m, "Search", R"(A search archive driven from Python: ask() hands out designs, you simulate them, tell() stores the results.

Search(archive, config=None, overrides=None, seed=None, expire_after_h=0, wait_s=10)

The same archive, rules and stored settings as `liftopt ask` / `liftopt tell`: a new archive needs config (and
its overrides, {"section.key": value}, stored as --set texts); an existing one re-reads the config it stores and
refuses one whose settings changed. seed: the search's (default: the archive's, 1 for a new one). A design
handed out and never told is handed out again after expire_after_h hours (0: the archive's, 24 h by default).
wait_s: how long to wait for a busy archive (another ask, tell or optimize) before liftopt.InputError.)")
      .def(py::init<const py::object&, const py::object&, const py::object&, const py::object&, double, double>(), py::arg("archive"),
           py::arg("config") = py::none(), py::arg("overrides") = py::none(), py::arg("seed") = py::none(),
           py::arg("expire_after_h") = 0.0, py::arg("wait_s") = 10.0)
      .def("ask", &Search::ask, py::arg("count") = 1,
           R"(The next `count` designs, reserved in the archive: a list of design requests (dicts with design, set,
resolved_config, seed, objectives, id). Fewer (or none) when the budget (search.budget) is reached.)")
      .def("tell", &Search::tell, py::arg("id"), py::arg("result"),
           R"(Stores the result of reservation `id`: {"objectives": {"net_power": {"mean": X, "stderr": S}, ...}} in each
objective's own sense and unit, or {"error": "why"}. Returns evaluation_id, status, error, finished, reserved.
An unknown or already told id raises liftopt.InputError.)")
      .def("reservations", &Search::reservations, "The designs handed out and not yet told, oldest first.")
      .def_property_readonly("objectives", &Search::objectives, "The searched objectives: name, direction, unit.")
      .def_property_readonly("variables", &Search::variables, "The design variables' keys, in design order.")
      .def_property_readonly("archive", &Search::archive)
      .def_property_readonly("config", &Search::config, "The config the search was made from (absolute path).")
      .def_property_readonly("seed", &Search::seed);
}

}  // namespace liftopt::python
