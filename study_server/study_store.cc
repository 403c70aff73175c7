// StudyStore's core: opening the database, the statement cache, transactions that keep the
// in-memory state in step, and importing the stimuli. Assignment (study_store_assignment.cc),
// answers and checks (study_store_answers.cc) and admin queries (study_store_admin.cc) are the
// other parts of the class.
#include "study_server/study_store.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <unordered_set>

#include "common/hex_token.h"
#include "common/utc_time.h"
#include "study_server/schema.h"
#include "study_server/wal_write_coalescing_vfs.h"

namespace percal::study_server {

int64_t SystemNowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

std::string IsoUtc(int64_t ms) { return common::IsoUtcMillis(ms); }


namespace {

// Manifest values copied into their own stimuli columns (parameter index, JSON pointer, type);
// a missing value or one of another type is NULL.
enum class ManifestType { kText, kNumber, kBool };
struct ManifestColumn {
  int parameter;
  const char* pointer;
  ManifestType type;
};
const ManifestColumn kManifestColumns[] = {
    {4, "/panorama", ManifestType::kText},             {5, "/scene/type", ManifestType::kText},
    {6, "/scene/indoor", ManifestType::kBool},         {7, "/gt_camera/pitch_deg", ManifestType::kNumber},
    {8, "/gt_camera/roll_deg", ManifestType::kNumber}, {9, "/gt_camera/hfov_deg", ManifestType::kNumber},
    {10, "/gt_camera/xi", ManifestType::kNumber},      {11, "/gt_camera/horizon_midpoint", ManifestType::kNumber},
    {12, "/deltas/pitch_deg", ManifestType::kNumber},  {13, "/deltas/roll_deg", ManifestType::kNumber},
    {14, "/deltas/hfov_deg", ManifestType::kNumber},   {15, "/deltas/xi", ManifestType::kNumber},
    {16, "/deltas/horizon_midpoint", ManifestType::kNumber}, {18, "/object/name", ManifestType::kText},
    {19, "/object_height_fraction", ManifestType::kNumber},  {20, "/mean_brightness", ManifestType::kNumber},
    {21, "/insertion_pixel/0", ManifestType::kNumber}, {22, "/insertion_pixel/1", ManifestType::kNumber},
    {23, "/sentinel", ManifestType::kText},
};

void BindManifestValue(Statement& s, const ManifestColumn& c, const nlohmann::json& m) {
  const nlohmann::json::json_pointer p(c.pointer);
  const nlohmann::json* v = m.contains(p) ? &m.at(p) : nullptr;
  if (v && c.type == ManifestType::kText && v->is_string()) s.Bind(c.parameter, v->get<std::string>());
  else if (v && c.type == ManifestType::kNumber && v->is_number()) s.Bind(c.parameter, v->get<double>());
  else if (v && c.type == ManifestType::kBool && v->is_boolean()) s.Bind(c.parameter, v->get<bool>() ? 1 : 0);
  else s.BindNull(c.parameter);
}

// The path, once the VFS that writes a commit's WAL frames in one call is the default.
const std::string& WithWalWriteCoalescing(const std::string& db_path) {
  InstallWalWriteCoalescing();
  return db_path;
}

}  // namespace

StudyStore::StudyStore(const std::string& db_path, StudyConfig config, std::function<int64_t()> now_ms)
    : config_(std::move(config)), now_ms_(std::move(now_ms)), db_(WithWalWriteCoalescing(db_path)), rng_(config_.seed) {
  ConfigureDurability(db_);
  Migrate(db_);
  if (db_path != ":memory:" && !db_path.empty()) {
    db_.Exec("PRAGMA wal_autocheckpoint=0");
    pipelined_db_ = std::make_unique<Database>(db_path);
    pipelined_db_->Exec("PRAGMA synchronous=NORMAL; PRAGMA foreign_keys=OFF; PRAGMA cache_size=-65536; PRAGMA wal_autocheckpoint=0");
    admin_db_ = std::make_unique<Database>(db_path);
    admin_db_->Exec("PRAGMA query_only=1; PRAGMA wal_autocheckpoint=0");
    // The log restarts about every config_.wal_restart_frames frames (see wal_checkpointer.h
    // and study_config.h): the writer waits for one short checkpoint then, instead of the log
    // growing without end.
    checkpointer_ = std::make_unique<WalCheckpointer>(db_path, std::chrono::milliseconds(200), config_.wal_restart_frames, [this](const std::function<void()>& fn) {
      std::lock_guard lock(mu_);
      fn();
    });
  }
}

Statement& StudyStore::Stmt(std::string_view sql) {
  StatementCache& cache = writing_ == &db_ ? statements_ : pipelined_statements_;
  const auto it = cache.find(sql);
  if (it != cache.end()) return it->second->statement;
  auto cached = std::make_unique<CachedStatement>(*writing_, sql);
  const std::string_view key = cached->sql;
  return cache.emplace(key, std::move(cached)).first->second->statement;
}

void StudyStore::LoadMemoryIfStale() {
  if (!memory_stale_) return;
  writer_state_.Load(db_, HitTimeoutMs());
  assignment_.Load(db_, writer_state_);
  memory_stale_ = false;
}

void StudyStore::InTransaction(const std::function<void()>& fn) {
  LoadMemoryIfStale();
  // BEGIN and COMMIT as cached statements: storage::Transaction runs them as SQL text, i.e.
  // parses both for every transaction (with the parser's allocations, about 10 % of the
  // writer's CPU in small group commits).
  struct Txn {
    StudyStore& store;
    bool done = false;
    explicit Txn(StudyStore& s) : store(s) { store.Stmt("BEGIN IMMEDIATE").Run(); }
    ~Txn() {
      if (!done) sqlite3_exec(store.writing_->handle(), "ROLLBACK", nullptr, nullptr, nullptr);
    }
  };
  try {
    Txn txn(*this);
    fn();
    Stmt("COMMIT").Run();
    txn.done = true;
  } catch (const ApiError&) {
    throw;  // a refusal comes before any write (the convention of every ApiError here): nothing to reload
  } catch (...) {
    memory_stale_ = true;  // the rollback undid changes the in-memory state has already seen
    throw;
  }
}

std::map<std::string, int64_t> StudyStore::AssignmentCounts() {
  std::lock_guard lock(mu_);
  LoadMemoryIfStale();
  return assignment_.Counts(now_ms_());
}

std::string StudyStore::RandomToken(int hex_chars) {
  return common::HexToken(hex_chars, [this] { return static_cast<unsigned>(secure_()); });
}

CheckpointerStats StudyStore::checkpointer_stats() { return checkpointer_ ? checkpointer_->stats() : CheckpointerStats{}; }

const char* StudyStore::WalFileName() {
  const char* db_name = sqlite3_db_filename(db_.handle(), "main");
  return db_name && *db_name ? sqlite3_filename_wal(db_name) : nullptr;
}

void StudyStore::WithDatabase(const std::function<void(Database&)>& fn) {
  std::lock_guard lock(mu_);
  fn(db_);
}

namespace {

std::string FirstIds(const std::vector<std::string>& ids) {
  std::string out;
  for (size_t i = 0; i < ids.size() && i < 5; ++i) out += (i ? ", " : "") + ids[i];
  return out + (ids.size() > 5 ? ", ..." : "");
}

}  // namespace

void StudyStore::ImportStimuli(const StimulusSet& set, bool allow_added) {
  std::lock_guard lock(mu_);
  Transaction txn(db_);
  {
    // The same set (or, on request, a superset) as the one this database was used with.
    std::unordered_set<std::string> in_set, stored;
    for (const auto& st : set.stimuli) in_set.insert(st.id);
    Statement all(db_, "SELECT id FROM stimuli ORDER BY id");
    std::vector<std::string> missing, added;
    while (all.Step()) {
      stored.insert(all.Text(0));
      if (!in_set.count(all.Text(0))) missing.push_back(all.Text(0));
    }
    for (const auto& st : set.stimuli)
      if (!stored.empty() && !stored.count(st.id)) added.push_back(st.id);
    std::sort(added.begin(), added.end());
    if (!missing.empty())
      throw std::invalid_argument("the database holds " + std::to_string(missing.size()) + " stimuli that this set lacks (" +
                                  FirstIds(missing) + "): it was used with another stimulus set; use a new database for this set");
    if (!added.empty() && !allow_added)
      throw std::invalid_argument("this set has " + std::to_string(added.size()) + " stimuli that the database (used with a smaller set) lacks (" +
                                  FirstIds(added) + "); pass --allow-added-stimuli to add them to the study");
  }
  Statement find(db_, "SELECT manifest_json FROM stimuli WHERE id=?");
  Statement insert(db_,
                   "INSERT INTO stimuli(id, kind, experiment, panorama, scene_type, indoor, gt_pitch_deg, gt_roll_deg, "
                   "gt_hfov_deg, gt_xi, gt_horizon_midpoint, d_pitch_deg, d_roll_deg, d_hfov_deg, d_xi, d_horizon_midpoint, "
                   "perturbed, object, object_height_fraction, mean_brightness, insertion_x, insertion_y, sentinel, "
                   "image_gt, image_perturbed, manifest_json) VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
  for (const auto& s : set.stimuli) {
    const std::string dumped = s.manifest.dump();
    {
      StatementScope scope(find);
      find.Bind(1, s.id);
      if (find.Step()) {
        if (find.Text(0) != dumped)
          throw std::invalid_argument("stimulus '" + s.id + "' differs from the one stored in the database; use a new database for a changed set");
        continue;
      }
    }
    const auto& m = s.manifest;
    StatementScope scope(insert);
    insert.Bind(1, s.id).Bind(2, std::string(common::ToString(s.kind))).Bind(3, s.experiment);
    for (const auto& c : kManifestColumns) BindManifestValue(insert, c, m);
    std::string perturbed;
    if (m.contains("perturbed") && m.at("perturbed").is_array())
      for (const auto& p : m.at("perturbed"))
        if (p.is_string()) perturbed += (perturbed.empty() ? "" : ";") + p.get<std::string>();
    insert.Bind(17, perturbed);
    insert.Bind(24, s.image_gt).Bind(25, s.image_perturbed).Bind(26, dumped);
    insert.Step();
  }
  txn.Commit();
  memory_stale_ = true;  // new stimuli
}
const std::string& StudyStore::AnsweredAt(int64_t now) {
  if (answered_at_.first != now) answered_at_ = {now, IsoUtc(now)};
  return answered_at_.second;
}

}  // namespace percal::study_server
