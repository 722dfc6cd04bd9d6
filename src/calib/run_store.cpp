#include "demcal/calib/run_store.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fmt/format.h>
#include <stdexcept>
#include <utility>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "demcal/core/error.hpp"
#include "demcal/core/version.hpp"

namespace demcal::calib {

using core::InputError;
using nlohmann::json;

namespace {

constexpr const char* store_format = "demcal.run-store";
// /2 added the build: keys of /1 (no build) never match a /2 key, so a store of an older demcal is not reused.
constexpr const char* key_format = "demcal.run-key/2\n";
// Stamped into the SQLite header (PRAGMA application_id) so tools like `file` can tell the file
// apart from other SQLite databases; "DmRS" in ASCII.
constexpr int application_id = 0x446d5253;

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&t, &tm);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                     tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
}

// A prepared statement that is finalized on every path out of a function.
class Statement {
public:
  Statement(sqlite3* db, const std::string& path, const char* sql) : db_(db), path_(path) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) fail("prepare");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, const std::string& s) {
    if (sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT) != SQLITE_OK) fail("bind");
    return *this;
  }
  Statement& bind_int(int i, long long v) {
    if (sqlite3_bind_int64(stmt_, i, v) != SQLITE_OK) fail("bind");
    return *this;
  }
  Statement& bind(int i, double v) {
    if (sqlite3_bind_double(stmt_, i, v) != SQLITE_OK) fail("bind");
    return *this;
  }
  // true while a row is available; false when done.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail("step");
  }
  std::string text(int col) const {
    const auto* p = sqlite3_column_text(stmt_, col);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
             : std::string();
  }
  long long integer(int col) const { return sqlite3_column_int64(stmt_, col); }
  double real(int col) const { return sqlite3_column_double(stmt_, col); }

private:
  [[noreturn]] void fail(const char* what) const {
    throw std::runtime_error(fmt::format("run store {}: SQLite {} failed: {}", path_, what, sqlite3_errmsg(db_)));
  }
  sqlite3* db_;
  const std::string& path_;
  sqlite3_stmt* stmt_ = nullptr;
};

void exec(sqlite3* db, const std::string& path, const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errmsg(db);
    sqlite3_free(err);
    throw std::runtime_error(fmt::format("run store {}: {}", path, msg));
  }
}

std::uint64_t parse_seed(const std::string& s, const std::string& path) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size())
    throw std::runtime_error(fmt::format("run store {}: corrupt seed '{}'", path, s));
  return v;
}

json parse_stored_json(const std::string& text, const std::string& path, const std::string& key, const char* column) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw std::runtime_error(fmt::format("run store {}: row {} has corrupt {} JSON: {}", path, key, column, e.what()));
  }
}

lab::Responses parse_stored_responses(const std::string& text, const std::string& path, const std::string& key) {
  try {
    return responses_from_json(parse_stored_json(text, path, key, "responses"));
  } catch (const InputError& e) {
    throw std::runtime_error(fmt::format("run store {}: row {} has corrupt responses: {}", path, key, e.what()));
  }
}

std::string dump_strict(const json& j, const char* field) {
  try {
    return j.dump();
  } catch (const json::exception&) {
    throw InputError(field, "contains a string that is not valid UTF-8");
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Keys

std::string canonical_parameters(const core::ParameterSet& params) {
  std::vector<std::pair<std::string, double>> entries;
  entries.reserve(params.parameters.size());
  for (std::size_t i = 0; i < params.parameters.size(); ++i) {
    const auto& p = params.parameters[i];
    if (!std::isfinite(p.value))
      throw InputError(fmt::format("parameters[{}].value", i), fmt::format("{} is not a finite number", p.name));
    // -0 and +0 are the same physical input; one key for both avoids a needless rerun.
    entries.emplace_back(p.name, p.value == 0 ? 0.0 : p.value);
  }
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t i = 1; i < entries.size(); ++i)
    if (entries[i].first == entries[i - 1].first)
      throw InputError("parameters", "the name " + entries[i].first + " is given twice");
  if (!std::isfinite(params.scaling_factor)) throw InputError("scaling_factor", "must be a finite number");

  std::string out = "{\"contact_model\":" + dump_strict(json(params.contact_model), "contact_model") + ",\"parameters\":{";
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (i) out += ',';
    out += dump_strict(json(entries[i].first), "parameters");
    out += fmt::format(":{:.17g}", entries[i].second);
  }
  out += fmt::format("}},\"scaling_factor\":{:.17g}}}", params.scaling_factor);
  return out;
}

RunKey make_run_key(const std::string& test, const nlohmann::json& config, const core::ParameterSet& params,
                    const lab::RunOptions& options, const std::string& build) {
  options.validate();
  if (test.empty()) throw InputError("test", "must name a virtual test");
  if (build.empty()) throw InputError("build", "must name the demcal build (core::build_id())");
  RunKey k;
  k.build = build;
  k.test = test;
  k.config = dump_strict(config, "config");
  k.parameters = canonical_parameters(params);
  k.profile = options.profile;
  k.seed = options.seed;
  // Keys in sorted order, so the text is itself canonical JSON after the format line; the format line
  // makes keys of a future canonicalization differ instead of silently matching old rows.
  k.text = fmt::format("{}{{\"build\":{},\"config\":{},\"parameters\":{},\"profile\":{},\"seed\":{},\"test\":{}}}",
                       key_format, dump_strict(json(k.build), "build"), k.config, k.parameters, dump_strict(json(k.profile), "profile"), k.seed,
                       dump_strict(json(k.test), "test"));
  k.hash = core::content_hash(k.text);
  return k;
}

lab::Responses responses_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw InputError("responses", "must be a JSON object with 'values' and 'diagnostics'");
  lab::Responses r;
  bool have_values = false;
  for (const auto& [key, v] : j.items()) {
    if (key == "values") {
      have_values = true;
      if (!v.is_array()) throw InputError("responses.values", "must be an array of {name, value, unit}");
      for (std::size_t i = 0; i < v.size(); ++i) {
        const auto field = fmt::format("responses.values[{}]", i);
        const auto& e = v[i];
        if (!e.is_object()) throw InputError(field, "must be an object {name, value, unit}");
        lab::Response out;
        bool name = false, value = false, unit = false;
        for (const auto& [k2, x] : e.items()) {
          if (k2 == "name") {
            if (!x.is_string()) throw InputError(field + ".name", "must be a string");
            out.name = x.get<std::string>();
            name = true;
          } else if (k2 == "value") {
            if (!x.is_number() || !std::isfinite(x.get<double>()))
              throw InputError(field + ".value", "must be a finite number");
            out.value = x.get<double>();
            value = true;
          } else if (k2 == "unit") {
            if (!x.is_string()) throw InputError(field + ".unit", "must be a string");
            out.unit = x.get<std::string>();
            unit = true;
          } else {
            throw InputError(field + "." + k2, "unknown key; allowed keys: name, value, unit");
          }
        }
        if (!name) throw InputError(field + ".name", "is missing");
        if (!value) throw InputError(field + ".value", "is missing");
        if (!unit) throw InputError(field + ".unit", "is missing");
        r.values.push_back(std::move(out));
      }
    } else if (key == "diagnostics") {
      if (!v.is_object()) throw InputError("responses.diagnostics", "must be a JSON object");
      r.diagnostics = v;
    } else {
      throw InputError("responses." + key, "unknown key; allowed keys: values, diagnostics");
    }
  }
  if (!have_values) throw InputError("responses.values", "is missing");
  return r;
}

// ---------------------------------------------------------------------------------------------
// The store

namespace {

// Takes the exclusive lock of a writing store, or says who holds it. The lock file stays behind: its
// content is only a note, the flock is what counts (the kernel drops it with the process).
int lock_store(const std::string& path) {
  const std::string lock_path = path + ".lock";
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(path, fmt::format("cannot create the store's lock file {}: {}", lock_path, std::strerror(errno)));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char holder[512] = {0};
    const ssize_t n = ::pread(fd, holder, sizeof holder - 1, 0);
    ::close(fd);
    std::string who = n > 0 ? std::string(holder, static_cast<std::size_t>(n)) : std::string("another process");
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    if (err == EWOULDBLOCK)
      throw InputError(path, fmt::format("is in use by {} (lock {}): two campaigns on one store would both run every run; "
                                         "wait for it to finish, or give this one another --out or --store",
                                         who, lock_path));
    throw InputError(path, fmt::format("cannot lock {}: {}", lock_path, std::strerror(err)));
  }
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  const std::string note = fmt::format("demcal process {} on {} since {}\n", ::getpid(), host, utc_now());
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, note.data(), note.size(), 0) != static_cast<ssize_t>(note.size())) {
    ::close(fd);
    throw InputError(path, fmt::format("cannot write the store's lock file {}: {}", lock_path, std::strerror(errno)));
  }
  return fd;
}

}  // namespace

RunStore::RunStore(std::string path, Access access) : path_(std::move(path)), access_(access) {
  if (path_.empty()) throw InputError("run store", "the path must not be empty");
  if (access_ == Access::write && !in_memory()) lock_fd_ = lock_store(path_);
  try {
    open_or_create();
  } catch (...) {
    sqlite3_close_v2(db_);
    db_ = nullptr;
    if (lock_fd_ >= 0) ::close(lock_fd_);
    throw;
  }
}

RunStore::~RunStore() {
  sqlite3_close_v2(db_);
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void RunStore::open_or_create() {
  // The store's own mutex serializes use of the connection, so SQLite's per-connection mutex is not needed.
  // A reader opens read-write without create: a WAL reader writes the -shm index, never the database.
  const int mode = access_ == Access::write ? SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE : SQLITE_OPEN_READWRITE;
  const int rc = sqlite3_open_v2(path_.c_str(), &db_, mode | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK)
    throw InputError(path_, fmt::format("cannot open or create the run store: {}",
                                        db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc)));
  // Another process (a second campaign on the same store, or a reader) may hold the write lock briefly.
  sqlite3_busy_timeout(db_, 60000);

  auto not_a_store = [&](const std::string& why) {
    return InputError(path_, "is not a demcal run store: " + why);
  };

  // SQLite reads the file lazily: the first statement is where a file that is not a database shows.
  auto count_tables = [&] {
    sqlite3_stmt* s = nullptr;
    int r = sqlite3_prepare_v2(db_, "SELECT count(*) FROM sqlite_master", -1, &s, nullptr);
    if (r == SQLITE_OK) r = sqlite3_step(s);
    const long long n = r == SQLITE_ROW ? sqlite3_column_int64(s, 0) : -1;
    const std::string msg = sqlite3_errmsg(db_);
    sqlite3_finalize(s);
    if (n < 0) {
      if ((r & 0xff) == SQLITE_NOTADB || (r & 0xff) == SQLITE_CORRUPT)
        throw not_a_store("not an SQLite database (" + msg + ")");
      throw InputError(path_, "cannot read the run store: " + msg);
    }
    return n;
  };

  auto read_application_id = [&] {
    Statement app(db_, path_, "PRAGMA application_id");
    app.step();
    return app.integer(0);
  };
  auto require_our_application_id = [&] {
    if (const long long id = read_application_id(); id != application_id)
      throw not_a_store(fmt::format("an SQLite database with application_id {} (a run store has {})", id,
                                    application_id));
  };

  // An empty database with another program's application_id is that program's, not a new store.
  if (count_tables() == 0 && read_application_id() == 0) {
    if (access_ == Access::read) throw InputError(path_, "holds no run store (empty or absent)");
    // A new (absent or empty) file. WAL first, outside any transaction as SQLite requires.
    {
      Statement wal(db_, path_, "PRAGMA journal_mode=WAL");
      if (!wal.step() || wal.text(0) != (in_memory() ? "memory" : "wal"))
        throw std::runtime_error(fmt::format("run store {}: cannot switch to WAL journal mode", path_));
    }
    // IMMEDIATE takes the write lock before re-checking, so two processes creating the same new file
    // do not both create the schema.
    exec(db_, path_, "BEGIN IMMEDIATE");
    try {
      if (count_tables() == 0) {
        exec(db_, path_, fmt::format("PRAGMA application_id = {}", application_id).c_str());
        exec(db_, path_,
             "CREATE TABLE demcal_schema ("
             "  format TEXT NOT NULL, version INTEGER NOT NULL, created_at TEXT NOT NULL, demcal_version TEXT NOT NULL);"
             "CREATE TABLE runs ("
             "  key TEXT PRIMARY KEY NOT NULL,"      // RunKey::hash
             "  test TEXT NOT NULL,"
             "  config TEXT NOT NULL,"               // JSON
             "  parameters TEXT NOT NULL,"           // canonical JSON
             "  profile TEXT NOT NULL,"
             "  seed TEXT NOT NULL,"                 // decimal: a uint64 does not fit SQLite's int64
             "  responses TEXT NOT NULL,"            // JSON of lab::Responses
             "  wall_time_s REAL NOT NULL,"
             "  finished_at TEXT NOT NULL,"          // UTC ISO 8601
             "  demcal_version TEXT NOT NULL,"       // core::build_id(), the key's build
             "  executed_by TEXT NOT NULL DEFAULT '');"
             "CREATE INDEX runs_by_test ON runs(test);");
        Statement ins(db_, path_, "INSERT INTO demcal_schema VALUES (?1, ?2, ?3, ?4)");
        ins.bind(1, std::string(store_format)).bind_int(2, schema_version).bind(3, utc_now());
        ins.bind(4, core::build_id());
        ins.step();
      }
      exec(db_, path_, "COMMIT");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }

  // Validate what is there before changing anything in it: a foreign database must stay untouched.
  require_our_application_id();
  {
    Statement has(db_, path_, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name IN ('demcal_schema', 'runs')");
    has.step();
    if (has.integer(0) != 2) throw not_a_store("the tables demcal_schema and runs are missing");
  }
  auto read_schema_version = [&] {
    Statement ver(db_, path_, "SELECT format, version FROM demcal_schema");
    if (!ver.step()) throw not_a_store("its demcal_schema table is empty");
    if (ver.text(0) != store_format) throw not_a_store("its format is '" + ver.text(0) + "'");
    return ver.integer(1);
  };
  {
    const long long v = read_schema_version();
    if (v > schema_version)
      throw InputError(path_, fmt::format("has run-store schema version {}, newer than the version {} this demcal ({}) "
                                          "reads; use a newer demcal",
                                          v, schema_version, core::build_id()));
    if (v < 1) throw not_a_store(fmt::format("its schema version {} is invalid", v));
  }
  if (access_ == Access::read) return;  // a reader changes nothing: no journal switch, no migration
  // A store that cannot be written is found now, not after its first run has been computed and lost.
  if (sqlite3_exec(db_, "BEGIN IMMEDIATE; ROLLBACK;", nullptr, nullptr, nullptr) != SQLITE_OK)
    throw InputError(path_, fmt::format("cannot be written: {}", sqlite3_errmsg(db_)));
  {
    Statement wal(db_, path_, "PRAGMA journal_mode=WAL");
    if (!wal.step() || wal.text(0) != (in_memory() ? "memory" : "wal"))
      throw std::runtime_error(fmt::format("run store {}: cannot switch to WAL journal mode", path_));
  }
  if (read_schema_version() == 1) {
    // IMMEDIATE and a second look: another process opening the same store may have migrated it meanwhile.
    exec(db_, path_, "BEGIN IMMEDIATE");
    try {
      if (read_schema_version() == 1) {
        exec(db_, path_, "ALTER TABLE runs ADD COLUMN executed_by TEXT NOT NULL DEFAULT ''");
        exec(db_, path_, fmt::format("UPDATE demcal_schema SET version = {}", schema_version).c_str());
      }
      exec(db_, path_, "COMMIT");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }
  // FULL: see the class comment. It is a per-connection setting, so it is set on every open.
  exec(db_, path_, "PRAGMA synchronous=FULL");
}

std::optional<lab::Responses> RunStore::find(const RunKey& key) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, path_, "SELECT test, config, parameters, profile, seed, responses, demcal_version FROM runs WHERE key = ?1");
  s.bind(1, key.hash);
  if (!s.step()) return std::nullopt;
  if (s.text(0) != key.test || s.text(1) != key.config || s.text(2) != key.parameters || s.text(3) != key.profile ||
      parse_seed(s.text(4), path_) != key.seed || s.text(6) != key.build)
    throw std::runtime_error(fmt::format("run store {}: the row under {} was stored for other inputs (a hash "
                                         "collision); this run key cannot be used with this store",
                                         path_, key.hash));
  return parse_stored_responses(s.text(5), path_, key.hash);
}

bool RunStore::put(const RunKey& key, const lab::Responses& responses, double wall_time, const std::string& executed_by) {
  for (std::size_t i = 0; i < responses.values.size(); ++i)
    if (!std::isfinite(responses.values[i].value))
      throw InputError(fmt::format("responses.values[{}].value", i),
                       fmt::format("{} = {} is not a finite number", responses.values[i].name, responses.values[i].value));
  if (!std::isfinite(wall_time) || wall_time < 0)
    throw InputError("wall_time", fmt::format("{} must be a finite number of seconds >= 0", wall_time));
  // Diagnostics are free-form text from the tests; a stray invalid UTF-8 byte must not lose the run.
  const std::string responses_text = json(responses).dump(-1, ' ', false, json::error_handler_t::replace);

  bool inserted = false;
  {
    std::lock_guard lock(mutex_);
    // One statement in autocommit mode is one transaction: the row is there entirely or not at all.
    Statement s(db_, path_,
                "INSERT INTO runs (key, test, config, parameters, profile, seed, responses, wall_time_s, finished_at, "
                "demcal_version, executed_by) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11) ON CONFLICT(key) DO NOTHING");
    s.bind(1, key.hash).bind(2, key.test).bind(3, key.config).bind(4, key.parameters).bind(5, key.profile);
    s.bind(6, std::to_string(key.seed)).bind(7, responses_text).bind(8, wall_time).bind(9, utc_now());
    s.bind(10, key.build).bind(11, executed_by);
    s.step();
    inserted = sqlite3_changes(db_) > 0;
  }
  // An existing row must be this run's, not a colliding one: find() checks the stored inputs.
  if (!inserted) (void)find(key);
  return inserted;
}

std::size_t RunStore::count() const {
  std::lock_guard lock(mutex_);
  Statement s(db_, path_, "SELECT count(*) FROM runs");
  s.step();
  return static_cast<std::size_t>(s.integer(0));
}

std::size_t RunStore::count(const std::string& test) const {
  std::lock_guard lock(mutex_);
  Statement s(db_, path_, "SELECT count(*) FROM runs WHERE test = ?1");
  s.bind(1, test);
  s.step();
  return static_cast<std::size_t>(s.integer(0));
}

std::vector<RunRecord> RunStore::rows() const {
  std::lock_guard lock(mutex_);
  Statement s(db_, path_,
              "SELECT key, test, config, parameters, profile, seed, responses, wall_time_s, finished_at, demcal_version, executed_by "
              "FROM runs ORDER BY rowid");
  std::vector<RunRecord> out;
  while (s.step()) {
    RunRecord r;
    r.key = s.text(0);
    r.test = s.text(1);
    r.config = parse_stored_json(s.text(2), path_, r.key, "config");
    r.parameters = parse_stored_json(s.text(3), path_, r.key, "parameters");
    r.profile = s.text(4);
    r.seed = parse_seed(s.text(5), path_);
    r.responses = parse_stored_responses(s.text(6), path_, r.key);
    r.wall_time = s.real(7);
    r.finished_at = s.text(8);
    r.demcal_version = s.text(9);
    r.executed_by = s.text(10);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace demcal::calib
