#include "server/job_store.h"

#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <stdexcept>

#include "jobs/job_spec_json.h"
#include "server/service_errors.h"
#include "server/sqlite_statement.h"

namespace chute::server {

std::int64_t now_unix_ms() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

std::string state_name(v1::Job::State s) { return v1::Job::State_Name(s); }

namespace {

std::string text_col(sqlite3_stmt* s, int col) {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_blob(s, col));
  return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(s, col))) : std::string();
}

std::string new_job_id() {
  static std::mutex m;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(m);
  static const char* hex = "0123456789abcdef";
  std::string id = "j";
  std::uint64_t x = rng();
  for (int i = 0; i < 10; ++i, x >>= 4) id += hex[x & 15];
  return id;
}

std::string new_sweep_id() {
  // "sw-" and hex: never the form of a job id ("j" and hex).
  return "sw-" + new_job_id().substr(1);
}

constexpr const char* kColumns =
    "id, request_id, owner, name, state, reason, create_ms, start_ms, end_ms, spec_json, live, rowid,"
    " priority, fetch_ms, removed_ms, sweep_id";

constexpr const char* kSweepColumns = "id, request_id, owner, name, create_ms, definition";

// The same error with where it happened in front.
[[noreturn]] void rethrow_at(const std::string& where) {
  try {
    throw;
  } catch (const QueueFullError& e) {
    throw QueueFullError(where + ": " + e.what());
  }
}

}  // namespace

JobStore::JobStore(const std::string& path) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw std::runtime_error(path + ": " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  // FULL: a commit is on disk before SubmitJob answers or a state change is
  // reported. Under WAL, NORMAL survives a crash of chuted but may roll back
  // the last commits on power loss or an OS crash: jobs already accepted
  // would vanish. It costs an fsync per commit (0.5 ms here against 0.05;
  // the store commits a few times per job and once a second per running
  // job for its live figures).
  exec("PRAGMA synchronous=FULL");
  exec(
      "CREATE TABLE IF NOT EXISTS jobs ("
      " id TEXT PRIMARY KEY, request_id TEXT NOT NULL UNIQUE, owner TEXT NOT NULL,"
      " name TEXT NOT NULL, spec_json TEXT NOT NULL, state INTEGER NOT NULL,"
      " reason TEXT NOT NULL DEFAULT '', create_ms INTEGER NOT NULL,"
      " start_ms INTEGER NOT NULL DEFAULT 0, end_ms INTEGER NOT NULL DEFAULT 0,"
      " live BLOB)");
  exec("CREATE INDEX IF NOT EXISTS jobs_state ON jobs(state)");
  // Columns added since the first version; a database written by an older
  // chuted gets them with their defaults.
  std::vector<std::string> have;
  {
    Stmt q(db_, "PRAGMA table_info(jobs)");
    while (q.step()) have.push_back(q.text(1));
  }
  for (const char* column : {"priority", "fetch_ms", "removed_ms", "cancel_requested", "held"})
    if (std::find(have.begin(), have.end(), column) == have.end())
      exec((std::string("ALTER TABLE jobs ADD COLUMN ") + column + " INTEGER NOT NULL DEFAULT 0").c_str());
  exec("CREATE INDEX IF NOT EXISTS jobs_state_owner ON jobs(state, owner)");
  // Sweeps, since the version that has them: every job of an older store
  // belongs to none.
  if (std::find(have.begin(), have.end(), "sweep_id") == have.end())
    exec("ALTER TABLE jobs ADD COLUMN sweep_id TEXT NOT NULL DEFAULT ''");
  exec("CREATE INDEX IF NOT EXISTS jobs_sweep ON jobs(sweep_id)");
  // definition: the Sweep message with base_spec, axes, point_fields and
  // points (protobuf binary).
  exec(
      "CREATE TABLE IF NOT EXISTS sweeps ("
      " id TEXT PRIMARY KEY, request_id TEXT NOT NULL UNIQUE, owner TEXT NOT NULL,"
      " name TEXT NOT NULL, create_ms INTEGER NOT NULL, definition BLOB NOT NULL)");
}

JobStore::~JobStore() { sqlite3_close(db_); }

void JobStore::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "error";
    sqlite3_free(err);
    throw std::runtime_error(std::string("jobs.db: ") + msg);
  }
}

v1::Job JobStore::row_to_job(void* stmt, bool with_spec) {
  auto* s = static_cast<sqlite3_stmt*>(stmt);
  v1::Job j;
  j.set_id(text_col(s, 0));
  j.set_request_id(text_col(s, 1));
  j.set_owner(text_col(s, 2));
  j.set_name(text_col(s, 3));
  j.set_state(static_cast<v1::Job::State>(sqlite3_column_int(s, 4)));
  j.set_reason(text_col(s, 5));
  j.set_create_time_unix_ms(sqlite3_column_int64(s, 6));
  j.set_start_time_unix_ms(sqlite3_column_int64(s, 7));
  j.set_end_time_unix_ms(sqlite3_column_int64(s, 8));
  if (with_spec) *j.mutable_spec() = job::parse_job_spec_json(text_col(s, 9));
  j.mutable_live()->ParseFromString(text_col(s, 10));
  j.set_priority(sqlite3_column_int(s, 12));
  j.set_fetch_time_unix_ms(sqlite3_column_int64(s, 13));
  j.set_removed_time_unix_ms(sqlite3_column_int64(s, 14));
  j.set_sweep_id(text_col(s, 15));
  return j;
}

JobStore::Inserted JobStore::insert(const std::string& request_id, const std::string& owner,
                                    const std::string& name, const std::string& spec_json,
                                    int queue_limit, int max_queued_per_user, int priority) {
  std::lock_guard lock(mutex_);
  return insert_locked({request_id, owner, name, spec_json, priority}, queue_limit, max_queued_per_user, "");
}

JobStore::Inserted JobStore::insert_locked(const NewJob& job, int queue_limit, int max_queued_per_user,
                                           const std::string& sweep_id) {
  {
    Stmt q(db_, (std::string("SELECT ") + kColumns + " FROM jobs WHERE request_id = ?").c_str());
    q.bind(1, job.request_id);
    if (q.step()) return {row_to_job(q.get(), true), false};
  }
  {
    Stmt c(db_, "SELECT COUNT(*) FROM jobs WHERE state = ?");
    c.bind(1, std::int64_t{v1::Job::QUEUED});
    c.step();
    if (c.int64(0) >= queue_limit)
      throw QueueFullError("the queue is full: " + std::to_string(c.int64(0)) +
                           " jobs queued (--queue-limit " + std::to_string(queue_limit) + ")");
  }
  if (max_queued_per_user > 0) {
    Stmt c(db_, "SELECT COUNT(*) FROM jobs WHERE state = ? AND owner = ?");
    c.bind(1, std::int64_t{v1::Job::QUEUED}).bind(2, job.owner);
    c.step();
    if (c.int64(0) >= max_queued_per_user)
      throw QueueFullError("owner '" + job.owner + "' has " + std::to_string(c.int64(0)) +
                           " jobs queued already (--max-queued-per-user " +
                           std::to_string(max_queued_per_user) + ")");
  }
  const std::string id = new_job_id();
  Stmt ins(db_,
           "INSERT INTO jobs (id, request_id, owner, name, spec_json, state, reason, create_ms, priority, sweep_id)"
           " VALUES (?, ?, ?, ?, ?, ?, 'submitted', ?, ?, ?)");
  ins.bind(1, id).bind(2, job.request_id).bind(3, job.owner).bind(4, job.name).bind(5, job.spec_json);
  ins.bind(6, std::int64_t{v1::Job::QUEUED}).bind(7, now_unix_ms()).bind(8, std::int64_t{job.priority});
  ins.bind(9, sweep_id);
  ins.step();
  Stmt q(db_, (std::string("SELECT ") + kColumns + " FROM jobs WHERE id = ?").c_str());
  q.bind(1, id);
  q.step();
  return {row_to_job(q.get(), true), true};
}

std::vector<JobStore::Inserted> JobStore::insert_all(
    const std::vector<NewJob>& jobs, int queue_limit, int max_queued_per_user,
    const std::function<void(std::size_t, const Inserted&)>& check_existing) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  std::vector<Inserted> out;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    try {
      out.push_back(insert_locked(jobs[i], queue_limit, max_queued_per_user, ""));
    } catch (const QueueFullError&) {
      rethrow_at("jobs[" + std::to_string(i) + "]");
    }
    if (!out.back().created && check_existing) check_existing(i, out.back());
  }
  tx.commit();
  return out;
}

JobStore::InsertedSweep JobStore::insert_sweep(const std::string& request_id, const v1::Sweep& def,
                                               const std::vector<NewJob>& jobs, int queue_limit,
                                               int max_queued_per_user) {
  std::unique_lock lock(mutex_);
  {
    Stmt q(db_, "SELECT id FROM sweeps WHERE request_id = ?");
    q.bind(1, request_id);
    if (q.step()) {
      const std::string id = q.text(0);
      lock.unlock();
      return {*get_sweep(id), false};
    }
  }
  const std::string id = new_sweep_id();
  {
    Transaction tx(db_);
    v1::Sweep stored;
    *stored.mutable_base_spec() = def.base_spec();
    *stored.mutable_axes() = def.axes();
    *stored.mutable_point_fields() = def.point_fields();
    *stored.mutable_points() = def.points();
    Stmt ins(db_, "INSERT INTO sweeps (id, request_id, owner, name, create_ms, definition) VALUES (?, ?, ?, ?, ?, ?)");
    ins.bind(1, id).bind(2, request_id).bind(3, def.owner()).bind(4, def.name()).bind(5, now_unix_ms());
    ins.bind_blob(6, stored.SerializeAsString());
    ins.step();
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      try {
        NewJob job = jobs[i];
        // The sweep's own: unique, as the sweep id is.
        if (job.request_id.empty()) job.request_id = id + "/" + std::to_string(i);
        if (!insert_locked(job, queue_limit, max_queued_per_user, id).created)
          throw ConflictError("request_id '" + job.request_id + "' is a job's already");
      } catch (const QueueFullError&) {
        rethrow_at("the sweep's job " + std::to_string(i + 1) + " of " + std::to_string(jobs.size()));
      }
    }
    tx.commit();
  }
  lock.unlock();
  return {*get_sweep(id), true};
}

v1::Sweep JobStore::row_to_sweep(void* stmt, bool with_jobs) {
  auto* s = static_cast<sqlite3_stmt*>(stmt);
  v1::Sweep sweep;
  sweep.ParseFromString(text_col(s, 5));
  // A list carries no base spec, jobs or points (a sweep may have 1000 of
  // them; a page of sweeps must stay far under gRPC's message limit).
  if (!with_jobs) {
    sweep.clear_base_spec();
    sweep.clear_points();
  }
  sweep.set_id(text_col(s, 0));
  sweep.set_owner(text_col(s, 2));
  sweep.set_name(text_col(s, 3));
  sweep.set_create_time_unix_ms(sqlite3_column_int64(s, 4));
  {
    Stmt c(db_, "SELECT state, COUNT(*) FROM jobs WHERE sweep_id = ? GROUP BY state");
    c.bind(1, sweep.id());
    auto& n = *sweep.mutable_counts();
    while (c.step()) {
      const int k = static_cast<int>(c.int64(1));
      switch (static_cast<v1::Job::State>(c.int64(0))) {
        case v1::Job::QUEUED: n.set_queued(k); break;
        case v1::Job::RUNNING: n.set_running(k); break;
        case v1::Job::SUCCEEDED: n.set_succeeded(k); break;
        case v1::Job::FAILED: n.set_failed(k); break;
        case v1::Job::CANCELLED: n.set_cancelled(k); break;
        default: break;
      }
    }
  }
  if (with_jobs) {
    Stmt q(db_, (std::string("SELECT ") + kColumns + " FROM jobs WHERE sweep_id = ? ORDER BY rowid").c_str());
    q.bind(1, sweep.id());
    while (q.step()) *sweep.add_jobs() = row_to_job(q.get(), false);
  }
  return sweep;
}

std::optional<v1::Sweep> JobStore::get_sweep(const std::string& id) {
  std::lock_guard lock(mutex_);
  Stmt q(db_, (std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE id = ?").c_str());
  q.bind(1, id);
  if (!q.step()) return std::nullopt;
  return row_to_sweep(q.get(), true);
}

std::vector<v1::Sweep> JobStore::list_sweeps(const std::string& owner) {
  std::lock_guard lock(mutex_);
  std::string sql = std::string("SELECT ") + kSweepColumns + " FROM sweeps";
  if (!owner.empty()) sql += " WHERE owner = ?";
  sql += " ORDER BY rowid";
  Stmt q(db_, sql.c_str());
  if (!owner.empty()) q.bind(1, owner);
  std::vector<v1::Sweep> out;
  while (q.step()) out.push_back(row_to_sweep(q.get(), false));
  return out;
}

std::optional<v1::Job> JobStore::get(const std::string& id, bool with_spec) {
  std::lock_guard lock(mutex_);
  Stmt q(db_, (std::string("SELECT ") + kColumns + " FROM jobs WHERE id = ?").c_str());
  q.bind(1, id);
  if (!q.step()) return std::nullopt;
  return row_to_job(q.get(), with_spec);
}

std::string JobStore::spec_json(const std::string& id) {
  std::lock_guard lock(mutex_);
  Stmt q(db_, "SELECT spec_json FROM jobs WHERE id = ?");
  q.bind(1, id);
  if (!q.step()) throw NotFoundError("no job " + id);
  return q.text(0);
}

JobStore::Page JobStore::list(const std::vector<v1::Job::State>& states, const std::string& owner,
                              const std::string& page_token, int page_size, const std::string& sweep_id) {
  std::int64_t after = 0;
  if (!page_token.empty()) {
    std::size_t used = 0;
    try {
      after = std::stoll(page_token, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != page_token.size() || after < 0) throw BadRequestError("page_token: malformed");
  }
  if (page_size <= 0) page_size = 100;
  if (page_size > 1000) page_size = 1000;
  std::string sql = std::string("SELECT ") + kColumns + " FROM jobs WHERE rowid > ?";
  if (!owner.empty()) sql += " AND owner = ?";
  if (!sweep_id.empty()) sql += " AND sweep_id = ?";
  if (!states.empty()) {
    sql += " AND state IN (";
    for (std::size_t i = 0; i < states.size(); ++i) sql += i ? ",?" : "?";
    sql += ")";
  }
  sql += " ORDER BY rowid LIMIT ?";
  std::lock_guard lock(mutex_);
  Stmt q(db_, sql.c_str());
  int i = 1;
  q.bind(i++, after);
  if (!owner.empty()) q.bind(i++, owner);
  if (!sweep_id.empty()) q.bind(i++, sweep_id);
  for (auto s : states) q.bind(i++, std::int64_t{s});
  q.bind(i++, std::int64_t{page_size} + 1);
  Page page;
  std::int64_t last = 0;
  while (q.step()) {
    if (static_cast<int>(page.jobs.size()) == page_size) {
      page.next_token = std::to_string(last);
      break;
    }
    page.jobs.push_back(row_to_job(q.get(), false));
    last = q.int64(11);
  }
  return page;
}

bool JobStore::transition(const std::string& id, std::initializer_list<v1::Job::State> from,
                          v1::Job::State to, const std::string& reason, bool held) {
  std::string sql = "UPDATE jobs SET state = ?, reason = ?, held = ?";
  if (to == v1::Job::RUNNING) sql += ", start_ms = ?";
  else sql += ", end_ms = ?";  // terminal: the end time; back to QUEUED: not finished
  sql += " WHERE id = ? AND state IN (";
  for (std::size_t i = 0; i < from.size(); ++i) sql += i ? ",?" : "?";
  sql += ")";
  std::lock_guard lock(mutex_);
  Stmt u(db_, sql.c_str());
  u.bind(1, std::int64_t{to}).bind(2, reason).bind(3, std::int64_t{held && to == v1::Job::QUEUED});
  u.bind(4, (to == v1::Job::QUEUED) ? std::int64_t{0} : now_unix_ms());
  u.bind(5, id);
  int i = 6;
  for (auto s : from) u.bind(i++, std::int64_t{s});
  u.step();
  return sqlite3_changes(db_) == 1;
}

bool JobStore::extend(const std::string& id, const std::string& spec_json, const std::string& reason) {
  std::lock_guard lock(mutex_);
  Stmt u(db_,
         "UPDATE jobs SET spec_json = ?, state = ?, reason = ?, end_ms = 0, fetch_ms = 0"
         " WHERE id = ? AND state = ? AND removed_ms = 0");
  u.bind(1, spec_json).bind(2, std::int64_t{v1::Job::QUEUED}).bind(3, reason).bind(4, id);
  u.bind(5, std::int64_t{v1::Job::SUCCEEDED});
  u.step();
  return sqlite3_changes(db_) == 1;
}

namespace {
bool update_queued(sqlite3* db, const char* sql, const std::string& id, const std::string& reason) {
  Stmt u(db, sql);
  u.bind(1, reason).bind(2, id).bind(3, std::int64_t{v1::Job::QUEUED});
  u.step();
  return sqlite3_changes(db) == 1;
}
}  // namespace

bool JobStore::hold(const std::string& id, const std::string& reason) {
  std::lock_guard lock(mutex_);
  return update_queued(db_, "UPDATE jobs SET held = 1, reason = ? WHERE id = ? AND state = ? AND held = 0", id, reason);
}

bool JobStore::release(const std::string& id, const std::string& reason) {
  std::lock_guard lock(mutex_);
  return update_queued(db_, "UPDATE jobs SET held = 0, reason = ? WHERE id = ? AND state = ? AND held = 1", id, reason);
}

bool JobStore::set_wait_reason(const std::string& id, const std::string& reason) {
  std::lock_guard lock(mutex_);
  return update_queued(db_, "UPDATE jobs SET reason = ?1 WHERE id = ?2 AND state = ?3 AND held = 1 AND reason != ?1",
                       id, reason);
}

bool JobStore::request_cancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  Stmt u(db_, "UPDATE jobs SET cancel_requested = 1 WHERE id = ? AND (state = ? OR (state = ? AND held = 1))");
  u.bind(1, id).bind(2, std::int64_t{v1::Job::RUNNING}).bind(3, std::int64_t{v1::Job::QUEUED});
  u.step();
  return sqlite3_changes(db_) == 1;
}

bool JobStore::cancel_requested(const std::string& id) {
  std::lock_guard lock(mutex_);
  Stmt q(db_, "SELECT cancel_requested FROM jobs WHERE id = ?");
  q.bind(1, id);
  return q.step() && q.int64(0) != 0;
}

std::optional<std::string> JobStore::oldest_queued() {
  std::lock_guard lock(mutex_);
  Stmt q(db_, "SELECT id FROM jobs WHERE state = ? ORDER BY rowid LIMIT 1");
  q.bind(1, std::int64_t{v1::Job::QUEUED});
  if (!q.step()) return std::nullopt;
  return q.text(0);
}

std::optional<std::string> JobStore::next_queued_of(const std::string& owner) {
  std::lock_guard lock(mutex_);
  Stmt q(db_,
         "SELECT id FROM jobs WHERE state = ? AND owner = ? AND held = 0 ORDER BY priority DESC, rowid LIMIT 1");
  q.bind(1, std::int64_t{v1::Job::QUEUED}).bind(2, owner);
  if (!q.step()) return std::nullopt;
  return q.text(0);
}

namespace {
// Jobs by owner that match `where` (a condition on state and held, with the
// states written in as numbers).
std::map<std::string, int> owner_counts(sqlite3* db, const std::string& where) {
  Stmt q(db, ("SELECT owner, COUNT(*) FROM jobs WHERE " + where + " GROUP BY owner").c_str());
  std::map<std::string, int> out;
  while (q.step()) out[q.text(0)] = static_cast<int>(q.int64(1));
  return out;
}
std::string state_is(v1::Job::State s) { return "state = " + std::to_string(static_cast<int>(s)); }
}  // namespace

std::map<std::string, int> JobStore::count_by_owner(v1::Job::State state) {
  std::lock_guard lock(mutex_);
  return owner_counts(db_, state_is(state));
}

std::map<std::string, int> JobStore::count_in_queue_by_owner() {
  std::lock_guard lock(mutex_);
  return owner_counts(db_, state_is(v1::Job::QUEUED) + " AND held = 0");
}

std::map<std::string, int> JobStore::count_in_slots_by_owner() {
  std::lock_guard lock(mutex_);
  return owner_counts(db_, state_is(v1::Job::RUNNING) + " OR (" + state_is(v1::Job::QUEUED) + " AND held = 1)");
}

std::vector<std::string> JobStore::ids_held() {
  std::lock_guard lock(mutex_);
  Stmt q(db_, "SELECT id FROM jobs WHERE state = ? AND held = 1 ORDER BY rowid");
  q.bind(1, std::int64_t{v1::Job::QUEUED});
  std::vector<std::string> out;
  while (q.step()) out.push_back(q.text(0));
  return out;
}

std::map<v1::Job::State, int> JobStore::count_by_state() {
  std::lock_guard lock(mutex_);
  Stmt q(db_, "SELECT state, COUNT(*) FROM jobs GROUP BY state");
  std::map<v1::Job::State, int> out;
  while (q.step()) out[static_cast<v1::Job::State>(q.int64(0))] = static_cast<int>(q.int64(1));
  return out;
}

void JobStore::mark_fetched(const std::string& id) {
  std::lock_guard lock(mutex_);
  Stmt u(db_, "UPDATE jobs SET fetch_ms = ? WHERE id = ? AND fetch_ms = 0");
  u.bind(1, now_unix_ms()).bind(2, id);
  u.step();
}

std::vector<std::string> JobStore::due_for_removal(std::int64_t now_ms, std::int64_t after_fetch_ms,
                                                   std::int64_t unfetched_ms) {
  std::lock_guard lock(mutex_);
  Stmt q(db_,
         "SELECT id FROM jobs WHERE state IN (?, ?, ?) AND removed_ms = 0 AND"
         " ((fetch_ms > 0 AND fetch_ms <= ?) OR (fetch_ms = 0 AND end_ms <= ?)) ORDER BY rowid");
  q.bind(1, std::int64_t{v1::Job::SUCCEEDED}).bind(2, std::int64_t{v1::Job::FAILED});
  q.bind(3, std::int64_t{v1::Job::CANCELLED});
  q.bind(4, now_ms - after_fetch_ms).bind(5, now_ms - unfetched_ms);
  std::vector<std::string> ids;
  while (q.step()) ids.push_back(q.text(0));
  return ids;
}

void JobStore::mark_removed(const std::string& id) {
  std::lock_guard lock(mutex_);
  Stmt u(db_, "UPDATE jobs SET removed_ms = ? WHERE id = ?");
  u.bind(1, now_unix_ms()).bind(2, id);
  u.step();
}

std::vector<std::string> JobStore::ids_in_state(v1::Job::State state) {
  std::lock_guard lock(mutex_);
  Stmt q(db_, "SELECT id FROM jobs WHERE state = ? ORDER BY rowid");
  q.bind(1, std::int64_t{state});
  std::vector<std::string> ids;
  while (q.step()) ids.push_back(q.text(0));
  return ids;
}

int JobStore::count_in_state(v1::Job::State state) {
  std::lock_guard lock(mutex_);
  Stmt q(db_, "SELECT COUNT(*) FROM jobs WHERE state = ?");
  q.bind(1, std::int64_t{state});
  q.step();
  return static_cast<int>(q.int64(0));
}

void JobStore::set_live(const std::string& id, const v1::LiveStats& live) {
  std::lock_guard lock(mutex_);
  Stmt u(db_, "UPDATE jobs SET live = ? WHERE id = ?");
  u.bind_blob(1, live.SerializeAsString()).bind(2, id);
  u.step();
}

}  // namespace chute::server
