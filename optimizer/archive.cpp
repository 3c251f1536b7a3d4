#include "optimizer/archive.hpp"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "core/error.hpp"
#include "liftopt_build_info.hpp"

#ifndef LIFTOPT_VERSION
#define LIFTOPT_VERSION "unknown"
#endif

namespace liftopt::optimizer {

std::string liftopt_version() { return LIFTOPT_VERSION; }
std::string liftopt_commit() { return LIFTOPT_GIT_COMMIT; }
bool liftopt_modified() { return LIFTOPT_GIT_MODIFIED != 0; }
std::string liftopt_build() {
  return liftopt_version() + "+" + liftopt_commit() + (liftopt_modified() ? ".modified" : "");
}

namespace {

using nlohmann::json;

// The unique key of a design (its values at full precision).
std::string design_key(const std::vector<double>& v) {
  std::string s;
  char buf[40];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g", v[i]);
    s += (i ? " " : "") + std::string(buf);
  }
  return s;
}

// A JSON array of numbers; NaN (an unknown standard error) becomes null, which JSON has instead.
std::string json_array(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? json(x) : json(nullptr));
  return a.dump();
}

std::string text(sqlite3_stmt* st, int col) {
  const auto* t = sqlite3_column_text(st, col);
  return t ? reinterpret_cast<const char*>(t) : "";
}

std::vector<std::string> string_list(const std::string& s) {
  std::vector<std::string> out;
  const json j = json::parse(s, nullptr, false);
  if (j.is_array())
    for (const auto& x : j)
      if (x.is_string()) out.push_back(x.get<std::string>());
  return out;
}

std::string show(const std::string& json_text) { return json_text.empty() ? "(absent)" : json_text; }

const std::set<std::string> liftopt_tables = {"meta", "evaluations", "reservations", "sqlite_sequence"};

// What is at an archive path before it is opened for writing.
struct Inspection {
  enum class Kind { absent, empty, liftopt, foreign, damaged } kind = Kind::absent;
  std::string reason;  // foreign/damaged: why
  int schema = 0;      // liftopt: the stored schema version (1 when it predates the key)
  long long evaluations = 0;
};

// Looks at `path` without writing to it: the SQLite header, an integrity check, the tables and the meta.
Inspection inspect(const std::string& path) {
  namespace fs = std::filesystem;
  Inspection in;
  std::error_code ec;
  if (!fs::exists(path, ec)) return in;
  if (!fs::is_regular_file(path, ec)) return {Inspection::Kind::foreign, "not a regular file"};
  if (fs::file_size(path, ec) == 0) return {Inspection::Kind::empty, ""};
  {
    char header[16] = {};
    std::ifstream f(path, std::ios::binary);
    f.read(header, sizeof header);
    if (f.gcount() < 16 || std::memcmp(header, "SQLite format 3", 16) != 0)
      return {Inspection::Kind::foreign, "not an SQLite database"};
  }
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string what = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return {Inspection::Kind::damaged, what};
  }
  // another process's transaction (an ask, a tell, a search committing) makes SQLite busy for a moment: wait for
  // it, as read_archive does, rather than call a busy archive damaged
  sqlite3_busy_timeout(db, 10000);
  auto rows = [&](const char* sql, std::vector<std::string>& out) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) return std::string(sqlite3_errmsg(db));
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) out.push_back(text(st, 0));
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? std::string() : std::string(sqlite3_errmsg(db));
  };
  std::vector<std::string> tables, check, meta;
  std::string err = rows("SELECT name FROM sqlite_master WHERE type = 'table'", tables);
  if (err.empty()) err = rows("PRAGMA quick_check", check);
  if (err.empty() && (check.empty() || check[0] != "ok")) err = check.empty() ? "integrity check failed" : check[0];
  if (!err.empty()) {
    sqlite3_close(db);
    return {Inspection::Kind::damaged, err};
  }
  std::set<std::string> names(tables.begin(), tables.end());
  for (const auto& t : names)
    if (!liftopt_tables.count(t)) {
      sqlite3_close(db);
      return {Inspection::Kind::foreign, "it holds a table '" + t + "' that liftopt does not write"};
    }
  if (!names.count("meta") || !names.count("evaluations") ||
      !rows("SELECT value FROM meta WHERE key = 'definition'", meta).empty() || meta.empty()) {
    sqlite3_close(db);
    return {Inspection::Kind::foreign, "no liftopt search definition in it"};
  }
  in.kind = Inspection::Kind::liftopt;
  std::vector<std::string> schema, count;
  rows("SELECT value FROM meta WHERE key = 'schema_version'", schema);
  in.schema = schema.empty() ? 1 : std::atoi(schema[0].c_str());
  rows("SELECT count(*) FROM evaluations", count);
  in.evaluations = count.empty() ? 0 : std::atoll(count[0].c_str());
  sqlite3_close(db);
  return in;
}

std::string damaged_advice() {
  return "liftopt will not read or extend a damaged archive: restore a copy, or start a new search with another "
         "--archive";
}

}  // namespace

const char* status_name(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::failed: return "failed";
    case Status::invalid: return "invalid";
  }
  return "failed";
}

struct Archive::Impl {
  sqlite3* db = nullptr;
  std::string path;
  int lock_fd = -1;
  bool created = false;  // this process made the file (it removes it again if it stays empty)
  std::size_t objectives = 0, variables = 0;  // expected per row; 0: not known (nothing checked)

  void exec(const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      std::string what = err ? err : "unknown";
      sqlite3_free(err);
      throw core::RunError("archive " + path + ": " + what + " (in: " + sql + ")");
    }
  }
  sqlite3_stmt* prepare(const char* sql) const {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) {
      const int code = sqlite3_errcode(db);
      const std::string what = "archive " + path + ": " + sqlite3_errmsg(db);
      if (code == SQLITE_CORRUPT || code == SQLITE_NOTADB) throw core::InputError(what + "; " + damaged_advice());
      throw core::RunError(what);
    }
    return st;
  }
  std::string meta(const char* key) const {
    sqlite3_stmt* st = prepare("SELECT value FROM meta WHERE key = ?1");
    sqlite3_bind_text(st, 1, key, -1, SQLITE_TRANSIENT);
    std::string v;
    if (sqlite3_step(st) == SQLITE_ROW) v = text(st, 0);
    sqlite3_finalize(st);
    return v;
  }
  void set_meta(const char* key, const std::string& value) {
    sqlite3_stmt* st = prepare("INSERT OR REPLACE INTO meta(key, value) VALUES (?1, ?2)");
    sqlite3_bind_text(st, 1, key, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 2, value.c_str(), -1, SQLITE_TRANSIENT);
    const int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) throw core::RunError("archive " + path + ": " + sqlite3_errmsg(db));
  }
  void close() {
    if (db) sqlite3_close(db);
    db = nullptr;
  }

  // Takes ARCHIVE.lock (see the class comment), or throws naming the process that holds it.
  // With `wait_s` > 0 it retries for that long first (ask and tell hold the archive only for one transaction).
  void lock(double wait_s) {
    const std::string lock_path = path + ".lock";
    lock_fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_fd < 0)
      throw core::InputError("archive " + path + ": cannot create its lock file " + lock_path + " (" + std::strerror(errno) + ")");
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(std::max(0.0, wait_s));
    while (::flock(lock_fd, LOCK_EX | LOCK_NB) != 0 && std::chrono::steady_clock::now() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (::flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
      char buf[32] = {};
      const ssize_t n = ::pread(lock_fd, buf, sizeof buf - 1, 0);
      std::string pid = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
      ::close(lock_fd);
      lock_fd = -1;
      const std::string waited = wait_s > 0 ? " for longer than " + std::to_string(static_cast<long>(std::ceil(wait_s))) + " s" : "";
      throw core::InputError("archive " + path + " is in use by another liftopt" + waited + " (process " + (pid.empty() ? "unknown" : pid) +
                             ", lock " + lock_path + "): wait for it to finish, or choose another --archive");
    }
    const std::string me = std::to_string(::getpid()) + "\n";
    if (::ftruncate(lock_fd, 0) != 0 || ::pwrite(lock_fd, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size())) {
      // the lock itself holds; only the PID shown to a second process is missing
    }
  }
  void unlock() {
    if (lock_fd >= 0) ::close(lock_fd);  // closing the descriptor releases the flock
    lock_fd = -1;
  }

  void open_read_write(bool create) {
    const int flags = SQLITE_OPEN_READWRITE | (create ? SQLITE_OPEN_CREATE : 0);
    if (sqlite3_open_v2(path.c_str(), &db, flags, nullptr) != SQLITE_OK) {
      std::string what = db ? sqlite3_errmsg(db) : "out of memory";
      close();
      throw core::InputError("archive " + path + ": cannot open (" + what + ")");
    }
    sqlite3_busy_timeout(db, 10000);
    exec("PRAGMA journal_mode=WAL");
    // FULL: each finished evaluation is on disk when append() returns (NORMAL would only survive a killed
    // process, not a power cut); one fsync per evaluation is nothing next to a DEM run.
    exec("PRAGMA synchronous=FULL");
  }

  // The designs `ask` handed out (schema 3): reserved until told; seed as decimal text like evaluations.seed;
  // times in Unix seconds.
  void create_reservations() {
    exec(
        "CREATE TABLE reservations ("
        " id INTEGER PRIMARY KEY AUTOINCREMENT,"
        " design_key TEXT NOT NULL UNIQUE,"
        " design_values TEXT NOT NULL,"
        " design_json TEXT NOT NULL,"
        " seed TEXT NOT NULL,"
        " submission INTEGER NOT NULL UNIQUE,"
        " reserved_at REAL NOT NULL,"
        " handed_out INTEGER NOT NULL DEFAULT 1,"
        " state TEXT NOT NULL CHECK (state IN ('reserved', 'told')),"
        " evaluation_id INTEGER,"
        " told_at REAL)");
  }
  // Layout 4's per-row fidelity level; last among the columns, so an upgraded archive has the same table.
  bool has_level_column() const {
    sqlite3_stmt* st = prepare("SELECT count(*) FROM pragma_table_info('evaluations') WHERE name = 'level'");
    const bool yes = sqlite3_step(st) == SQLITE_ROW && sqlite3_column_int64(st, 0) > 0;
    sqlite3_finalize(st);
    return yes;
  }
  bool has_reservations_table() const {
    sqlite3_stmt* st = prepare("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'reservations'");
    const bool yes = sqlite3_step(st) == SQLITE_ROW && sqlite3_column_int64(st, 0) > 0;
    sqlite3_finalize(st);
    return yes;
  }

  void create_schema(const std::string& definition, const ArchiveOptions& o, const std::map<std::string, std::string>& identity) {
    exec("BEGIN IMMEDIATE");
    exec("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)");
    // means/stderrs/design_values: JSON arrays of numbers (null: an unknown standard error); seed: the decimal
    // 64-bit seed as text (an INTEGER column holds only signed 64-bit values).
    exec(
        "CREATE TABLE evaluations ("
        " id INTEGER PRIMARY KEY AUTOINCREMENT,"
        " design_key TEXT NOT NULL UNIQUE,"
        " design_values TEXT NOT NULL,"
        " design_json TEXT NOT NULL,"
        " status TEXT NOT NULL CHECK (status IN ('ok', 'failed', 'invalid')),"
        " means TEXT NOT NULL,"
        " stderrs TEXT NOT NULL,"
        " extra_json TEXT NOT NULL,"
        " error TEXT NOT NULL,"
        " wall_s REAL NOT NULL,"
        " seed TEXT NOT NULL,"
        " version TEXT NOT NULL,"
        " finished_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),"
        " level TEXT)");
    create_reservations();
    set_meta("schema_version", std::to_string(archive_schema_version));
    set_meta("definition", definition);
    set_meta("objectives", json(o.objectives).dump());
    set_meta("variables", json(o.variables).dump());
    if (!o.levels.empty()) set_meta("fidelity_levels", json(o.levels).dump());
    set_meta("identity", json(identity).dump(1));
    set_meta("created_by", liftopt_build());
    exec("COMMIT");
    created = true;
  }
};

Archive::Archive(const std::string& path, const std::string& definition, bool resume)
    : Archive(path, definition, [&] {
        ArchiveOptions o;
        o.resume = resume;
        return o;
      }()) {}

namespace {
// Marks an ArchiveOptions built by the definition-only constructor: its identity is not compared.
bool definition_only(const ArchiveOptions& o) { return o.identity.empty() && o.objectives.empty() && o.variables.empty(); }
}  // namespace

Archive::Archive(const std::string& path, const std::string& definition, const ArchiveOptions& o)
    : impl_(std::make_unique<Impl>()) {
  namespace fs = std::filesystem;
  auto& I = *impl_;
  I.path = path.empty() ? ":memory:" : path;
  I.objectives = o.objectives.size();
  I.variables = o.variables.size();
  std::map<std::string, std::string> identity = o.identity;
  identity["liftopt.version"] = json(liftopt_version()).dump();
  identity["liftopt.commit"] = json(liftopt_commit() + (liftopt_modified() ? "-modified" : "")).dump();
  if (I.path == ":memory:") {
    I.open_read_write(true);
    I.create_schema(definition, o, identity);
    I.created = false;
    return;
  }
  I.lock(o.lock_wait_s);
  try {
    const Inspection in = inspect(I.path);
    using K = Inspection::Kind;
    if (in.kind == K::foreign)
      throw core::InputError(I.path + ": a file of that name exists and is not a liftopt archive (" + in.reason +
                             "); liftopt leaves it untouched: choose another --archive");
    if (in.kind == K::damaged)
      throw core::InputError("archive " + I.path + " is damaged (SQLite: " + in.reason + "); " + damaged_advice());
    const bool exists = in.kind != K::absent;
    if (exists && in.kind == K::liftopt && in.schema > archive_schema_version && !(o.overwrite && !o.resume))
      throw core::InputError("archive " + I.path + " has the layout of a newer liftopt (archive schema " + std::to_string(in.schema) +
                             ", this liftopt writes " + std::to_string(archive_schema_version) +
                             "): continue or read it with the liftopt that wrote it (its meta table names it)");
    if (exists && in.kind == K::liftopt && in.schema < archive_oldest_readable_schema && !(o.overwrite && !o.resume))
      throw core::InputError("archive " + I.path + " has the layout of an older liftopt (archive schema " + std::to_string(in.schema) +
                             ", this liftopt writes " + std::to_string(archive_schema_version) +
                             "): it cannot be resumed or read by this version; read it with the liftopt that wrote it (" +
                             "its meta table names it), or start a new search with another --archive");
    if (exists && !o.resume) {
      if (!o.overwrite)
        throw core::InputError(
            "archive " + I.path + " already holds " +
            (in.kind == K::empty ? std::string("an empty file") : "a search (" + std::to_string(in.evaluations) + " evaluations)") +
            ": continue it with --resume, replace it with --overwrite, or choose another --archive");
      for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(I.path + suffix);
    }
    const bool fresh = !exists || !o.resume || in.kind == K::empty;
    if (fresh) {
      if (in.kind == K::empty) fs::remove(I.path);
      I.open_read_write(true);
      I.create_schema(definition, o, identity);
      return;
    }
    I.open_read_write(false);
    const std::string stored = I.meta("definition");
    if (stored != definition)
      throw core::InputError("archive " + I.path + " holds a different search; stored definition:\n" + stored +
                             "\nthis search:\n" + definition);
    if (!definition_only(o)) {
      std::vector<std::string> problems;
      const std::string so = I.meta("objectives"), sv = I.meta("variables");
      if (json::parse(so, nullptr, false) != json(o.objectives))
        problems.push_back("  objectives: archive " + show(so) + ", this run " + json(o.objectives).dump());
      if (json::parse(sv, nullptr, false) != json(o.variables))
        problems.push_back("  variables: archive " + show(sv) + ", this run " + json(o.variables).dump());
      // the fidelity levels name the rows: another list would put rows under the wrong level (or none)
      const std::vector<std::string> stored_levels = string_list(I.meta("fidelity_levels"));
      if (stored_levels != o.levels) {
        const std::size_t n = std::max(stored_levels.size(), o.levels.size());
        for (std::size_t i = 0; i < n; ++i) {
          const std::string a = i < stored_levels.size() ? json(stored_levels[i]).dump() : "(absent)";
          const std::string b = i < o.levels.size() ? json(o.levels[i]).dump() : "(absent)";
          if (a != b) problems.push_back("  fidelity level " + std::to_string(i) + ": archive " + a + ", this run " + b);
        }
      }
      const json held = json::parse(I.meta("identity"), nullptr, false);
      std::map<std::string, std::string> old;
      if (held.is_object())
        for (auto it = held.begin(); it != held.end(); ++it)
          if (it->is_string()) old[it.key()] = it->get<std::string>();
      std::set<std::string> keys;
      for (const auto& [k, v] : old) keys.insert(k);
      for (const auto& [k, v] : identity) keys.insert(k);
      std::vector<std::string> version_changes;
      for (const auto& k : keys) {
        const auto a = old.find(k), b = identity.find(k);
        const std::string av = a == old.end() ? "" : a->second, bv = b == identity.end() ? "" : b->second;
        if (av == bv) continue;
        const std::string line = "  " + k + ": archive " + show(av) + ", this run " + show(bv);
        (k.rfind("liftopt.", 0) == 0 ? version_changes : problems).push_back(line);
      }
      if (!problems.empty()) {
        const std::string advice = o.continuation == "--resume"
                                       ? "resume with the archive's settings, or start a new search with another --archive or --overwrite"
                                       : "use the archive's settings, or start a new search in another archive";
        problems.insert(problems.begin(), "archive " + I.path + ": " + o.continuation + " refused: these settings differ from the ones its " +
                                              "evaluations were made with (" + advice + "):");
        problems.insert(problems.end(), version_changes.begin(), version_changes.end());
        throw core::InputError(problems);
      }
      if (!version_changes.empty() && !o.allow_version_change) {
        version_changes.insert(version_changes.begin(),
                               "archive " + I.path + ": " + o.continuation + " refused: it was made by another liftopt build, whose " +
                                   "evaluations may differ from this one's; resume with the liftopt that made it, or add " +
                                   "--allow-version-change to continue anyway (each evaluation records its version):");
        throw core::InputError(version_changes);
      }
      if (!version_changes.empty()) I.set_meta("resumed_by", liftopt_build());
    } else {
      I.objectives = string_list(I.meta("objectives")).size();
      I.variables = string_list(I.meta("variables")).size();
    }
    // a version-2 archive continued gets the (empty) reservations table, a version-2 or -3 one the (NULL) level
    // column: nothing stored in it changes
    if (in.schema < archive_schema_version) {
      I.exec("BEGIN IMMEDIATE");
      if (!I.has_reservations_table()) I.create_reservations();
      if (!I.has_level_column()) I.exec("ALTER TABLE evaluations ADD COLUMN level TEXT");
      I.set_meta("schema_version", std::to_string(archive_schema_version));
      I.set_meta("upgraded_by", liftopt_build());
      I.exec("COMMIT");
    }
  } catch (...) {
    I.close();
    I.unlock();
    throw;
  }
}

Archive::~Archive() {
  if (!impl_) return;
  auto& I = *impl_;
  bool empty = false;
  if (I.db && I.created) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(I.db, "SELECT (SELECT count(*) FROM evaluations) + (SELECT count(*) FROM reservations)", -1, &st, nullptr) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
      empty = sqlite3_column_int64(st, 0) == 0;
    sqlite3_finalize(st);
  }
  I.close();
  // An archive this process created and never stored an evaluation in holds nothing worth keeping: removed
  // (under the lock, before it is released), so a run that failed at once leaves nothing in the next one's way.
  if (empty) {
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(I.path + suffix, ec);
  }
  I.unlock();
}

std::string Archive::definition() const { return impl_->meta("definition"); }
std::string Archive::meta(const std::string& key) const { return impl_->meta(key.c_str()); }
void Archive::set_meta(const std::string& key, const std::string& value) { impl_->set_meta(key.c_str(), value); }

std::vector<double> Archive::reference_point() const {
  const std::string s = impl_->meta("reference_point");
  if (s.empty()) return {};
  const json j = json::parse(s, nullptr, false);
  std::vector<double> out;
  bool good = j.is_array() && (impl_->objectives == 0 || j.size() == impl_->objectives);
  if (good)
    for (const auto& x : j) {
      good = good && x.is_number() && std::isfinite(x.get<double>());
      if (good) out.push_back(x.get<double>());
    }
  if (!good)
    throw core::InputError("archive " + impl_->path + ": meta reference_point: " + s + " is not " +
                           std::to_string(impl_->objectives) + " finite numbers; " + damaged_advice());
  return out;
}

void Archive::set_reference_point(const std::vector<double>& point) { impl_->set_meta("reference_point", json_array(point)); }

ArchiveContents read_archive(const std::string& path) {
  std::error_code ec;
  if (path.empty() || path == ":memory:" || !std::filesystem::exists(path, ec))
    throw core::InputError("archive " + path + ": no such file");
  const Inspection in = inspect(path);
  if (in.kind == Inspection::Kind::empty || in.kind == Inspection::Kind::foreign)
    throw core::InputError("archive " + path + ": not a liftopt search archive" + (in.reason.empty() ? "" : " (" + in.reason + ")"));
  if (in.kind == Inspection::Kind::damaged)
    throw core::InputError("archive " + path + " is damaged (SQLite: " + in.reason + "); " + damaged_advice());
  if (in.schema < archive_oldest_readable_schema || in.schema > archive_schema_version)
    throw core::InputError("archive " + path + " has the layout of " + (in.schema > archive_schema_version ? "a newer" : "an older") +
                           " liftopt (archive schema " + std::to_string(in.schema) + ", this liftopt reads " +
                           std::to_string(archive_oldest_readable_schema) + " to " + std::to_string(archive_schema_version) +
                           "); read it with the liftopt that wrote it");
  // read-only, no lock: the search that writes it may be running
  Archive a;
  a.impl_ = std::make_unique<Archive::Impl>();
  auto& I = *a.impl_;
  I.path = path;
  if (sqlite3_open_v2(path.c_str(), &I.db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string what = I.db ? sqlite3_errmsg(I.db) : "out of memory";
    I.close();
    throw core::InputError("archive " + path + ": cannot open (" + what + ")");
  }
  sqlite3_busy_timeout(I.db, 10000);
  ArchiveContents c;
  c.definition = I.meta("definition");
  c.objectives = string_list(I.meta("objectives"));
  c.variables = string_list(I.meta("variables"));
  c.levels = string_list(I.meta("fidelity_levels"));
  I.objectives = c.objectives.size();
  I.variables = c.variables.size();
  const json id = json::parse(I.meta("identity"), nullptr, false);
  if (id.is_object())
    for (auto it = id.begin(); it != id.end(); ++it)
      if (it->is_string()) c.identity[it.key()] = it->get<std::string>();
  // An empty list is a sweep's archive (its figures are in each row's result, not the search's objectives); a list
  // that is not one of names is damage.
  const json stored_objectives = json::parse(I.meta("objectives"), nullptr, false);
  if (!stored_objectives.is_array() || stored_objectives.size() != c.objectives.size())
    throw core::InputError("archive " + path + ": meta objectives '" + I.meta("objectives") + "' is not a list of objective names; " +
                           damaged_advice());
  c.reference_point = a.reference_point();
  c.evaluations = a.load();
  if (I.has_reservations_table()) c.reservations = a.reservations();
  c.reservation_expiry_s = a.reservation_expiry_s();
  sqlite3_stmt* st = I.prepare("SELECT key, value FROM meta ORDER BY key");
  while (sqlite3_step(st) == SQLITE_ROW) c.meta[text(st, 0)] = text(st, 1);
  sqlite3_finalize(st);
  return c;
}

std::vector<EvaluationRecord> Archive::load() const {
  const auto& I = *impl_;
  // a layout-2 or -3 archive that is only read has no level column: its rows are single-fidelity
  const std::string select = std::string("SELECT id, design_values, design_json, status, means, stderrs, extra_json, error, wall_s, seed, version, ") +
                             (I.has_level_column() ? "level" : "NULL") + " FROM evaluations ORDER BY id";
  sqlite3_stmt* st = I.prepare(select.c_str());
  std::vector<EvaluationRecord> out;
  std::string problem;
  std::int64_t bad_row = 0;
  auto numbers = [&](const std::string& column, const std::string& s, std::size_t expected, bool null_is_nan,
                     std::vector<double>& v) {
    const json j = json::parse(s, nullptr, false);
    if (!j.is_array()) {
      problem = column + " is " + (s.empty() ? "empty" : "'" + s.substr(0, 60) + "'") + ", not a JSON array of numbers";
      return false;
    }
    for (const auto& x : j) {
      if (x.is_null() && null_is_nan) {
        v.push_back(std::nan(""));
      } else if (x.is_number() && std::isfinite(x.get<double>())) {
        v.push_back(x.get<double>());
      } else {
        problem = column + " " + s.substr(0, 60) + " holds " + x.dump() + ", not a finite number";
        return false;
      }
    }
    if (expected != std::size_t(-1) && v.size() != expected) {
      problem = column + " " + s.substr(0, 60) + " has " + std::to_string(v.size()) + " values, expected " + std::to_string(expected);
      return false;
    }
    return true;
  };
  int rc;
  while (problem.empty() && (rc = sqlite3_step(st)) == SQLITE_ROW) {
    EvaluationRecord r;
    r.id = sqlite3_column_int64(st, 0);
    bad_row = r.id;
    const std::string status = text(st, 3);
    if (status == "ok") r.status = Status::ok;
    else if (status == "failed") r.status = Status::failed;
    else if (status == "invalid") r.status = Status::invalid;
    else {
      problem = "status '" + status + "' is none of ok, failed, invalid";
      break;
    }
    const std::size_t any = std::size_t(-1);
    const std::size_t m = r.status == Status::ok ? (I.objectives ? I.objectives : any) : 0;
    if (!numbers("design_values", text(st, 1), I.variables ? I.variables : any, false, r.design.values)) break;
    if (!numbers("means", text(st, 4), m, false, r.means)) break;
    if (!numbers("stderrs", text(st, 5), r.means.size(), true, r.stderrs)) break;
    for (double se : r.stderrs)
      if (se < 0) {
        problem = "stderrs " + text(st, 5) + " holds a negative standard error";
        break;
      }
    if (!problem.empty()) break;
    r.design_json = text(st, 2);
    if (!json::parse(r.design_json, nullptr, false).is_object()) {
      problem = "design_json '" + r.design_json.substr(0, 60) + "' is not a JSON object";
      break;
    }
    r.extra_json = text(st, 6);
    r.error = text(st, 7);
    r.wall_s = sqlite3_column_double(st, 8);
    if (!std::isfinite(r.wall_s) || r.wall_s < 0) {
      problem = "wall_s " + std::to_string(r.wall_s) + " is not a time";
      break;
    }
    const std::string seed = text(st, 9);
    errno = 0;
    char* end = nullptr;
    r.seed = std::strtoull(seed.c_str(), &end, 10);
    if (seed.empty() || seed[0] == '-' || *end != '\0' || errno == ERANGE) {
      problem = "seed '" + seed + "' is not a number in 0 .. 2^64-1";
      break;
    }
    r.version = text(st, 10);
    r.level = text(st, 11);
    out.push_back(std::move(r));
  }
  const int step_rc = problem.empty() ? rc : SQLITE_ROW;
  sqlite3_finalize(st);
  if (!problem.empty())
    throw core::InputError("archive " + I.path + ": row id " + std::to_string(bad_row) + ": " + problem + "; " + damaged_advice());
  if (step_rc != SQLITE_DONE) {
    const int code = sqlite3_errcode(I.db);
    const std::string what = "archive " + I.path + ": " + sqlite3_errmsg(I.db);
    if (code == SQLITE_CORRUPT || code == SQLITE_NOTADB) throw core::InputError(what + "; " + damaged_advice());
    throw core::RunError(what);
  }
  return out;
}

void Archive::append(EvaluationRecord& r) {
  r.version = liftopt_build();
  // one row per design and level: a multi-fidelity search runs a design again at a higher level (a single-
  // fidelity row's key is the design's alone, as in layouts 2 and 3)
  const std::string key = design_key(r.design.values) + (r.level.empty() ? "" : " @" + r.level);
  sqlite3_stmt* st = impl_->prepare(
      "INSERT OR IGNORE INTO evaluations (design_key, design_values, design_json, status, means, stderrs, "
      "extra_json, error, wall_s, seed, version, level) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
  const std::string values = json_array(r.design.values), means = json_array(r.means), stderrs = json_array(r.stderrs);
  const std::string seed = std::to_string(r.seed);
  sqlite3_bind_text(st, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 2, values.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 3, r.design_json.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 4, status_name(r.status), -1, SQLITE_STATIC);
  sqlite3_bind_text(st, 5, means.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 6, stderrs.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 7, r.extra_json.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 8, r.error.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_double(st, 9, r.wall_s);
  sqlite3_bind_text(st, 10, seed.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 11, r.version.c_str(), -1, SQLITE_TRANSIENT);
  if (r.level.empty()) sqlite3_bind_null(st, 12);
  else sqlite3_bind_text(st, 12, r.level.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(st);  // autocommit: one transaction per evaluation
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE) throw core::RunError("archive " + impl_->path + ": " + sqlite3_errmsg(impl_->db));
  r.id = sqlite3_changes(impl_->db) > 0 ? sqlite3_last_insert_rowid(impl_->db) : 0;
}

std::vector<Reservation> Archive::reservations() const {
  const auto& I = *impl_;
  sqlite3_stmt* st = I.prepare(
      "SELECT id, design_values, design_json, seed, submission, reserved_at, handed_out, state, evaluation_id, told_at "
      "FROM reservations ORDER BY id");
  std::vector<Reservation> out;
  std::string problem;
  std::int64_t bad_row = 0;
  while (problem.empty() && sqlite3_step(st) == SQLITE_ROW) {
    Reservation r;
    r.id = bad_row = sqlite3_column_int64(st, 0);
    const json v = json::parse(text(st, 1), nullptr, false);
    if (!v.is_array() || (I.variables && v.size() != I.variables)) {
      problem = "design_values '" + text(st, 1).substr(0, 60) + "' is not " + std::to_string(I.variables) + " numbers";
      break;
    }
    for (const auto& x : v) {
      if (!x.is_number()) problem = "design_values holds " + x.dump() + ", not a number";
      else r.design.values.push_back(x.get<double>());
    }
    r.design_json = text(st, 2);
    const std::string seed = text(st, 3);
    char* end = nullptr;
    errno = 0;
    r.seed = std::strtoull(seed.c_str(), &end, 10);
    if (seed.empty() || seed[0] == '-' || *end != '\0' || errno == ERANGE) problem = "seed '" + seed + "' is not a number in 0 .. 2^64-1";
    r.submission = sqlite3_column_int64(st, 4);
    r.reserved_at_s = sqlite3_column_double(st, 5);
    r.handed_out = sqlite3_column_int(st, 6);
    const std::string state = text(st, 7);
    r.evaluation_id = sqlite3_column_int64(st, 8);
    r.told_at_s = sqlite3_column_double(st, 9);
    if (state != "reserved" && state != "told") problem = "state '" + state + "' is neither reserved nor told";
    else if ((state == "told") != (r.evaluation_id != 0)) problem = "state '" + state + "' and evaluation_id " + std::to_string(r.evaluation_id) + " disagree";
    if (problem.empty()) out.push_back(std::move(r));
  }
  sqlite3_finalize(st);
  if (!problem.empty())
    throw core::InputError("archive " + I.path + ": reservations row id " + std::to_string(bad_row) + ": " + problem + "; " + damaged_advice());
  return out;
}

void Archive::reserve(Reservation& r) {
  auto& I = *impl_;
  sqlite3_stmt* st = I.prepare(
      "INSERT INTO reservations (design_key, design_values, design_json, seed, submission, reserved_at, handed_out, state) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, 1, 'reserved')");
  const std::string key = design_key(r.design.values), values = json_array(r.design.values), seed = std::to_string(r.seed);
  sqlite3_bind_text(st, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 2, values.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 3, r.design_json.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 4, seed.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(st, 5, r.submission);
  sqlite3_bind_double(st, 6, r.reserved_at_s);
  const int rc = sqlite3_step(st);
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE) throw core::RunError("archive " + I.path + ": cannot reserve a design: " + sqlite3_errmsg(I.db));
  r.id = sqlite3_last_insert_rowid(I.db);
  r.handed_out = 1;
}

void Archive::hand_out_again(std::int64_t id, double now_s) {
  auto& I = *impl_;
  sqlite3_stmt* st = I.prepare("UPDATE reservations SET reserved_at = ?2, handed_out = handed_out + 1 WHERE id = ?1 AND state = 'reserved'");
  sqlite3_bind_int64(st, 1, id);
  sqlite3_bind_double(st, 2, now_s);
  const int rc = sqlite3_step(st);
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE || sqlite3_changes(I.db) != 1)
    throw core::RunError("archive " + I.path + ": cannot hand out reservation " + std::to_string(id) + " again: " + sqlite3_errmsg(I.db));
}

void Archive::mark_told(std::int64_t id, std::int64_t evaluation_id, double now_s) {
  auto& I = *impl_;
  // a told reservation names its stored evaluation (id 0 is "not stored", which a read refuses as damage)
  if (evaluation_id <= 0)
    throw core::RunError("archive " + I.path + ": cannot mark reservation " + std::to_string(id) + " told: its result was not stored (a design "
                         "the same as a stored one)");
  sqlite3_stmt* st = I.prepare("UPDATE reservations SET state = 'told', evaluation_id = ?2, told_at = ?3 WHERE id = ?1 AND state = 'reserved'");
  sqlite3_bind_int64(st, 1, id);
  sqlite3_bind_int64(st, 2, evaluation_id);
  sqlite3_bind_double(st, 3, now_s);
  const int rc = sqlite3_step(st);
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE || sqlite3_changes(I.db) != 1)
    throw core::RunError("archive " + I.path + ": cannot mark reservation " + std::to_string(id) + " told: " + sqlite3_errmsg(I.db));
}

double Archive::reservation_expiry_s() const {
  const std::string s = impl_->meta("reservation_expiry_s");
  if (s.empty()) return default_reservation_expiry_s;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v) || v <= 0)
    throw core::InputError("archive " + impl_->path + ": meta reservation_expiry_s: '" + s + "' is not a positive number of seconds; " + damaged_advice());
  return v;
}

void Archive::set_reservation_expiry_s(double seconds) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", seconds);
  impl_->set_meta("reservation_expiry_s", buf);
}

void Archive::begin() { impl_->exec("BEGIN IMMEDIATE"); }
void Archive::commit() { impl_->exec("COMMIT"); }
void Archive::rollback() noexcept {
  if (impl_->db && !sqlite3_get_autocommit(impl_->db)) sqlite3_exec(impl_->db, "ROLLBACK", nullptr, nullptr, nullptr);
}

ArchiveContents read_archive_locked(const std::string& path, double lock_wait_s) {
  Archive::Impl holder;
  holder.path = path;
  holder.lock(lock_wait_s);
  try {
    ArchiveContents c = read_archive(path);
    holder.unlock();
    return c;
  } catch (...) {
    holder.unlock();
    throw;
  }
}

std::int64_t end_reservation_as_invalid(Archive& archive, std::vector<EvaluationRecord>& records, const Reservation& r,
                                        const std::string& reason, const std::string& level, double now_s) {
  const auto stored = std::find_if(records.begin(), records.end(), [&](const EvaluationRecord& e) { return e.design == r.design; });
  std::int64_t row = stored != records.end() ? stored->id : 0;
  if (row == 0) {
    EvaluationRecord e;
    e.design = r.design;
    e.design_json = r.design_json;
    e.status = Status::invalid;
    e.error = reason;
    e.level = level;
    archive.append(e);
    row = e.id;
    records.push_back(std::move(e));
  }
  archive.mark_told(r.id, row, now_s);
  return row;
}

}  // namespace liftopt::optimizer
