#include "pretouch/experiment/results_store.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

namespace fs = std::filesystem;

namespace pretouch {

constexpr int kSchemaVersion = 1;

// The schema, documented in docs/experiments.md. Times are the columns ending in _s (besides
// the probe's travel, which is a length); everything else repeats exactly for the same
// experiment and seed.
constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS run(
  id INTEGER PRIMARY KEY, started_at TEXT, command_line TEXT, git_describe TEXT, host TEXT,
  framework_version TEXT, shard TEXT, jobs INTEGER, wall_s REAL, trials_run INTEGER);
CREATE TABLE IF NOT EXISTS variant(
  name TEXT PRIMARY KEY, position INTEGER, config_file TEXT, overrides TEXT, config_hash TEXT,
  plugins TEXT);
CREATE TABLE IF NOT EXISTS scene(
  name TEXT PRIMARY KEY, position INTEGER, file TEXT, scene_hash TEXT, trials INTEGER,
  reference_source TEXT, reference_trials INTEGER, reference_successes INTEGER,
  reference_probes_per_grasp REAL);
CREATE TABLE IF NOT EXISTS trial(
  variant TEXT NOT NULL, scene TEXT NOT NULL, trial INTEGER NOT NULL, seed INTEGER NOT NULL,
  outcome TEXT NOT NULL, reason TEXT, probes INTEGER, iterations INTEGER, disturbances INTEGER,
  grasp_executed INTEGER, judge_success INTEGER, judge_disturbed INTEGER, judge_reason TEXT,
  frame_returns INTEGER, cells_after_depth INTEGER, cells_after_priors INTEGER, run INTEGER,
  elapsed_s REAL, wall_s REAL, capture_s REAL, integrate_s REAL, segment_s REAL, priors_s REAL,
  plan_s REAL, stability_s REAL, motion_s REAL, probe_s REAL, grasp_s REAL,
  PRIMARY KEY(variant, scene, trial));
CREATE TABLE IF NOT EXISTS iteration(
  variant TEXT NOT NULL, scene TEXT NOT NULL, trial INTEGER NOT NULL, iteration INTEGER NOT NULL,
  cloud_points INTEGER, cloud_mass REAL, candidates INTEGER, rejected INTEGER,
  has_candidate INTEGER, family TEXT, score REAL, opening_m REAL, s_left REAL, s_right REAL,
  probes INTEGER, plan_s REAL, stability_s REAL, motion_s REAL, probe_s REAL, grasp_s REAL,
  PRIMARY KEY(variant, scene, trial, iteration));
CREATE TABLE IF NOT EXISTS probe(
  variant TEXT NOT NULL, scene TEXT NOT NULL, trial INTEGER NOT NULL, iteration INTEGER NOT NULL,
  k INTEGER NOT NULL, finger TEXT, skipped TEXT, why TEXT, target_x_m REAL, target_y_m REAL,
  target_z_m REAL, travel_m REAL, travelled_m REAL, detected INTEGER, detection_x_m REAL,
  detection_y_m REAL, detection_z_m REAL, disturbed INTEGER, measurements INTEGER,
  nearest_estimate_m REAL, cells_updated INTEGER,
  PRIMARY KEY(variant, scene, trial, iteration, k));
CREATE TABLE IF NOT EXISTS verdict(
  variant TEXT NOT NULL, scene TEXT NOT NULL, trial INTEGER NOT NULL, judge TEXT NOT NULL,
  position INTEGER, success INTEGER, reason TEXT, numbers TEXT,
  PRIMARY KEY(variant, scene, trial, judge));
)sql";

namespace {

/// One prepared statement; binds by position from 1, steps, resets on destruction.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql, const std::string& path) : db_(db), path_(path) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK)
      throw Error(path + ": " + sqlite3_errmsg(db) + " (in: " + std::string(sql).substr(0, 60) +
                  ")");
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind(int i, const char* v) { return bind(i, std::string(v)); }
  Stmt& bind(int i, double v) {
    if (std::isfinite(v))
      sqlite3_bind_double(s_, i, v);
    else
      sqlite3_bind_null(s_, i);
    return *this;
  }
  Stmt& bind(int i, std::int64_t v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Stmt& bind(int i, unsigned long v) { return bind(i, static_cast<std::int64_t>(v)); }
  Stmt& bind(int i, bool v) { return bind(i, static_cast<std::int64_t>(v ? 1 : 0)); }
  Stmt& bind(int i, unsigned long long v) { return bind(i, static_cast<std::int64_t>(v)); }
  /// Binds the next parameter (1, 2, ... since the last run()).
  template <class T>
  Stmt& add(const T& v) {
    return bind(++next_, v);
  }

  /// Steps once; true while a row is available.
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw Error(path_ + ": " + sqlite3_errmsg(db_));
  }
  void run() {
    step();
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
    next_ = 0;
  }
  std::string text(int col) const {
    const auto* t = sqlite3_column_text(s_, col);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  double real(int col) const { return sqlite3_column_double(s_, col); }
  std::int64_t integer(int col) const { return sqlite3_column_int64(s_, col); }
  int columns() const { return sqlite3_column_count(s_); }
  /// A column as text whatever its type (NULL as "~"), for fingerprints.
  std::string any(int col) const {
    if (sqlite3_column_type(s_, col) == SQLITE_NULL) return "~";
    if (sqlite3_column_type(s_, col) == SQLITE_FLOAT) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.17g", real(col));
      return buf;
    }
    return text(col);
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
  std::string path_;
  int next_ = 0;
};

/// A verdict's numbers as one text: "name=value" pairs separated by spaces, each value with
/// enough digits to round-trip.
std::string numbersText(const std::vector<std::pair<std::string, double>>& numbers) {
  std::string o;
  for (const auto& [name, value] : numbers) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", value);
    o += (o.empty() ? "" : " ") + name + "=" + b;
  }
  return o;
}

/// Whether `name` ("verdict", or "src.verdict" of an attached file) is a table: a file an older
/// pretouch wrote has no verdict table.
bool hasTable(sqlite3* db, const std::string& name, const std::string& path) {
  const auto dot = name.find('.');
  const std::string schema = dot == std::string::npos ? "main" : name.substr(0, dot);
  const std::string table = dot == std::string::npos ? name : name.substr(dot + 1);
  const std::string sql =
      "SELECT count(*) FROM " + schema + ".sqlite_master WHERE type = 'table' AND name = ?";
  Stmt s(db, sql.c_str(), path);
  s.bind(1, table);
  return s.step() && s.integer(0) > 0;
}

}  // namespace

struct ResultsStore::Db {
  sqlite3* db = nullptr;
  std::string path;
  ~Db() {
    if (db) sqlite3_close(db);
  }
  void exec(const char* sql) const {
    char* err = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string msg = err ? err : sqlite3_errmsg(db);
      sqlite3_free(err);
      throw Error(path + ": " + msg);
    }
  }
};

void wilsonInterval(int successes, int trials, double* low, double* high) {
  if (trials <= 0) {
    *low = 0.0, *high = 1.0;
    return;
  }
  const double z = 1.959963984540054, n = trials, p = successes / n;
  const double denom = 1.0 + z * z / n;
  const double centre = (p + z * z / (2 * n)) / denom;
  const double half = z * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom;
  // At the ends the bounds are exactly 0 and 1 (the formula leaves rounding there).
  *low = successes <= 0 ? 0.0 : std::max(0.0, centre - half);
  *high = successes >= trials ? 1.0 : std::min(1.0, centre + half);
}

ResultsStore::ResultsStore(const std::string& path, bool create)
    : path_(path), db_(std::make_unique<Db>()) {
  db_->path = path;
  std::error_code ec;
  const bool exists = fs::exists(path, ec);
  if (exists && !fs::is_regular_file(path, ec))
    throw Error(path + ": is not a file; name a results file (e.g. out/bench/table1.db)");
  if (!exists && !create)
    throw Error(path + ": no such results file; run `pretouch bench EXPERIMENT --out " + path +
                "` first");
  const int flags = SQLITE_OPEN_READWRITE | (exists ? 0 : SQLITE_OPEN_CREATE);
  if (sqlite3_open_v2(path.c_str(), &db_->db, flags, nullptr) != SQLITE_OK)
    throw Error(path + ": cannot open (" + sqlite3_errmsg(db_->db) + ")");
  sqlite3_busy_timeout(db_->db, 10000);
  if (exists) {
    // A file of another kind says so on its first read; make that read now, before any write.
    char* err = nullptr;
    if (sqlite3_exec(db_->db, "SELECT count(*) FROM sqlite_master", nullptr, nullptr, &err) !=
        SQLITE_OK) {
      const std::string msg = err ? err : "unreadable";
      sqlite3_free(err);
      throw Error(path + ": not an SQLite results file (" + msg +
                  "); choose another --out, nothing was written");
    }
    Stmt has(db_->db, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='meta'",
             path);
    has.step();
    const bool empty_db = [&] {
      Stmt n(db_->db, "SELECT count(*) FROM sqlite_master", path);
      n.step();
      return n.integer(0) == 0;
    }();
    if (has.integer(0) == 0 && !empty_db)
      throw Error(path +
                  ": an SQLite database, but not a pretouch results file (no meta table); "
                  "choose another --out, nothing was written");
    if (has.integer(0) == 1) {
      const std::string v = meta("schema_version");
      if (v != std::to_string(kSchemaVersion))
        throw Error(path + ": results schema version '" + v + "', this pretouch writes " +
                    std::to_string(kSchemaVersion) + "; choose another --out");
    }
  }
  db_->exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; PRAGMA foreign_keys=OFF;");
  db_->exec(kSchema);
  Stmt v(db_->db, "INSERT OR IGNORE INTO meta(key, value) VALUES('schema_version', ?)", path);
  v.bind(1, std::to_string(kSchemaVersion)).run();
}

ResultsStore::ResultsStore(const std::string& path, ReadOnly)
    : path_(path), db_(std::make_unique<Db>()) {
  db_->path = path;
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw Error(path + ": no such results file; `pretouch bench EXPERIMENT --out " + path +
                "` writes one");
  if (!fs::is_regular_file(path, ec))
    throw Error(path + ": is not a file; name a results file that `pretouch bench --out` wrote");
  if (sqlite3_open_v2(path.c_str(), &db_->db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
    throw Error(path + ": cannot open (" + sqlite3_errmsg(db_->db) + ")");
  sqlite3_busy_timeout(db_->db, 10000);
  // SQLite reads the header lazily: the first query tells a database from any other file.
  char* err = nullptr;
  if (sqlite3_exec(db_->db, "SELECT count(*) FROM sqlite_master", nullptr, nullptr, &err) !=
      SQLITE_OK) {
    const std::string msg = err ? err : "unreadable";
    sqlite3_free(err);
    throw Error(path + ": not a pretouch results file (" + msg + ")");
  }
  Stmt has(db_->db,
           "SELECT (SELECT count(*) FROM sqlite_master), (SELECT count(*) FROM sqlite_master "
           "WHERE type='table' AND name IN ('meta', 'variant', 'scene', 'trial', 'run'))",
           path);
  has.step();
  if (has.integer(0) == 0)
    throw Error(path +
                ": an empty file (or an empty SQLite database), not a pretouch results file");
  if (has.integer(1) < 5)
    throw Error(path +
                ": an SQLite database, but not a pretouch results file (no meta, run, variant, "
                "scene and trial tables)");
  const std::string v = meta("schema_version");
  if (v != std::to_string(kSchemaVersion))
    throw Error(path + ": results schema version '" + v + "', this pretouch reads " +
                std::to_string(kSchemaVersion));
}

ResultsStore::~ResultsStore() = default;

std::string ResultsStore::meta(const std::string& key) const {
  Stmt s(db_->db, "SELECT value FROM meta WHERE key = ?", path_);
  s.bind(1, key);
  return s.step() ? s.text(0) : "";
}

void ResultsStore::bindExperiment(const Experiment& e) {
  const std::string id = hashText(e.id);
  if (hasExperiment()) {
    if (meta("experiment_id") != id)
      throw Error(path_ + ": holds experiment '" + meta("experiment") + "' (id " +
                  meta("experiment_id") + ", seed " + meta("seed") + "), not '" + e.name +
                  "' (id " + id + ", seed " + std::to_string(e.seed) +
                  "): a different experiment, seed or config; choose another --out");
    return;
  }
  db_->exec("BEGIN");
  {
    Stmt m(db_->db, "INSERT OR REPLACE INTO meta(key, value) VALUES(?, ?)", path_);
    m.bind(1, "experiment").bind(2, e.name).run();
    m.bind(1, "experiment_id").bind(2, id).run();
    m.bind(1, "experiment_file").bind(2, e.file).run();
    m.bind(1, "seed").bind(2, std::to_string(e.seed)).run();
    Stmt v(db_->db,
           "INSERT OR REPLACE INTO variant(name, position, config_file, overrides, config_hash, "
           "plugins) VALUES(?, ?, ?, ?, ?, ?)",
           path_);
    for (std::size_t i = 0; i < e.variants.size(); ++i) {
      const auto& x = e.variants[i];
      std::string sets;
      for (const auto& s : x.sets) sets += (sets.empty() ? "" : "\n") + s;
      v.bind(1, x.name)
          .bind(2, i)
          .bind(3, x.config_file)
          .bind(4, sets)
          .bind(5, hashText(x.config_hash))
          .bind(6, x.plugins)
          .run();
    }
    Stmt s(db_->db,
           "INSERT OR REPLACE INTO scene(name, position, file, scene_hash, trials, "
           "reference_source, reference_trials, reference_successes, "
           "reference_probes_per_grasp) VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?)",
           path_);
    for (std::size_t i = 0; i < e.scenes.size(); ++i) {
      const auto& x = e.scenes[i];
      s.bind(1, x.name).bind(2, i).bind(3, x.file).bind(4, hashText(x.hash)).bind(5, x.trials);
      s.bind(6, x.reference.source).bind(7, x.reference.trials).bind(8, x.reference.successes);
      s.bind(9, x.reference.probes_per_grasp >= 0 ? x.reference.probes_per_grasp : NAN).run();
    }
  }
  db_->exec("COMMIT");
}

std::int64_t ResultsStore::beginRun(const RunInfo& r) {
  Stmt s(db_->db,
         "INSERT INTO run(started_at, command_line, git_describe, host, framework_version, "
         "shard, jobs) VALUES(?, ?, ?, ?, ?, ?, ?)",
         path_);
  s.bind(1, r.started_at)
      .bind(2, r.command_line)
      .bind(3, r.git_describe)
      .bind(4, r.host)
      .bind(5, r.framework_version)
      .bind(6, r.shard)
      .bind(7, r.jobs)
      .run();
  return sqlite3_last_insert_rowid(db_->db);
}

void ResultsStore::endRun(std::int64_t run, double wall_s, int trials_run) {
  Stmt s(db_->db, "UPDATE run SET wall_s = ?, trials_run = ? WHERE id = ?", path_);
  s.bind(1, wall_s).bind(2, trials_run).bind(3, run).run();
}

std::string ResultsStore::trialKey(const std::string& variant, const std::string& scene,
                                   int index) {
  return variant + "/" + scene + "/" + std::to_string(index);
}

std::vector<std::string> ResultsStore::finishedTrials() const {
  std::vector<std::string> out;
  Stmt s(db_->db, "SELECT variant, scene, trial FROM trial", path_);
  while (s.step()) out.push_back(trialKey(s.text(0), s.text(1), static_cast<int>(s.integer(2))));
  return out;
}

void ResultsStore::addTrial(std::int64_t run, const TrialRow& row) {
  const TrialResult& r = row.result;
  StageTimes sum = r.setup_times;
  for (const auto& it : r.iterations) {
    sum.plan_s += it.times.plan_s, sum.stability_s += it.times.stability_s;
    sum.motion_s += it.times.motion_s, sum.probe_s += it.times.probe_s;
    sum.grasp_s += it.times.grasp_s;
  }
  db_->exec("BEGIN IMMEDIATE");
  try {
    Stmt t(db_->db,
           "INSERT INTO trial VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
           "?, ?, ?, ?, ?, ?, ?, ?)",
           path_);
    t.add(row.variant).add(row.scene).add(row.index).add(r.seed);
    t.add(toString(r.outcome)).add(r.reason).add(r.probes);
    t.add(r.iterations.size()).add(r.disturbances).add(r.grasp_executed);
    t.add(r.grasp.success).add(r.grasp.disturbed).add(r.grasp.reason);
    t.add(r.frame_returns).add(r.cells_after_depth).add(r.cells_after_priors);
    t.add(run).add(r.elapsed_s).add(row.wall_s);
    for (double x : {sum.capture_s, sum.integrate_s, sum.segment_s, sum.priors_s, sum.plan_s,
                     sum.stability_s, sum.motion_s, sum.probe_s, sum.grasp_s})
      t.add(x);
    t.run();
    Stmt jv(db_->db, "INSERT INTO verdict VALUES(?, ?, ?, ?, ?, ?, ?, ?)", path_);
    for (std::size_t k = 0; k < r.grasp.verdicts.size(); ++k) {
      const JudgeVerdict& v = r.grasp.verdicts[k];
      jv.add(row.variant).add(row.scene).add(row.index).add(v.judge).add(k);
      jv.add(v.success).add(v.reason).add(numbersText(v.numbers));
      jv.run();
    }
    Stmt i(db_->db,
           "INSERT INTO iteration VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
           "?)",
           path_);
    Stmt p(
        db_->db,
        "INSERT INTO probe VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        path_);
    for (const auto& it : r.iterations) {
      i.add(row.variant).add(row.scene).add(row.index).add(it.index);
      i.add(it.cloud_points).add(it.cloud_mass).add(it.candidates);
      i.add(it.rejected.size()).add(it.has_candidate);
      i.add(it.has_candidate ? it.candidate.family : "");
      i.add(it.has_candidate ? it.candidate.score : NAN);
      i.add(it.has_candidate ? it.candidate.opening_m : NAN);
      i.add(it.has_candidate ? it.stability.finger[0].s : NAN);
      i.add(it.has_candidate ? it.stability.finger[1].s : NAN);
      const auto ran = std::count_if(it.probes.begin(), it.probes.end(),
                                     [](const ProbeRecord& x) { return x.skipped.empty(); });
      i.add(static_cast<std::int64_t>(ran));
      for (double x : {it.times.plan_s, it.times.stability_s, it.times.motion_s, it.times.probe_s,
                       it.times.grasp_s})
        i.add(x);
      i.run();
      for (std::size_t k = 0; k < it.probes.size(); ++k) {
        const ProbeRecord& q = it.probes[k];
        p.add(row.variant).add(row.scene).add(row.index).add(it.index);
        p.add(k).add(toString(q.finger)).add(q.skipped).add(q.why);
        for (int a = 0; a < 3; ++a) p.add(q.motion.target_m[a]);
        p.add(q.motion.travel_m).add(q.result.travelled_m);
        p.add(q.result.detected);
        for (int a = 0; a < 3; ++a) p.add(q.result.detected ? q.result.detection_point_m[a] : NAN);
        p.add(q.result.disturbed).add(q.measurements);
        p.add(q.nearest_estimate_m).add(q.cells_updated);
        p.run();
      }
    }
  } catch (...) {
    db_->exec("ROLLBACK");
    throw;
  }
  db_->exec("COMMIT");
}

std::vector<SummaryRow> ResultsStore::summary(const Experiment* e) const {
  std::vector<SummaryRow> rows;
  Stmt s(db_->db,
         "SELECT t.variant, t.scene, count(*), sum(t.outcome = 'grasped'), avg(t.probes), "
         "sum(CASE WHEN t.outcome = 'grasped' THEN t.probes ELSE 0 END), "
         "sum(t.disturbances > 0 OR t.outcome = 'object_disturbed'), avg(t.iterations), "
         "sum(t.wall_s / max(coalesce(r.jobs, 1), 1)), "
         "coalesce(v.position, 1e9), coalesce(sc.position, 1e9), sc.reference_source, "
         "sc.reference_trials, sc.reference_successes, sc.reference_probes_per_grasp "
         "FROM trial t LEFT JOIN run r ON r.id = t.run LEFT JOIN variant v ON v.name = t.variant "
         "LEFT JOIN scene sc ON sc.name = t.scene GROUP BY t.variant, t.scene "
         "ORDER BY 11, 10, t.scene, t.variant",
         path_);
  while (s.step()) {
    SummaryRow r;
    r.variant = s.text(0);
    r.scene = s.text(1);
    r.trials = static_cast<int>(s.integer(2));
    r.successes = static_cast<int>(s.integer(3));
    r.success_rate = r.trials ? static_cast<double>(r.successes) / r.trials : 0.0;
    wilsonInterval(r.successes, r.trials, &r.ci95_low, &r.ci95_high);
    r.mean_probes = s.real(4);
    r.mean_probes_per_grasp = r.successes ? s.real(5) / r.successes : 0.0;
    r.disturbed = static_cast<int>(s.integer(6));
    r.mean_iterations = s.real(7);
    const double busy_s = s.real(8);
    r.trials_per_s = busy_s > 0 ? r.trials / busy_s : 0.0;
    r.reference.source = s.text(11);
    r.reference.trials = static_cast<int>(s.integer(12));
    r.reference.successes = static_cast<int>(s.integer(13));
    r.reference.probes_per_grasp = s.text(14).empty() ? -1.0 : s.real(14);  // NULL: none
    rows.push_back(std::move(r));
  }
  Stmt o(db_->db, "SELECT variant, scene, outcome, count(*) FROM trial GROUP BY 1, 2, 3", path_);
  while (o.step())
    for (auto& r : rows)
      if (r.variant == o.text(0) && r.scene == o.text(1))
        r.outcomes[o.text(2)] = static_cast<int>(o.integer(3));
  if (e) {
    // The experiment file's order, and its reference rows (newer than the stored ones).
    auto pos = [](const auto& list, const std::string& name) {
      for (std::size_t i = 0; i < list.size(); ++i)
        if (list[i].name == name) return i;
      return list.size();
    };
    std::stable_sort(rows.begin(), rows.end(), [&](const SummaryRow& a, const SummaryRow& b) {
      const auto sa = pos(e->scenes, a.scene), sb = pos(e->scenes, b.scene);
      if (sa != sb) return sa < sb;
      return pos(e->variants, a.variant) < pos(e->variants, b.variant);
    });
    for (auto& r : rows)
      if (const auto i = pos(e->scenes, r.scene); i < e->scenes.size())
        r.reference = e->scenes[i].reference;
  }
  return rows;
}

std::vector<StoredRun> ResultsStore::runs() const {
  std::vector<StoredRun> out;
  Stmt s(db_->db,
         "SELECT id, started_at, command_line, git_describe, host, framework_version, shard, "
         "jobs, wall_s, trials_run FROM run ORDER BY id",
         path_);
  while (s.step()) {
    StoredRun r;
    r.id = s.integer(0);
    r.info.started_at = s.text(1);
    r.info.command_line = s.text(2);
    r.info.git_describe = s.text(3);
    r.info.host = s.text(4);
    r.info.framework_version = s.text(5);
    r.info.shard = s.text(6);
    r.info.jobs = static_cast<int>(s.integer(7));
    r.wall_s = s.real(8);
    r.trials_run = static_cast<int>(s.integer(9));
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<StoredVariant> ResultsStore::variants() const {
  std::vector<StoredVariant> out;
  Stmt s(db_->db,
         "SELECT name, config_file, overrides, config_hash, plugins FROM variant "
         "ORDER BY position, name",
         path_);
  while (s.step()) {
    StoredVariant v;
    v.name = s.text(0);
    v.config_file = s.text(1);
    // bindExperiment joins the overrides with newlines (a --set value is one line).
    std::istringstream sets(s.text(2));
    for (std::string line; std::getline(sets, line);)
      if (!line.empty()) v.sets.push_back(line);
    v.config_hash = s.text(3);
    v.plugins = s.text(4);
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<StoredScene> ResultsStore::scenes() const {
  std::vector<StoredScene> out;
  Stmt s(db_->db,
         "SELECT name, file, trials, reference_source, reference_trials, reference_successes, "
         "reference_probes_per_grasp IS NULL, reference_probes_per_grasp FROM scene "
         "ORDER BY position, name",
         path_);
  while (s.step()) {
    StoredScene x;
    x.name = s.text(0);
    x.file = s.text(1);
    x.trials = static_cast<int>(s.integer(2));
    x.reference.source = s.text(3);
    x.reference.trials = static_cast<int>(s.integer(4));
    x.reference.successes = static_cast<int>(s.integer(5));
    x.reference.probes_per_grasp = s.integer(6) ? -1.0 : s.real(7);
    out.push_back(std::move(x));
  }
  return out;
}

std::vector<StoredTrial> ResultsStore::trials() const {
  std::vector<StoredTrial> out;
  Stmt s(db_->db,
         "SELECT t.variant, t.scene, t.trial, t.seed, t.outcome, t.reason, t.probes, "
         "t.iterations, t.disturbances, t.grasp_executed, t.judge_success, t.judge_disturbed, "
         "t.judge_reason, t.frame_returns, t.cells_after_depth, t.cells_after_priors, t.run, "
         "t.elapsed_s, t.wall_s, t.capture_s, t.integrate_s, t.segment_s, t.priors_s, t.plan_s, "
         "t.stability_s, t.motion_s, t.probe_s, t.grasp_s FROM trial t "
         "LEFT JOIN variant v ON v.name = t.variant LEFT JOIN scene sc ON sc.name = t.scene "
         "ORDER BY coalesce(sc.position, 1e9), t.scene, coalesce(v.position, 1e9), t.variant, "
         "t.trial",
         path_);
  while (s.step()) {
    StoredTrial t;
    t.variant = s.text(0);
    t.scene = s.text(1);
    t.index = static_cast<int>(s.integer(2));
    t.seed = static_cast<std::uint64_t>(s.integer(3));
    t.outcome = s.text(4);
    t.reason = s.text(5);
    t.probes = static_cast<int>(s.integer(6));
    t.iterations = static_cast<int>(s.integer(7));
    t.disturbances = static_cast<int>(s.integer(8));
    t.grasp_executed = s.integer(9) != 0;
    t.judge_success = s.integer(10) != 0;
    t.judge_disturbed = s.integer(11) != 0;
    t.judge_reason = s.text(12);
    t.frame_returns = s.integer(13);
    t.cells_after_depth = s.integer(14);
    t.cells_after_priors = s.integer(15);
    t.run = s.integer(16);
    t.elapsed_s = s.real(17);
    t.wall_s = s.real(18);
    StageTimes& x = t.times;
    double* stages[] = {&x.capture_s,   &x.integrate_s, &x.segment_s, &x.priors_s, &x.plan_s,
                        &x.stability_s, &x.motion_s,    &x.probe_s,   &x.grasp_s};
    for (int i = 0; i < 9; ++i) *stages[i] = s.real(19 + i);
    out.push_back(std::move(t));
  }
  if (!hasTable(db_->db, "verdict", path_)) return out;
  std::map<std::string, std::size_t> at;
  for (std::size_t i = 0; i < out.size(); ++i)
    at[trialKey(out[i].variant, out[i].scene, out[i].index)] = i;
  Stmt v(db_->db,
         "SELECT variant, scene, trial, judge, success, reason, numbers FROM verdict "
         "ORDER BY variant, scene, trial, position",
         path_);
  while (v.step()) {
    const auto it = at.find(trialKey(v.text(0), v.text(1), static_cast<int>(v.integer(2))));
    if (it == at.end()) continue;
    out[it->second].verdicts.push_back({v.text(3), v.integer(4) != 0, v.text(5), v.text(6)});
  }
  return out;
}

std::vector<std::string> ResultsStore::trialFingerprints() const {
  std::vector<std::string> out;
  auto dump = [&](const char* sql, const char* tag) {
    Stmt s(db_->db, sql, path_);
    while (s.step()) {
      std::string line = tag;
      for (int c = 0; c < s.columns(); ++c) line += "|" + s.any(c);
      out.push_back(line);
    }
  };
  dump(
      "SELECT variant, scene, trial, seed, outcome, reason, probes, iterations, disturbances, "
      "grasp_executed, judge_success, judge_disturbed, judge_reason, frame_returns, "
      "cells_after_depth, cells_after_priors FROM trial ORDER BY 1, 2, 3",
      "trial");
  dump(
      "SELECT variant, scene, trial, iteration, cloud_points, cloud_mass, candidates, rejected, "
      "has_candidate, family, score, opening_m, s_left, s_right, probes FROM iteration "
      "ORDER BY 1, 2, 3, 4",
      "iteration");
  dump("SELECT * FROM probe ORDER BY 1, 2, 3, 4, 5", "probe");
  if (hasTable(db_->db, "verdict", path_))
    dump("SELECT * FROM verdict ORDER BY 1, 2, 3, 5", "verdict");
  return out;
}

void ResultsStore::merge(const std::vector<std::string>& inputs, const std::string& out) {
  if (inputs.empty()) throw Error("bench merge: name the shards to merge (A.db B.db ...)");
  std::error_code ec;
  if (fs::exists(out, ec))
    throw Error(out + ": exists; merge writes a new file (remove it or choose another -o)");
  // Check every shard before writing anything.
  std::string id, name;
  for (const auto& in : inputs) {
    ResultsStore s(in, false);
    if (!s.hasExperiment()) throw Error(in + ": holds no experiment (an empty results file)");
    if (id.empty()) {
      id = s.meta("experiment_id"), name = s.meta("experiment");
    } else if (s.meta("experiment_id") != id) {
      throw Error(in + ": a shard of experiment '" + s.meta("experiment") + "' (id " +
                  s.meta("experiment_id") + "), not of '" + name + "' (id " + id + ", " +
                  inputs.front() + "); refusing to merge");
    }
  }
  const std::string tmp = out + ".partial";
  fs::remove(tmp, ec);
  try {
    {
      ResultsStore dst(tmp, true);
      for (std::size_t k = 0; k < inputs.size(); ++k) {
        const std::string& in = inputs[k];
        Stmt at(dst.db_->db, "ATTACH DATABASE ? AS src", tmp);
        at.bind(1, in).run();
        Stmt overlap(dst.db_->db,
                     "SELECT t.variant, t.scene, t.trial FROM src.trial t JOIN main.trial m "
                     "USING(variant, scene, trial) LIMIT 1",
                     tmp);
        if (overlap.step())
          throw Error(
              in + ": trial " +
              trialKey(overlap.text(0), overlap.text(1), static_cast<int>(overlap.integer(2))) +
              " is also in an earlier shard; refusing to merge overlapping shards");
        dst.db_->exec(
            "BEGIN;"
            "INSERT OR IGNORE INTO main.meta SELECT * FROM src.meta;"
            "INSERT OR IGNORE INTO main.variant SELECT * FROM src.variant;"
            "INSERT OR IGNORE INTO main.scene SELECT * FROM src.scene;"
            "CREATE TEMP TABLE IF NOT EXISTS offset(n INTEGER);"
            "DELETE FROM offset;"
            "INSERT INTO offset SELECT coalesce(max(id), 0) FROM main.run;"
            "INSERT INTO main.run SELECT id + (SELECT n FROM offset), started_at, command_line, "
            "  git_describe, host, framework_version, shard, jobs, wall_s, trials_run FROM "
            "  src.run;"
            "INSERT INTO main.trial SELECT variant, scene, trial, seed, outcome, reason, probes, "
            "  iterations, disturbances, grasp_executed, judge_success, judge_disturbed, "
            "  judge_reason, frame_returns, cells_after_depth, cells_after_priors, "
            "  run + (SELECT n FROM offset), elapsed_s, wall_s, capture_s, integrate_s, "
            "  segment_s, priors_s, plan_s, stability_s, motion_s, probe_s, grasp_s FROM "
            "  src.trial;"
            "INSERT INTO main.iteration SELECT * FROM src.iteration;"
            "INSERT INTO main.probe SELECT * FROM src.probe;"
            "COMMIT;");
        if (hasTable(dst.db_->db, "src.verdict", tmp))
          dst.db_->exec("INSERT INTO main.verdict SELECT * FROM src.verdict;");
        dst.db_->exec("DETACH DATABASE src");
      }
      dst.db_->exec("PRAGMA wal_checkpoint(TRUNCATE)");
    }
    fs::rename(tmp, out);
    fs::remove(tmp + "-wal", ec);
    fs::remove(tmp + "-shm", ec);
  } catch (...) {
    fs::remove(tmp, ec);
    fs::remove(tmp + "-wal", ec);
    fs::remove(tmp + "-shm", ec);
    throw;
  }
}

}  // namespace pretouch
