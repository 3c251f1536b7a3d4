#include "optimizer/archive.hpp"

#include <sqlite3.h>

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/error.hpp"

#ifndef LIFTOPT_VERSION
#define LIFTOPT_VERSION "unknown"
#endif

namespace liftopt::optimizer {
namespace {

std::string join(const std::vector<double>& v) {
  std::string s;
  char buf[40];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g", v[i]);
    s += (i ? " " : "") + std::string(buf);
  }
  return s;
}

std::vector<double> split(const char* text) {
  std::vector<double> v;
  if (!text) return v;
  std::istringstream in(text);
  std::string tok;
  while (in >> tok) v.push_back(std::strtod(tok.c_str(), nullptr));
  return v;
}

Status status_from(const std::string& s) {
  if (s == "ok") return Status::ok;
  if (s == "invalid") return Status::invalid;
  return Status::failed;
}

std::string text(sqlite3_stmt* st, int col) {
  const auto* t = sqlite3_column_text(st, col);
  return t ? reinterpret_cast<const char*>(t) : "";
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
    if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK)
      throw core::RunError("archive " + path + ": " + sqlite3_errmsg(db));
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
};

Archive::Archive(const std::string& path, const std::string& definition, bool resume)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path.empty() ? ":memory:" : path;
  if (sqlite3_open(impl_->path.c_str(), &impl_->db) != SQLITE_OK) {
    std::string what = impl_->db ? sqlite3_errmsg(impl_->db) : "out of memory";
    sqlite3_close(impl_->db);
    throw core::InputError("archive " + impl_->path + ": cannot open (" + what + ")");
  }
  sqlite3_busy_timeout(impl_->db, 10000);
  impl_->exec("PRAGMA journal_mode=WAL");
  // FULL: each finished evaluation is on disk when append() returns (NORMAL would only survive a killed process,
  // not a power cut); one fsync per evaluation is nothing next to a DEM run.
  impl_->exec("PRAGMA synchronous=FULL");
  impl_->exec("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)");
  impl_->exec(
      "CREATE TABLE IF NOT EXISTS evaluations ("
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
      " seed INTEGER NOT NULL,"
      " version TEXT NOT NULL,"
      " finished_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')))");
  const std::string stored = impl_->meta("definition");
  if (stored.empty()) {
    impl_->set_meta("definition", definition);
    impl_->set_meta("created_by", LIFTOPT_VERSION);
    return;
  }
  if (!resume) {
    sqlite3_close(impl_->db);
    impl_->db = nullptr;
    throw core::InputError("archive " + impl_->path +
                           " already holds a search: resume it (--resume) or choose another archive file");
  }
  if (stored != definition) {
    sqlite3_close(impl_->db);
    impl_->db = nullptr;
    throw core::InputError("archive " + impl_->path + " holds a different search; stored definition:\n" + stored +
                           "\nthis search:\n" + definition);
  }
}

Archive::~Archive() {
  if (impl_ && impl_->db) sqlite3_close(impl_->db);
}

std::string Archive::definition() const { return impl_->meta("definition"); }
std::string Archive::meta(const std::string& key) const { return impl_->meta(key.c_str()); }
void Archive::set_meta(const std::string& key, const std::string& value) { impl_->set_meta(key.c_str(), value); }

ArchiveContents read_archive(const std::string& path) {
  std::error_code ec;
  if (path.empty() || path == ":memory:" || !std::filesystem::exists(path, ec))
    throw core::InputError("archive " + path + ": no such file");
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    throw core::InputError("archive " + path + ": cannot open");
  }
  sqlite3_stmt* st = nullptr;
  std::string definition;
  if (sqlite3_prepare_v2(db, "SELECT value FROM meta WHERE key = 'definition'", -1, &st, nullptr) == SQLITE_OK &&
      sqlite3_step(st) == SQLITE_ROW)
    definition = text(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(db);
  if (definition.empty()) throw core::InputError("archive " + path + ": not a liftopt search archive");
  Archive a(path, definition, true);
  ArchiveContents c;
  c.definition = definition;
  auto lines = [](const std::string& s) {
    std::vector<std::string> v;
    std::istringstream in(s);
    for (std::string l; std::getline(in, l);)
      if (!l.empty()) v.push_back(l);
    return v;
  };
  c.objectives = lines(a.meta("objectives"));
  c.variables = lines(a.meta("variables"));
  c.evaluations = a.load();
  return c;
}

std::vector<EvaluationRecord> Archive::load() const {
  sqlite3_stmt* st = impl_->prepare(
      "SELECT id, design_values, design_json, status, means, stderrs, extra_json, error, wall_s, seed, version "
      "FROM evaluations ORDER BY id");
  std::vector<EvaluationRecord> out;
  while (sqlite3_step(st) == SQLITE_ROW) {
    EvaluationRecord r;
    r.id = sqlite3_column_int64(st, 0);
    r.design.values = split(reinterpret_cast<const char*>(sqlite3_column_text(st, 1)));
    r.design_json = text(st, 2);
    r.status = status_from(text(st, 3));
    r.means = split(reinterpret_cast<const char*>(sqlite3_column_text(st, 4)));
    r.stderrs = split(reinterpret_cast<const char*>(sqlite3_column_text(st, 5)));
    r.extra_json = text(st, 6);
    r.error = text(st, 7);
    r.wall_s = sqlite3_column_double(st, 8);
    r.seed = static_cast<std::uint64_t>(sqlite3_column_int64(st, 9));
    r.version = text(st, 10);
    out.push_back(std::move(r));
  }
  sqlite3_finalize(st);
  return out;
}

void Archive::append(EvaluationRecord& r) {
  r.version = LIFTOPT_VERSION;
  std::string key = join(r.design.values);
  sqlite3_stmt* st = impl_->prepare(
      "INSERT OR IGNORE INTO evaluations (design_key, design_values, design_json, status, means, stderrs, "
      "extra_json, error, wall_s, seed, version) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)");
  const std::string means = join(r.means), stderrs = join(r.stderrs);
  sqlite3_bind_text(st, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 2, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 3, r.design_json.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 4, status_name(r.status), -1, SQLITE_STATIC);
  sqlite3_bind_text(st, 5, means.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 6, stderrs.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 7, r.extra_json.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 8, r.error.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_double(st, 9, r.wall_s);
  sqlite3_bind_int64(st, 10, static_cast<sqlite3_int64>(r.seed));
  sqlite3_bind_text(st, 11, r.version.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(st);  // autocommit: one transaction per evaluation
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE) throw core::RunError("archive " + impl_->path + ": " + sqlite3_errmsg(impl_->db));
  r.id = sqlite3_last_insert_rowid(impl_->db);
}

}  // namespace liftopt::optimizer
