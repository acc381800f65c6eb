// Writes the seed corpus of every fuzz target from the real components: envelopes serialised
// by Cyclone's own CDR writer, batches served by ReplayCore, a snapshot written by
// WriteSnapshot, configs printed by FormatRunConfig. Rerun after a format change:
//   build/bin/fuzz_make_corpus tests/fuzz/corpus
// Each seed is small (a few hundred bytes to a few kB): libFuzzer grows its own corpus.

#include <dds/ddsi/ddsi_cdrstream.h>
#include <unistd.h>
#include <zstd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/run_config.h"
#include "envelope.h"
#include "replay/replay_core.h"
#include "replay/snapshot.h"
#include "tests/fuzz/policy_fixture.h"
#include "tests/fuzz/replay_fixture.h"

namespace unthrottle::fuzz {
namespace {

namespace fs = std::filesystem;

class Corpus {
 public:
  explicit Corpus(fs::path root) : root_(std::move(root)) {}
  void Add(const std::string& target, const std::string& name, const std::string& bytes) {
    const fs::path folder = root_ / target;
    fs::create_directories(folder);
    std::ofstream(folder / name, std::ios::binary | std::ios::trunc) << bytes;
    std::printf("%s/%s: %zu bytes\n", target.c_str(), name.c_str(), bytes.size());
  }

 private:
  fs::path root_;
};

// The envelope as Cyclone serialises it for the wire: encapsulation header, then the body.
std::string CycloneEnvelope(const std::string& payload, uint32_t xcdr,
                            ddsrt_byte_order_selector order) {
  std::string run_id = "fuzz", sender = "actor/0";
  unthrottle_wire_Envelope sample{};
  sample.run_id = run_id.data();
  sample.sender = sender.data();
  sample.sequence_number = 42;
  sample.type = 0x5eed;
  sample.payload_size = static_cast<uint32_t>(payload.size());
  sample.payload._length = sample.payload._maximum = sample.payload_size;
  sample.payload._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(payload.data()));
  dds_ostream_t stream;
  dds_ostream_init(&stream, 0, xcdr);
  dds_stream_write_with_byte_order(&stream, reinterpret_cast<const char*>(&sample),
                                   unthrottle_wire_Envelope_desc.m_ops, order);
  const bool big = order == DDSRT_BOSEL_BE;
  const char encoding = xcdr == CDR_ENC_VERSION_2 ? (big ? 6 : 7) : (big ? 0 : 1);
  std::string bytes{'\0', encoding, '\0', '\0'};
  bytes.append(reinterpret_cast<const char*>(stream.m_buffer), stream.m_index);
  dds_ostream_fini(&stream);
  return bytes;
}

// [length][SampleRequest] as the sample_requests target reads it.
std::string RequestRecord(uint64_t index, uint32_t batch_size) {
  msg::SampleRequest request;
  request.set_request_index(index);
  request.set_batch_size(batch_size);
  const std::string bytes = request.SerializeAsString();
  return std::string(1, static_cast<char>(bytes.size())) + bytes;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

void Envelopes(Corpus& corpus) {
  const std::string payload = WellFormedBatch(0, 1, 2).SerializeAsString();
  corpus.Add("envelope", "xcdr1-le", CycloneEnvelope(payload, CDR_ENC_VERSION_1, DDSRT_BOSEL_LE));
  corpus.Add("envelope", "xcdr1-be", CycloneEnvelope(payload, CDR_ENC_VERSION_1, DDSRT_BOSEL_BE));
  corpus.Add("envelope", "xcdr2-le", CycloneEnvelope(payload, CDR_ENC_VERSION_2, DDSRT_BOSEL_LE));
  corpus.Add("envelope", "empty-payload", CycloneEnvelope("", CDR_ENC_VERSION_1, DDSRT_BOSEL_LE));
}

void TransitionBatches(Corpus& corpus) {
  corpus.Add("transition_batch", "actor1-first", WellFormedBatch(1, 1, 3).SerializeAsString());
  corpus.Add("transition_batch", "actor0-next", WellFormedBatch(0, 4, 2).SerializeAsString());
  corpus.Add("transition_batch", "repeat", WellFormedBatch(0, 1, 3).SerializeAsString());
  msg::TransitionBatch nan = WellFormedBatch(1, 1, 2);
  nan.set_reward(1, std::nanf(""));
  corpus.Add("transition_batch", "nan-reward", nan.SerializeAsString());
}

void SampleRequests(Corpus& corpus) {
  // Both actors send 4 steps each, requests 1 and 2 of 4 rows, more steps, request 3.
  std::string records;
  records += static_cast<char>(0x80 | (3 << 1) | 0);
  records += static_cast<char>(0x80 | (3 << 1) | 1);
  records += RequestRecord(1, 4) + RequestRecord(2, 4);
  records += static_cast<char>(0x80 | (1 << 1) | 0);
  records += RequestRecord(3, 3);
  records += static_cast<char>(0x80 | (1 << 1) | 1);
  corpus.Add("sample_requests", "two-actors", records);
  corpus.Add("sample_requests", "request-first",
             RequestRecord(1, 2) + std::string(1, static_cast<char>(0x80 | (2 << 1))));
}

void SampleBatches(Corpus& corpus) {
  replay::ReplayCore core(SmallReplayRun());
  core.Admit(WellFormedBatch(0, 1, 4));
  core.Admit(WellFormedBatch(1, 1, 2));
  msg::SampleRequest request;
  request.set_request_index(1);
  request.set_batch_size(4);
  core.AddRequest(request);
  msg::SampleBatch batch;
  if (!core.ServeNext(&batch)) throw std::runtime_error("the replay serves no batch");
  corpus.Add("sample_batch", "served-4", batch.SerializeAsString());
  request.set_request_index(2);
  request.set_batch_size(3);
  core.AddRequest(request);
  if (!core.ServeNext(&batch)) throw std::runtime_error("the replay serves no second batch");
  corpus.Add("sample_batch", "served-3", batch.SerializeAsString());
}

void Policies(Corpus& corpus) {
  corpus.Add("policy_weights", "toy", ToyPolicyWeights(8).SerializeAsString());
  msg::PolicyWeights deeper = ToyPolicyWeights(9);
  deeper.clear_tensors();
  AddTensor(deeper, "hidden.0.weight", 3, kPolicyObsDim, 0.5f);
  AddTensor(deeper, "hidden.0.bias", 3, 0, 0.1f);
  AddTensor(deeper, "hidden.1.weight", 2, 3, 0.5f);
  AddTensor(deeper, "hidden.1.bias", 2, 0, 0.1f);
  AddTensor(deeper, "mu.weight", kPolicyActDim, 2, 0.25f);
  AddTensor(deeper, "mu.bias", kPolicyActDim, 0, 0.0f);
  AddTensor(deeper, "log_std.weight", kPolicyActDim, 2, 0.1f);
  AddTensor(deeper, "log_std.bias", kPolicyActDim, 0, -1.0f);
  corpus.Add("policy_weights", "two-hidden", deeper.SerializeAsString());

  msg::EvalSnapshot snapshot;
  snapshot.set_env_step(400);
  snapshot.set_update(100);
  *snapshot.mutable_weights() = ToyPolicyWeights(100);
  corpus.Add("eval_snapshot", "step-400", snapshot.SerializeAsString());
  snapshot.set_final(true);
  *snapshot.mutable_weights() = deeper;
  corpus.Add("eval_snapshot", "final", snapshot.SerializeAsString());
}

void Messages(Corpus& corpus) {
  auto add = [&](const std::string& name, char type, const google::protobuf::Message& message) {
    corpus.Add("messages", name, std::string(1, type) + message.SerializeAsString());
  };
  replay::ReplayCore core(SmallReplayRun());
  core.Admit(WellFormedBatch(1, 1, 3));
  add("credit", 0, core.CreditFor(1));
  msg::Control control;
  control.set_command(msg::Control::COMMAND_STOP);
  control.set_reason("run complete");
  add("control", 1, control);
  msg::EpisodeSummary episode;
  episode.set_actor_id(1);
  episode.set_episode_id(3);
  episode.set_length(57);
  episode.set_train_return(-12.5);
  episode.set_score(-57);
  episode.set_terminated(true);
  episode.set_total_steps(300);
  add("episode", 2, episode);
  msg::EvalResult result;
  result.set_env_step(400);
  result.set_update(100);
  result.set_episodes(44);
  (*result.mutable_metrics())["return"] = -61.25;
  (*result.mutable_metrics())["reach_rate"] = 0.75;
  add("eval_result", 3, result);
  msg::Stats stats;
  stats.set_role("replay");
  stats.set_wall_time_s(1.7e9);
  (*stats.mutable_values())["inserted_total"] = 300;
  (*stats.mutable_values())["measured_ratio"] = 1.0;
  add("stats", 4, stats);
}

void RunConfigs(Corpus& corpus) {
  corpus.Add("run_config", "minimal", "total_steps: 1000\n");
  const std::string toy =
      "seed: 5\ntotal_steps: 1500\nenv { name: \"double_integrator\" }\n"
      "replay { learning_starts: 300 capacity: 10000 }\neval { eval_every: 400 }\n"
      "sac { hidden: [32, 32] batch_size: 64 }\n";
  corpus.Add("run_config", "toy", toy);
  corpus.Add("run_config", "toy-formatted", FormatRunConfig(ParseRunConfig(toy, "<seed>")));
  corpus.Add("run_config", "overrides",
             std::string(1, '\0') + "sac.batch_size=128\nsac.hidden=[16, 16]\nmode=\"process\"\n");
}

void Snapshots(Corpus& corpus) {
  const fs::path dir = fs::temp_directory_path() / ("fuzz-make-corpus-" + std::to_string(getpid()));
  replay::ReplayCore core(SmallReplayRun());
  core.Admit(WellFormedBatch(0, 1, 3));
  core.Admit(WellFormedBatch(1, 1, 2));
  msg::SampleRequest request;
  request.set_request_index(1);
  request.set_batch_size(2);
  core.AddRequest(request);
  msg::SampleBatch batch;
  core.ServeNext(&batch);
  request.set_request_index(2);
  core.AddRequest(request);  // still pending when the snapshot is taken
  const fs::path snapshot = replay::WriteSnapshot(core, dir);
  const std::string stored = ReadFile(snapshot / "header.zst");
  std::string header(ZSTD_getFrameContentSize(stored.data(), stored.size()), '\0');
  ZSTD_decompress(header.data(), header.size(), stored.data(), stored.size());
  fs::remove_all(dir);
  corpus.Add("replay_snapshot", "header", std::string(1, '\0') + header);
  corpus.Add("replay_snapshot", "header-zst", std::string(1, '\1') + stored);
  corpus.Add("replay_snapshot", "no-marker", std::string(1, '\2') + header);
}

}  // namespace
}  // namespace unthrottle::fuzz

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR (tests/fuzz/corpus)\n", argv[0]);
    return 2;
  }
  try {
    unthrottle::fuzz::Corpus corpus(argv[1]);
    unthrottle::fuzz::Envelopes(corpus);
    unthrottle::fuzz::TransitionBatches(corpus);
    unthrottle::fuzz::SampleRequests(corpus);
    unthrottle::fuzz::SampleBatches(corpus);
    unthrottle::fuzz::Policies(corpus);
    unthrottle::fuzz::Messages(corpus);
    unthrottle::fuzz::RunConfigs(corpus);
    unthrottle::fuzz::Snapshots(corpus);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "fuzz_make_corpus: %s\n", error.what());
    return 1;
  }
  return 0;
}
