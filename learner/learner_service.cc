#include "learner/learner_service.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

#include "learner/checkpoint_file.h"
#include "proto/wire/topics.h"

namespace unthrottle::learner {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::chrono::milliseconds kPollInterval{50};
constexpr std::chrono::seconds kStatsInterval{1};
constexpr std::chrono::seconds kMatchLogInterval{5};

std::unique_ptr<LearnerBackend> MakeBackend(const config::RunConfig& config) {
  if (!config.env().has_obs_dim() || !config.env().has_act_dim())
    throw std::invalid_argument(
        "env.obs_dim and env.act_dim must be set (the launcher fills them from the "
        "environment into the run folder's config)");
  auto backend = MakeLearnerBackend(config.env().obs_dim(), config.env().act_dim(), config.sac(),
                                    config.seed());
  if (config.sac().has_warm_start() && !config.sac().warm_start().empty()) {
    const std::string& path = config.sac().warm_start();
    const ckpt::Checkpoint checkpoint = ReadCheckpointFile(path);
    try {
      backend->LoadCheckpoint(checkpoint);
    } catch (const CheckpointError& error) {
      throw CheckpointError(path + ": " + error.what());
    }
    spdlog::info("learner: warm start from {} ({} updates, log_alpha {})", path,
                 checkpoint.updates(), checkpoint.log_alpha());
  }
  return backend;
}

double Seconds(Clock::duration duration) { return std::chrono::duration<double>(duration).count(); }

}  // namespace

uint64_t TotalUpdates(const config::RunConfig& config) {
  const int64_t total = config.total_steps();
  const int64_t starts = config.replay().learning_starts();
  if (total <= starts) return 0;
  return static_cast<uint64_t>(
      std::floor(static_cast<double>(total - starts) * config.replay().updates_per_step()));
}

LearnerService::LearnerService(const RoleContext& context)
    : context_(context),
      backend_(MakeBackend(context.config)),
      total_updates_(TotalUpdates(context.config)),
      batch_size_(context.config.sac().batch_size()),
      weights_(context.participant, wire::kWeightsTopic),
      requests_(context.participant, wire::kSampleRequestsTopic),
      snapshots_(context.participant, wire::kEvalSnapshotsTopic),
      stats_(context.participant, wire::kStatsTopic),
      batches_(context.participant, wire::kSampleBatchesTopic),
      control_(context.participant, wire::kControlTopic) {}

void LearnerService::Run() {
  started_ = last_stats_ = Clock::now();
  const config::RunConfig& config = context_.config;
  spdlog::info("learner: {} updates ({} backend, {} arm)", total_updates_, config.sac().backend(),
               config.sac().bypass_off() ? "baseline" : "bypass");
  PublishWeights();
  if (config.eval().eval_at_start() && !PublishSnapshot(/*env_step=*/0, /*final=*/false)) {
    WriteCheckpoint();
    return;
  }
  if (total_updates_ > 0) {
    if (!WaitForReader("sample_requests", [this] { return requests_.MatchedReaders(); })) {
      WriteCheckpoint();
      return;
    }
    const uint64_t prefetch = static_cast<uint64_t>(config.sac().prefetch());
    while (next_request_ <= std::min(prefetch, total_updates_)) Request(next_request_++);
  }
  while (done_ < total_updates_) {
    if (StopRequested()) {
      spdlog::info("learner: stopped after {} of {} updates", done_, total_updates_);
      WriteCheckpoint();
      MaybePublishStats(/*force=*/true);
      return;
    }
    MaybePublishStats(/*force=*/false);
    const auto waiting_since = Clock::now();
    std::optional<wire::Received<msg::SampleBatch>> received = batches_.Take(kPollInterval);
    waiting_ += Clock::now() - waiting_since;
    if (!received) continue;
    Receive(std::move(received->message));
    for (auto next = pending_.find(done_ + 1); next != pending_.end();
         next = pending_.find(done_ + 1)) {
      const msg::SampleBatch batch = std::move(next->second);
      pending_.erase(next);
      Apply(batch);
    }
  }
  if (!PublishSnapshot(static_cast<uint64_t>(config.total_steps()), /*final=*/true)) {
    WriteCheckpoint();
    return;
  }
  WriteCheckpoint();
  MaybePublishStats(/*force=*/true);
  spdlog::info("learner: done, {} updates ({} batches rejected)", done_, rejected_);
}

bool LearnerService::StopRequested() {
  if (context_.stop.load()) return true;
  while (std::optional<wire::Received<msg::Control>> control = control_.Poll()) {
    switch (control->message.command()) {
      case msg::Control::COMMAND_STOP:
        spdlog::info("learner: STOP from {} ({})", control->sender, control->message.reason());
        stop_received_ = true;
        break;
      case msg::Control::COMMAND_CHECKPOINT:
        WriteCheckpoint();
        break;
      default:
        break;
    }
  }
  return stop_received_;
}

bool LearnerService::WaitForReader(const char* topic, const std::function<int()>& matched) {
  const auto start = Clock::now();
  auto last_log = start;
  while (matched() < 1) {
    if (StopRequested()) return false;
    const auto now = Clock::now();
    if (now - start > kMatchTimeout)
      throw std::runtime_error(std::string("learner: no reader matched on ") + topic + " within " +
                               std::to_string(kMatchTimeout.count()) + " s");
    if (now - last_log >= kMatchLogInterval) {
      spdlog::info("learner: waiting for a reader on {} ({:.0f} s)", topic, Seconds(now - start));
      last_log = now;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

void LearnerService::Request(uint64_t index) {
  msg::SampleRequest request;
  request.set_request_index(index);
  request.set_batch_size(static_cast<uint32_t>(batch_size_));
  requests_.Publish(request);
  ++requests_sent_;
}

void LearnerService::Receive(msg::SampleBatch batch) {
  const uint64_t index = batch.request_index();
  if (index <= done_ || index >= next_request_ || pending_.count(index) > 0) {
    ++unexpected_;
    spdlog::warn("learner: dropped a batch for index {} (done {}, requested up to {})", index,
                 done_, next_request_ - 1);
    return;
  }
  pending_.emplace(index, std::move(batch));
}

void LearnerService::Apply(const msg::SampleBatch& batch) {
  ++done_;
  try {
    const BatchView view =
        ViewSampleBatch(batch, backend_->params().obs_dim, backend_->params().act_dim, batch_size_);
    diagnostics_.Add(backend_->Update(view));
    ++applied_;
    consecutive_rejections_ = 0;
  } catch (const BatchError& error) {
    ++rejected_;
    if (++consecutive_rejections_ > kMaxConsecutiveRejections)
      throw std::runtime_error("learner: " + std::to_string(consecutive_rejections_) +
                               " rejected batches in a row, the last for index " +
                               std::to_string(done_) + ": " + error.what());
    spdlog::error("learner: rejected the batch for index {} (no update applied): {}", done_,
                  error.what());
  }
  env_steps_ = std::max<uint64_t>(env_steps_, batch.env_steps());
  if (next_request_ <= total_updates_) Request(next_request_++);

  const config::RunConfig& config = context_.config;
  if (done_ % static_cast<uint64_t>(config.sac().weights_every()) == 0 || done_ == total_updates_)
    PublishWeights();
  const uint64_t eval_every = static_cast<uint64_t>(config.eval().eval_every());
  const uint64_t total_steps = static_cast<uint64_t>(config.total_steps());
  while (next_eval_multiple_ * eval_every <= env_steps_ &&
         next_eval_multiple_ * eval_every < total_steps) {
    if (!PublishSnapshot(next_eval_multiple_ * eval_every, /*final=*/false)) return;
    ++next_eval_multiple_;
  }
  if (config.sac().checkpoint_every() > 0 &&
      done_ % static_cast<uint64_t>(config.sac().checkpoint_every()) == 0)
    WriteCheckpoint();
}

const msg::PolicyWeights& LearnerService::CurrentWeights() {
  // Versions count this run's updates, so a version names one set of weights.
  if (!exported_ || exported_->version() != done_) exported_ = backend_->ExportPolicy(done_);
  return *exported_;
}

void LearnerService::PublishWeights() {
  weights_.Publish(CurrentWeights());
  weights_version_ = done_;
}

bool LearnerService::PublishSnapshot(uint64_t env_step, bool final) {
  if (!snapshots_matched_) {
    if (!WaitForReader("eval_snapshots", [this] { return snapshots_.MatchedReaders(); }))
      return false;
    snapshots_matched_ = true;
  }
  msg::EvalSnapshot snapshot;
  snapshot.set_env_step(env_step);
  snapshot.set_update(done_);
  snapshot.set_final(final);
  *snapshot.mutable_weights() = CurrentWeights();
  snapshots_.Publish(snapshot);
  spdlog::info("learner: {}snapshot at env step {} (update {})", final ? "final " : "", env_step,
               done_);
  return true;
}

void LearnerService::WriteCheckpoint() {
  if (last_checkpoint_ == done_) return;
  ckpt::Checkpoint checkpoint = backend_->SaveCheckpoint();
  checkpoint.set_env_steps(env_steps_);
  *checkpoint.mutable_config() = context_.config;
  const std::filesystem::path path =
      context_.run_dir / "checkpoints" / ("learner-" + std::to_string(done_) + ".ckpt");
  try {
    WriteCheckpointFile(checkpoint, path);
  } catch (const CheckpointError& error) {
    // Training and its results go on; the failure shows in the log and in stats.
    ++checkpoint_failures_;
    spdlog::error("learner: {}", error.what());
    return;
  }
  last_checkpoint_ = done_;
  ++checkpoints_written_;
  spdlog::info("learner: checkpoint {}", path.string());
}

void LearnerService::MaybePublishStats(bool force) {
  const auto now = Clock::now();
  if (!force && now - last_stats_ < kStatsInterval) return;
  const double interval = Seconds(now - last_stats_);
  msg::Stats stats;
  stats.set_role("learner");
  stats.set_wall_time_s(Seconds(now - started_));
  auto& values = *stats.mutable_values();
  values["updates"] = static_cast<double>(done_);
  values["applied_updates"] = static_cast<double>(applied_);
  values["total_updates"] = static_cast<double>(total_updates_);
  values["updates_per_s"] = interval > 0 ? (applied_ - applied_at_last_stats_) / interval : 0;
  values["wait_frac"] = interval > 0 ? Seconds(waiting_) / interval : 0;
  values["env_steps"] = static_cast<double>(env_steps_);
  values["weights_version"] = static_cast<double>(weights_version_);
  values["requests_sent"] = static_cast<double>(requests_sent_);
  values["pending_batches"] = static_cast<double>(pending_.size());
  values["rejected_batches"] = static_cast<double>(rejected_);
  values["unexpected_batches"] = static_cast<double>(unexpected_);
  values["checkpoints"] = static_cast<double>(checkpoints_written_);
  values["checkpoint_failures"] = static_cast<double>(checkpoint_failures_);
  values["log_alpha"] = backend_->log_alpha();
  const wire::ReceiveStats& received = batches_.stats();
  values["batch_gaps"] = static_cast<double>(received.gaps);
  values["batch_malformed"] = static_cast<double>(received.malformed);
  diagnostics_.Flush(values);
  stats_.Publish(stats);
  last_stats_ = now;
  applied_at_last_stats_ = applied_;
  waiting_ = Clock::duration::zero();
}

}  // namespace unthrottle::learner
