#include "replay/snapshot.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "replay/snapshot_header.pb.h"

namespace unthrottle::replay {
namespace {

namespace fs = std::filesystem;

constexpr uint32_t kFormatVersion = 1;
constexpr char kMarker[] = "COMPLETE";
constexpr char kHeaderFile[] = "header.zst";
constexpr char kFolderPrefix[] = "snapshot-";
// Fast: columns of floats barely compress, and a snapshot blocks the replay while it writes.
constexpr int kCompressionLevel = 1;
constexpr size_t kMaxHeaderBytes = 64u << 20;

struct FileCloser {
  void operator()(std::FILE* file) const { std::fclose(file); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;
struct CCtxFree {
  void operator()(ZSTD_CCtx* context) const { ZSTD_freeCCtx(context); }
};
struct DCtxFree {
  void operator()(ZSTD_DCtx* context) const { ZSTD_freeDCtx(context); }
};

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw SnapshotError("replay snapshot " + path.string() + ": " + what);
}

std::string ErrnoText() { return std::strerror(errno); }

void SyncPath(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) Fail(path, "cannot open to sync: " + ErrnoText());
  const bool ok = ::fsync(fd) == 0;
  const std::string error = ok ? "" : ErrnoText();
  ::close(fd);
  if (!ok) Fail(path, "fsync failed: " + error);
}

// Writes `bytes` bytes as one zstd frame with its content size and checksum, and fsyncs it.
void WriteCompressed(const fs::path& path, const void* data, size_t bytes) {
  File file(std::fopen(path.c_str(), "wb"));
  if (!file) Fail(path, "cannot create: " + ErrnoText());
  std::unique_ptr<ZSTD_CCtx, CCtxFree> context(ZSTD_createCCtx());
  ZSTD_CCtx_setParameter(context.get(), ZSTD_c_compressionLevel, kCompressionLevel);
  ZSTD_CCtx_setParameter(context.get(), ZSTD_c_checksumFlag, 1);
  ZSTD_CCtx_setPledgedSrcSize(context.get(), bytes);
  std::vector<char> buffer(ZSTD_CStreamOutSize());
  ZSTD_inBuffer input{data, bytes, 0};
  for (;;) {
    ZSTD_outBuffer output{buffer.data(), buffer.size(), 0};
    const size_t left = ZSTD_compressStream2(context.get(), &output, &input, ZSTD_e_end);
    if (ZSTD_isError(left)) Fail(path, std::string("zstd: ") + ZSTD_getErrorName(left));
    if (std::fwrite(buffer.data(), 1, output.pos, file.get()) != output.pos)
      Fail(path, "write failed: " + ErrnoText());
    if (left == 0) break;
  }
  if (std::fflush(file.get()) != 0 || ::fsync(::fileno(file.get())) != 0)
    Fail(path, "flush failed: " + ErrnoText());
  if (std::fclose(file.release()) != 0) Fail(path, "close failed: " + ErrnoText());
}

// Decompresses the single zstd frame in `path` into exactly `bytes` bytes at `data`.
void ReadCompressed(const fs::path& path, void* data, size_t bytes) {
  File file(std::fopen(path.c_str(), "rb"));
  if (!file) Fail(path, "cannot open: " + ErrnoText());
  std::unique_ptr<ZSTD_DCtx, DCtxFree> context(ZSTD_createDCtx());
  std::vector<char> buffer(ZSTD_DStreamInSize());
  ZSTD_outBuffer output{data, bytes, 0};
  size_t hint = 1;  // 0 once the frame is complete and its checksum verified
  size_t read = 0;
  while ((read = std::fread(buffer.data(), 1, buffer.size(), file.get())) > 0) {
    ZSTD_inBuffer input{buffer.data(), read, 0};
    while (input.pos < input.size) {
      if (hint == 0) Fail(path, "data after the end of the compressed frame");
      const size_t in_before = input.pos;
      const size_t out_before = output.pos;
      hint = ZSTD_decompressStream(context.get(), &output, &input);
      if (ZSTD_isError(hint)) Fail(path, std::string("corrupt: zstd: ") + ZSTD_getErrorName(hint));
      if (input.pos == in_before && output.pos == out_before) {
        Fail(path, "holds more than the " + std::to_string(bytes) + " bytes the header gives");
      }
    }
  }
  if (std::ferror(file.get())) Fail(path, "read failed: " + ErrnoText());
  if (hint != 0) Fail(path, "truncated: the compressed frame does not end");
  if (output.pos != bytes) {
    Fail(path, "holds " + std::to_string(output.pos) + " bytes, the header gives " +
                   std::to_string(bytes));
  }
}

std::string ReadHeaderBytes(const fs::path& path) {
  File file(std::fopen(path.c_str(), "rb"));
  if (!file) Fail(path, "cannot open: " + ErrnoText());
  std::string compressed;
  char chunk[1 << 16];
  size_t read = 0;
  while ((read = std::fread(chunk, 1, sizeof(chunk), file.get())) > 0) {
    compressed.append(chunk, read);
    if (compressed.size() > kMaxHeaderBytes) Fail(path, "too large for a snapshot header");
  }
  if (std::ferror(file.get())) Fail(path, "read failed: " + ErrnoText());
  const unsigned long long size = ZSTD_getFrameContentSize(compressed.data(), compressed.size());
  if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN || size > kMaxHeaderBytes)
    Fail(path, "corrupt: not a zstd frame with a known size");
  std::string bytes(size, '\0');
  const size_t got =
      ZSTD_decompress(bytes.data(), bytes.size(), compressed.data(), compressed.size());
  if (ZSTD_isError(got)) Fail(path, std::string("corrupt: zstd: ") + ZSTD_getErrorName(got));
  if (got != size) Fail(path, "corrupt: decompressed size differs from the frame's");
  return bytes;
}

// The sequence number of a folder named "snapshot-<digits>", or nullopt.
std::optional<uint64_t> SequenceOf(const fs::path& folder) {
  const std::string name = folder.filename().string();
  const size_t prefix = std::strlen(kFolderPrefix);
  if (name.size() <= prefix || name.compare(0, prefix, kFolderPrefix) != 0) return std::nullopt;
  const std::string digits = name.substr(prefix);
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  return std::stoull(digits);
}

struct Found {
  uint64_t sequence;
  fs::path folder;
  bool complete;
};

// Every snapshot folder, newest first.
std::vector<Found> FindSnapshots(const fs::path& snapshots_dir) {
  std::vector<Found> found;
  std::error_code error;
  if (!fs::is_directory(snapshots_dir, error)) return found;
  for (const fs::directory_entry& entry : fs::directory_iterator(snapshots_dir)) {
    if (!entry.is_directory()) continue;
    if (const std::optional<uint64_t> sequence = SequenceOf(entry.path())) {
      found.push_back({*sequence, entry.path(), fs::exists(entry.path() / kMarker)});
    }
  }
  std::sort(found.begin(), found.end(),
            [](const Found& a, const Found& b) { return a.sequence > b.sequence; });
  return found;
}

std::string FolderName(uint64_t sequence) {
  char name[32];
  std::snprintf(name, sizeof(name), "%s%08llu", kFolderPrefix,
                static_cast<unsigned long long>(sequence));
  return name;
}

snapshot::Header MakeHeader(const ReplayCore& core, uint64_t sequence) {
  const Table& table = core.table();
  const ReplayCore::State state = core.state();
  snapshot::Header header;
  header.set_format_version(kFormatVersion);
  header.set_sequence(sequence);
  header.set_wall_time_s(
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
  header.set_capacity(table.capacity());
  header.set_obs_dim(table.obs_dim());
  header.set_act_dim(table.act_dim());
  header.set_num_actors(core.num_actors());
  header.set_table_size(table.cursor().size);
  header.set_table_next(table.cursor().next);
  header.set_rows_inserted(table.cursor().rows_inserted);
  const Rng::State sampler = table.sampler_state();
  for (uint64_t word : sampler.words) header.add_sampler_words(word);
  header.set_sampler_has_spare(sampler.has_spare);
  header.set_sampler_spare(sampler.spare);
  const RateLimiter::State& limiter = state.limiter;
  header.set_inserted_total(limiter.inserted_total);
  header.set_served(limiter.served);
  for (uint64_t steps : limiter.actor_inserted) header.add_actor_inserted(steps);
  for (uint64_t steps : limiter.actor_credit) header.add_actor_credit(steps);
  for (uint64_t steps : limiter.actor_collected) header.add_actor_collected(steps);
  header.set_learner_waits(limiter.learner_waits);
  header.set_actor_waits(limiter.actor_waits);
  const ReplayCounters& counters = state.counters;
  header.set_accepted_batches(counters.accepted_batches);
  header.set_rejected_batches(counters.rejected_batches);
  header.set_duplicate_batches(counters.duplicate_batches);
  header.set_rejected_requests(counters.rejected_requests);
  header.set_stale_requests(counters.stale_requests);
  for (const auto& [index, batch_size] : state.pending_requests) {
    snapshot::PendingRequest* pending = header.add_pending_requests();
    pending->set_request_index(index);
    pending->set_batch_size(batch_size);
  }
  header.set_last_served_index(state.last_served_index);
  for (const ColumnView& column : table.Columns()) {
    snapshot::Column* described = header.add_columns();
    described->set_name(column.name);
    described->set_row_bytes(column.row_bytes);
    described->set_rows(table.size());
  }
  return header;
}

void Prune(const fs::path& snapshots_dir, int keep_complete) {
  int complete_kept = 0;
  for (const Found& found : FindSnapshots(snapshots_dir)) {
    if (found.complete && complete_kept < keep_complete) {
      ++complete_kept;
      continue;
    }
    if (complete_kept == 0) continue;  // nothing newer is complete: keep everything
    std::error_code error;
    fs::remove_all(found.folder, error);
    if (error)
      spdlog::warn("replay: could not delete old snapshot {}: {}", found.folder.string(),
                   error.message());
  }
}

void CheckShape(const fs::path& path, const char* what, uint64_t in_snapshot, uint64_t in_run) {
  if (in_snapshot != in_run) {
    Fail(path, std::string("was taken with ") + what + " " + std::to_string(in_snapshot) +
                   ", this run has " + std::to_string(in_run));
  }
}

}  // namespace

fs::path SnapshotsDir(const fs::path& run_dir) { return run_dir / "replay_snapshots"; }

fs::path WriteSnapshot(const ReplayCore& core, const fs::path& snapshots_dir, int keep_complete) {
  std::error_code error;
  fs::create_directories(snapshots_dir, error);
  if (error) Fail(snapshots_dir, "cannot create the folder: " + error.message());
  const std::vector<Found> existing = FindSnapshots(snapshots_dir);
  const uint64_t sequence = existing.empty() ? 1 : existing.front().sequence + 1;
  const fs::path folder = snapshots_dir / FolderName(sequence);
  if (!fs::create_directory(folder, error) || error)
    Fail(folder, "cannot create the folder: " + (error ? error.message() : "it exists"));

  const Table& table = core.table();
  for (const ColumnView& column : table.Columns()) {
    WriteCompressed(folder / (column.name + ".zst"), column.data, column.row_bytes * table.size());
  }
  const std::string header = MakeHeader(core, sequence).SerializeAsString();
  WriteCompressed(folder / kHeaderFile, header.data(), header.size());
  SyncPath(folder, O_RDONLY | O_DIRECTORY);

  // The marker makes the snapshot whole: written aside, then renamed into place.
  const fs::path marker_tmp = folder / (std::string(kMarker) + ".tmp");
  const std::string marker = "unthrottle replay snapshot " + std::to_string(sequence) + "\n";
  {
    File file(std::fopen(marker_tmp.c_str(), "wb"));
    if (!file) Fail(marker_tmp, "cannot create: " + ErrnoText());
    if (std::fwrite(marker.data(), 1, marker.size(), file.get()) != marker.size() ||
        std::fflush(file.get()) != 0 || ::fsync(::fileno(file.get())) != 0)
      Fail(marker_tmp, "write failed: " + ErrnoText());
  }
  fs::rename(marker_tmp, folder / kMarker, error);
  if (error) Fail(folder / kMarker, "cannot rename the marker into place: " + error.message());
  SyncPath(folder, O_RDONLY | O_DIRECTORY);
  SyncPath(snapshots_dir, O_RDONLY | O_DIRECTORY);

  Prune(snapshots_dir, std::max(1, keep_complete));
  return folder;
}

std::vector<fs::path> CompleteSnapshots(const fs::path& snapshots_dir) {
  std::vector<fs::path> complete;
  for (const Found& found : FindSnapshots(snapshots_dir))
    if (found.complete) complete.push_back(found.folder);
  return complete;
}

ReplayCore LoadSnapshot(const fs::path& snapshot, const config::RunConfig& config) {
  if (!fs::exists(snapshot / kMarker))
    Fail(snapshot, "has no COMPLETE marker: it was not finished");
  const fs::path header_path = snapshot / kHeaderFile;
  snapshot::Header header;
  if (!header.ParseFromString(ReadHeaderBytes(header_path)))
    Fail(header_path, "corrupt: not a snapshot header");
  if (header.format_version() != kFormatVersion) {
    Fail(header_path, "format version " + std::to_string(header.format_version()) +
                          ", this build reads " + std::to_string(kFormatVersion));
  }

  ReplayCore core(config);
  Table& table = core.mutable_table();
  CheckShape(header_path, "capacity", header.capacity(), table.capacity());
  CheckShape(header_path, "obs_dim", header.obs_dim(), table.obs_dim());
  CheckShape(header_path, "act_dim", header.act_dim(), table.act_dim());
  CheckShape(header_path, "num_actors", header.num_actors(), core.num_actors());
  if (header.table_size() > table.capacity())
    Fail(header_path,
         "table size " + std::to_string(header.table_size()) + " exceeds the capacity");
  if (header.sampler_words_size() != 4) Fail(header_path, "corrupt: sampler state is not 4 words");

  for (const MutableColumnView& column : table.MutableColumns()) {
    const auto described =
        std::find_if(header.columns().begin(), header.columns().end(),
                     [&](const snapshot::Column& c) { return c.name() == column.name; });
    if (described == header.columns().end()) Fail(header_path, "lists no column " + column.name);
    if (described->row_bytes() != column.row_bytes || described->rows() != header.table_size()) {
      Fail(header_path, "column " + column.name + " has " + std::to_string(described->rows()) +
                            " rows of " + std::to_string(described->row_bytes()) +
                            " bytes, expected " + std::to_string(header.table_size()) +
                            " rows of " + std::to_string(column.row_bytes));
    }
    ReadCompressed(snapshot / (column.name + ".zst"), column.data,
                   column.row_bytes * header.table_size());
  }

  TableCursor cursor;
  cursor.size = header.table_size();
  cursor.next = header.table_next();
  cursor.rows_inserted = header.rows_inserted();
  Rng::State sampler;
  for (int i = 0; i < 4; ++i) sampler.words[i] = header.sampler_words(i);
  sampler.has_spare = header.sampler_has_spare();
  sampler.spare = header.sampler_spare();

  ReplayCore::State state;
  state.limiter.inserted_total = header.inserted_total();
  state.limiter.served = header.served();
  state.limiter.actor_inserted.assign(header.actor_inserted().begin(),
                                      header.actor_inserted().end());
  state.limiter.actor_credit.assign(header.actor_credit().begin(), header.actor_credit().end());
  state.limiter.actor_collected.assign(header.actor_collected().begin(),
                                       header.actor_collected().end());
  state.limiter.learner_waits = header.learner_waits();
  state.limiter.actor_waits = header.actor_waits();
  state.counters.accepted_batches = header.accepted_batches();
  state.counters.rejected_batches = header.rejected_batches();
  state.counters.duplicate_batches = header.duplicate_batches();
  state.counters.rejected_requests = header.rejected_requests();
  state.counters.stale_requests = header.stale_requests();
  for (const snapshot::PendingRequest& pending : header.pending_requests())
    state.pending_requests.emplace(pending.request_index(), pending.batch_size());
  state.last_served_index = header.last_served_index();
  try {
    table.Restore(cursor, sampler);
    core.Restore(state);
  } catch (const std::invalid_argument& error) {
    Fail(header_path, std::string("inconsistent: ") + error.what());
  }
  return core;
}

std::optional<RestoredReplay> RestoreNewest(const fs::path& snapshots_dir,
                                            const config::RunConfig& config) {
  const std::vector<fs::path> complete = CompleteSnapshots(snapshots_dir);
  if (complete.empty()) return std::nullopt;
  std::string errors;
  for (const fs::path& snapshot : complete) {
    try {
      return RestoredReplay{LoadSnapshot(snapshot, config), snapshot};
    } catch (const SnapshotError& error) {
      spdlog::error("replay: cannot restore from {}: {}", snapshot.string(), error.what());
      errors += std::string("\n  ") + error.what();
    }
  }
  throw SnapshotError("replay: none of the " + std::to_string(complete.size()) +
                      " complete snapshots in " + snapshots_dir.string() + " loads:" + errors);
}

}  // namespace unthrottle::replay
