#include "learner/learner_service.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <string>
#include <thread>

#include "common/discovery_wait.h"
#include "common/role_name.h"
#include "learner/checkpoint_file.h"
#include "learner/run_backend.h"
#include "proto/wire/topics.h"

namespace unthrottle::learner {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::chrono::milliseconds kPollInterval{50};

}  // namespace

LearnerService::LearnerService(const RoleContext& context, LearnerServiceOptions options)
    : context_(context),
      options_(options),
      restored_(options.restore ? LoadCheckpointToRestore(context.run_dir, context.config)
                                : std::nullopt),
      trainer_(MakeRunBackend(context.config, restored_), context.config.sac().batch_size()),
      core_(context.config, /*repeat_requests=*/options.restore),
      weights_(context.participant, wire::kWeightsTopic),
      requests_(context.participant, wire::kSampleRequestsTopic),
      stats_out_(context.participant, wire::kStatsTopic),
      batches_(context.participant, wire::kSampleBatchesTopic),
      control_(context.participant),
      eval_(context.participant),
      replay_(context.participant, options.replay_lost_after),
      checkpoints_(context.run_dir,
                   restored_ ? std::optional<uint64_t>(restored_->request_index()) : std::nullopt) {
  if (!restored_) return;
  const auto& snapshots = restored_->unacknowledged_snapshots();
  core_.Restore(restored_->request_index(), restored_->env_steps(),
                std::vector<msg::EvalSnapshot>(snapshots.begin(), snapshots.end()));
}

void LearnerService::Run() {
  const Clock::time_point started = Clock::now();
  stats_.Start(started);
  core_.Start(started);
  const config::RunConfig& config = context_.config;
  spdlog::info("learner: {} updates ({} backend, {} arm){}", core_.total_updates(),
               config.sac().backend(), config.sac().bypass_off() ? "baseline" : "bypass",
               restored_ ? ", resumed after " + std::to_string(core_.done()) : "");
  if (!restored_ || core_.WeightsDue()) PublishWeights();
  if (!restored_)
    for (uint64_t step : core_.InitialEvaluations()) QueueSnapshot(step, /*final=*/false);
  // A restored learner's queue holds the snapshots its checkpoint had not seen evaluated.
  if (!SendSnapshots()) return Halt();
  if (!core_.finished()) {
    if (!WaitForReader("replay", wire::kSampleRequestsTopic,
                       [this] { return requests_.MatchedReaders(); }))
      return Halt();
    requests_matched_ = true;
    for (const msg::SampleRequest& request : core_.OpenWindow(Clock::now()))
      requests_.Publish(request);
  }
  while (!core_.finished()) {
    TakeControl();
    if (core_.stopped()) {
      spdlog::info("learner: stopped after {} of {} updates", core_.done(), core_.total_updates());
      WriteCheckpoint();
      MaybePublishStats(/*force=*/true);
      return;
    }
    CheckReplay();
    const int replay_readers = requests_.MatchedReaders();
    if (core_.IdleLongEnoughToCut(Clock::now(), /*replay_reader_gone=*/replay_readers == 0))
      return Cut();
    MaybePublishStats(/*force=*/false);
    eval_.TakeResults(core_, std::chrono::milliseconds(0));
    eval_.Republish(core_);
    ResendOutstandingRequests(replay_readers);
    const auto waiting_since = Clock::now();
    std::optional<wire::Received<msg::SampleBatch>> received = batches_.Take(kPollInterval);
    stats_.AddWaiting(Clock::now() - waiting_since);
    if (!received) continue;
    const uint64_t index = received->message.request_index();
    if (!core_.Receive(std::move(received->message), Clock::now()))
      spdlog::warn("learner: dropped a batch for index {} (done {}, requested up to {})", index,
                   core_.done(), core_.requested_through());
    while (std::optional<msg::SampleBatch> batch = core_.TakeNext()) {
      Apply(*batch);
      if (core_.cut()) return;
    }
  }
  QueueSnapshot(static_cast<uint64_t>(config.total_steps()), /*final=*/true);
  if (!SendSnapshots()) return Halt();
  // The launcher waits for the final result: an evaluator that missed a snapshot gets it again.
  TakeControl();
  eval_.AwaitFinal(core_, kPollInterval, [this] {
    MaybePublishStats(/*force=*/false);
    TakeControl();
  });
  WriteCheckpoint();
  MaybePublishStats(/*force=*/true);
  spdlog::info("learner: done, {} updates ({} batches rejected)", core_.done(), core_.rejected());
}

void LearnerService::TakeControl() {
  if (context_.stop.load()) core_.Suspend(Clock::now(), /*by_host=*/true);
  control_.Take(core_, Clock::now(), [this] { WriteCheckpoint(); });
}

void LearnerService::CheckReplay() {
  const std::optional<std::string> lost = replay_.Lost(core_, Clock::now());
  if (!lost) return;
  spdlog::error("{}", *lost);
  WriteCheckpoint();
  control_.Stop(*lost);
  MaybePublishStats(/*force=*/true);
  throw std::runtime_error(*lost);
}

bool LearnerService::WaitForReader(const std::string& peer, const wire::TopicSpec& topic,
                                   const std::function<int()>& matched) {
  const DiscoveryWait::Spec reader{RoleName::Learner().str(), "the " + peer + "'s reader",
                                   topic.name, kMatchTimeout, "is the " + peer + " running?"};
  return WaitUntil(reader, [&] {
    if (matched() >= 1) return WaitStep::kCame;
    TakeControl();
    if (core_.stopped() || core_.suspended()) return WaitStep::kStopped;
    MaybePublishStats(/*force=*/false);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return WaitStep::kWaiting;
  });
}

void LearnerService::Halt() {
  if (core_.cut_requested()) return Cut();
  WriteCheckpoint();
}

void LearnerService::ResendOutstandingRequests(int replay_readers) {
  if (!requests_matched_) return;
  const std::vector<msg::SampleRequest> again =
      core_.RequestsToResend(Clock::now(), replay_readers);
  for (const msg::SampleRequest& request : again) requests_.Publish(request);
  if (!again.empty())
    spdlog::info("learner: asked again for {} outstanding requests from {} ({} replay readers)",
                 again.size(), core_.done() + 1, replay_readers);
}

void LearnerService::Apply(const msg::SampleBatch& batch) {
  trainer_.TrainOrReject(batch, core_);
  const LearnerCore::AfterIndex after = core_.FinishIndex(batch.env_steps(), Clock::now());
  if (after.request) requests_.Publish(*after.request);
  for (uint64_t step : after.evaluations) QueueSnapshot(step, /*final=*/false);
  if (!SendSnapshots()) {
    // Stopped: the loop writes the checkpoint once the batches that arrived are applied.
    if (core_.cut_requested()) Cut();
    return;
  }
  if (after.checkpoint) WriteCheckpoint();
  TakeControl();
  // The cut: weights version k are not out, so in lockstep neither actor nor replay can move.
  if (core_.CutsAfterIndex()) return Cut();
  if (after.weights) PublishWeights();
}

void LearnerService::PublishWeights() {
  weights_.Publish(trainer_.Weights(core_.done()));
  stats_.WeightsPublished(core_.done());
}

void LearnerService::QueueSnapshot(uint64_t env_step, bool final) {
  core_.QueueSnapshot(trainer_.Snapshot(env_step, final, core_.done()));
}

bool LearnerService::SendSnapshots() {
  return eval_.Send(core_, [this] {
    return WaitForReader("evaluator", wire::kEvalSnapshotsTopic,
                         [this] { return eval_.MatchedReaders(); });
  });
}

void LearnerService::Cut() {
  eval_.AwaitCut(core_, kPollInterval, [this] { MaybePublishStats(/*force=*/false); });
  WriteCheckpoint(/*force=*/true);
  control_.Cut(core_.done());
  MaybePublishStats(/*force=*/true);
  spdlog::info("learner: cut after {} of {} updates ({} snapshots left to evaluate)", core_.done(),
               core_.total_updates(), core_.unacknowledged_snapshots());
}

void LearnerService::WriteCheckpoint(bool force) {
  checkpoints_.Write(trainer_.backend(), core_, context_.config, force);
}

void LearnerService::MaybePublishStats(bool force) {
  const auto now = Clock::now();
  if (!force && !stats_.Due(now)) return;
  stats_out_.Publish(stats_.Take(now, trainer_, core_, checkpoints_, batches_.stats()));
}

}  // namespace unthrottle::learner
