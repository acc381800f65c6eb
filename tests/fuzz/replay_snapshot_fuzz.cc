// A replay snapshot folder as the replay finds it on disk at --restore, built from the input:
//   byte 0, flags: bit 0  the rest is header.zst as stored (else: the header's protobuf bytes,
//                         which the harness compresses as WriteSnapshot does)
//                  bit 1  no COMPLETE marker
//                  bit 2  one column file corrupted (a byte of its frame flipped)
//                  bit 3  one column file a byte short of what the header gives
//                  bits 4-7 which column bits 2 and 3 apply to
//   the rest:      the header
// The column files hold as many rows as the header claims (at most the capacity plus one).
// LoadSnapshot either throws SnapshotError or returns a core whose table and bookkeeping are
// consistent and which goes on admitting, serving and granting credit.

#include <unistd.h>
#include <zstd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "replay/replay_core.h"
#include "replay/snapshot.h"
#include "replay/snapshot_header.pb.h"
#include "tests/fuzz/fuzz_target.h"
#include "tests/fuzz/replay_fixture.h"

namespace unthrottle::fuzz {
namespace {

namespace fs = std::filesystem;

void WriteFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  FUZZ_CHECK(out.good(), "cannot write " + path.string());
}

// One zstd frame with its content size and checksum, as WriteSnapshot writes.
std::string Compress(const std::string& bytes) {
  // One context for the process: making one per file would cost more than the load itself.
  static ZSTD_CCtx* const context = [] {
    ZSTD_CCtx* made = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(made, ZSTD_c_compressionLevel, 1);
    ZSTD_CCtx_setParameter(made, ZSTD_c_checksumFlag, 1);
    return made;
  }();
  std::string frame(ZSTD_compressBound(bytes.size()), '\0');
  const size_t written =
      ZSTD_compress2(context, frame.data(), frame.size(), bytes.data(), bytes.size());
  FUZZ_CHECK(!ZSTD_isError(written), "zstd cannot compress");
  frame.resize(written);
  return frame;
}

// A folder of this process for the snapshot under test, on tmpfs where there is one; removed
// when the process exits normally.
class ScratchFolder {
 public:
  ScratchFolder() {
    const fs::path base =
        fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    root_ = base / ("unthrottle-fuzz-snapshot-" + std::to_string(::getpid()));
    snapshot_ = root_ / "snapshot-00000001";
    fs::create_directories(snapshot_);
  }
  ~ScratchFolder() {
    std::error_code ignored;
    fs::remove_all(root_, ignored);
  }
  const fs::path& snapshot() const { return snapshot_; }

 private:
  fs::path root_;
  fs::path snapshot_;
};

const fs::path& Folder() {
  static const ScratchFolder folder;
  return folder.snapshot();
}

void CheckRestored(replay::ReplayCore& core) {
  const replay::Table& table = core.table();
  const replay::TableCursor& cursor = table.cursor();
  FUZZ_CHECK(cursor.size <= table.capacity() && cursor.next < table.capacity(),
             "restored cursor outside the ring");
  const replay::RateLimiter& limiter = core.limiter();
  uint64_t sum = 0;
  for (uint32_t actor = 0; actor < core.num_actors(); ++actor) {
    sum += limiter.actor_inserted(actor);
    FUZZ_CHECK(limiter.actor_credit(actor) >= limiter.actor_inserted(actor),
               "restored credit below what the actor inserted");
  }
  FUZZ_CHECK(sum == limiter.inserted_total(), "restored actor_inserted does not sum up");

  // The restored replay goes on: an actor's next step, the next request, credit.
  const uint64_t next_step = limiter.actor_inserted(0) + 1;
  core.Admit(WellFormedBatch(0, next_step, 1));
  msg::SampleRequest request;
  request.set_request_index(core.state().last_served_index + 1);
  request.set_batch_size(4);
  core.AddRequest(request);
  msg::SampleBatch batch;
  for (int served = 0; served < 4 && core.ServeNext(&batch); ++served) {
    FUZZ_CHECK(batch.obs_size() == static_cast<int>(batch.batch_size() * kObsDim),
               "a batch served after restore has the wrong shape");
  }
  for (uint32_t actor = 0; actor < core.num_actors(); ++actor) core.CreditFor(actor);
}

}  // namespace

Outcome FuzzReplaySnapshot(const uint8_t* data, size_t size) {
  if (size == 0) return Outcome::kRejected;
  const uint8_t flags = data[0];
  const std::string rest(reinterpret_cast<const char*>(data + 1), size - 1);
  const fs::path& folder = Folder();
  const config::RunConfig config = SmallReplayRun();

  replay::snapshot::Header header;
  std::string header_file;
  if (flags & 1) {
    header_file = rest;
    const unsigned long long length = ZSTD_getFrameContentSize(rest.data(), rest.size());
    if (length != ZSTD_CONTENTSIZE_ERROR && length != ZSTD_CONTENTSIZE_UNKNOWN &&
        length < (1 << 20)) {
      std::string bytes(length, '\0');
      if (!ZSTD_isError(ZSTD_decompress(bytes.data(), bytes.size(), rest.data(), rest.size())))
        header.ParseFromString(bytes);
    }
  } else {
    header.ParseFromString(rest);
    header_file = Compress(rest);
  }
  WriteFile(folder / "header.zst", header_file);

  // Columns of the rows the header claims, from a table of this run's shape.
  const uint64_t rows = std::min<uint64_t>(header.table_size(), kCapacity + 1);
  const replay::Table shape(replay::TableOptions{kCapacity, kObsDim, kActDim, 0});
  const std::vector<replay::ColumnView> columns = shape.Columns();
  const size_t damaged = (flags >> 4) % columns.size();
  for (size_t c = 0; c < columns.size(); ++c) {
    std::string bytes(columns[c].row_bytes * rows, '\0');
    for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>((i * 31 + c) % 7);
    if ((flags & 8) && c == damaged && !bytes.empty()) bytes.pop_back();
    std::string frame = Compress(bytes);
    if ((flags & 4) && c == damaged) frame[frame.size() / 2] ^= 0x20;
    WriteFile(folder / (columns[c].name + ".zst"), frame);
  }
  if (flags & 2) {
    fs::remove(folder / "COMPLETE");
  } else {
    WriteFile(folder / "COMPLETE", "unthrottle replay snapshot 1\n");
  }

  try {
    replay::ReplayCore core = replay::LoadSnapshot(folder, config);
    CheckRestored(core);
  } catch (const replay::SnapshotError& error) {
    FUZZ_CHECK(std::string(error.what()).find(folder.string()) != std::string::npos,
               std::string("the error names no file of the snapshot: ") + error.what());
    return Outcome::kRejected;
  }
  return Outcome::kAccepted;
}

}  // namespace unthrottle::fuzz
