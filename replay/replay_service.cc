#include "replay/replay_service.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/role_name.h"
#include "common/run_protocol.h"
#include "common/seconds.h"
#include "common/seeding.h"
#include "proto/unthrottle/stats_keys.h"
#include "proto/wire/error.h"
#include "proto/wire/topics.h"
#include "replay/snapshot.h"

namespace unthrottle::replay {
namespace {

using std::chrono::milliseconds;

constexpr auto kCreditRepublish = milliseconds(200);
constexpr auto kStatsEvery = milliseconds(1000);
constexpr auto kReaderWait = std::chrono::seconds(10);
constexpr auto kReaderLogEvery = std::chrono::seconds(1);
// The longest the loop sleeps on the wait set: it bounds how late ctx.stop is noticed.
constexpr auto kMaxIdle = milliseconds(10);
// Messages taken from one topic before looking at the others.
constexpr int kDrainLimit = 64;
// Rejections are logged in full this many times per kind, then every kLogEvery-th.
constexpr uint64_t kLogFirst = 20;
constexpr uint64_t kLogEvery = 1000;

bool ShouldLog(uint64_t count) { return count <= kLogFirst || count % kLogEvery == 0; }

bool SameCredit(const msg::Credit& a, const msg::Credit& b) {
  return a.max_actor_steps() == b.max_actor_steps() && a.inserted_total() == b.inserted_total() &&
         a.actor_inserted() == b.actor_inserted() && a.budget_exhausted() == b.budget_exhausted() &&
         a.actor_persisted() == b.actor_persisted() && a.collected_total() == b.collected_total() &&
         a.actor_collected() == b.actor_collected();
}

// Distinct for every start of a replay service (clock and process), never 0.
uint64_t NewInstance() {
  const uint64_t now =
      static_cast<uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  return DeriveSeed(now, SeedRole::kReplaySampler, static_cast<uint64_t>(::getpid())) | 1;
}

// How long Run waits for its last sample batches to be acknowledged before it returns.
constexpr auto kAckWait = std::chrono::seconds(5);

double WallTimeS() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

ReplayCore MakeCore(const RoleContext& context, const ReplayServiceOptions& options) {
  if (options.restore) {
    const std::filesystem::path snapshots_dir = SnapshotsDir(context.run_dir);
    if (std::optional<RestoredReplay> restored = RestoreNewest(snapshots_dir, context.config)) {
      const ReplayCore& core = restored->core;
      spdlog::info("replay: restored {} ({} rows, {} transitions, {} requests served)",
                   restored->snapshot.string(), core.table().size(),
                   core.limiter().inserted_total(), core.limiter().served());
      return std::move(restored->core);
    }
    spdlog::warn("replay: --restore, but no complete snapshot in {}; starting empty",
                 snapshots_dir.string());
  }
  return ReplayCore(context.config);
}

}  // namespace

ReplayService::ReplayService(const RoleContext& context, ReplayServiceOptions options)
    : context_(context),
      options_(options),
      core_(MakeCore(context, options)),
      transitions_(context.participant, wire::kTransitionsTopic),
      requests_(context.participant, wire::kSampleRequestsTopic),
      control_(context.participant, wire::kControlTopic),
      stats_in_(context.participant, wire::kStatsTopic, wire::ReaderKind::kObserver),
      batches_(context.participant, wire::kSampleBatchesTopic),
      control_out_(context.participant, wire::kControlTopic),
      credit_(context.participant, wire::kCreditTopic),
      stats_(context.participant, wire::kStatsTopic),
      waitset_(context.participant),
      steps_waitset_(context.participant),
      last_credit_(core_.num_actors()),
      instance_(NewInstance()),
      persisted_(core_.num_actors()),
      total_updates_(static_cast<uint64_t>(RunProtocol(context.config).total_updates())),
      resends_(RoleName::Replay().str(), Clock::now()) {
  // What a restored core holds came from a complete snapshot.
  for (uint32_t actor = 0; actor < core_.num_actors(); ++actor)
    persisted_[actor] = core_.limiter().actor_inserted(actor);
  credit_gate_.expected = static_cast<int>(core_.num_actors());
  waitset_.Attach(transitions_);
  waitset_.Attach(requests_);
  waitset_.Attach(control_);
  steps_waitset_.Attach(transitions_);
  steps_waitset_.Attach(control_);
}

void ReplayService::Run() {
  const Clock::time_point start = Clock::now();
  for (ReaderGate* gate : {&batches_gate_, &credit_gate_}) {
    gate->deadline = start + kReaderWait;
    gate->next_log = start + kReaderLogEvery;
  }
  next_credit_republish_ = start + kCreditRepublish;
  core_.StartWatch(start, options_.actor_start_grace);
  Clock::time_point next_stats = start + kStatsEvery;
  const double snapshot_every_s = context_.config.replay().snapshot_every_s();
  const auto snapshot_every =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(snapshot_every_s));
  Clock::time_point next_snapshot = start + snapshot_every;

  spdlog::info(
      "replay: serving (capacity {}, learning_starts {}, updates_per_step {}, "
      "max_step_lead {}, total_steps {}, {} actors)",
      core_.table().capacity(), core_.limiter().options().learning_starts,
      core_.limiter().options().updates_per_step, core_.limiter().options().max_step_lead,
      core_.limiter().options().total_steps, core_.num_actors());
  for (;;) {
    if (context_.stop.load()) {
      FinishForResume("on the way out", options_.snapshot_on_stop);
      spdlog::info("replay: stopped by the host");
      return;
    }
    Clock::time_point wake = std::min(next_credit_republish_, next_stats);
    if (snapshot_every_s > 0) wake = std::min(wake, next_snapshot);
    const Clock::duration idle =
        std::clamp<Clock::duration>(wake - Clock::now(), Clock::duration::zero(), kMaxIdle);
    const Ending ending = ReceiveOnce(idle);
    if (ending == Ending::kStop) {
      PublishStats();
      spdlog::info("replay: stopped by Control STOP");
      return;
    }
    if (ending == Ending::kCut) {
      FinishForResume("cut", /*snapshot=*/true);
      spdlog::info("replay: stopped by the learner's cut");
      return;
    }
    ServeReady();
    const Clock::time_point now = Clock::now();
    DeclareLost(now);
    PublishCredits(now);
    resends_.LogIfDue(now);
    if (now >= next_stats) {
      PublishStats();
      next_stats = now + kStatsEvery;
    }
    if (snapshot_every_s > 0 && now >= next_snapshot) {
      TakeSnapshot("periodic");
      next_snapshot = Clock::now() + snapshot_every;
    }
  }
}

ReplayService::Ending ReplayService::ReceiveOnce(Clock::duration idle) {
  bool received = false;
  for (int i = 0; i < kDrainLimit; ++i) {
    std::optional<wire::Received<msg::TransitionBatch>> batch = transitions_.Poll();
    if (!batch) break;
    HandleBatch(*batch);
    received = true;
  }
  for (int i = 0; i < kDrainLimit; ++i) {
    std::optional<wire::Received<msg::SampleRequest>> request = requests_.Poll();
    if (!request) break;
    HandleRequest(*request);
    received = true;
  }
  while (std::optional<wire::Received<msg::Stats>> stats = stats_in_.Poll()) {
    if (const std::optional<RoleName> role = RoleName::Parse(stats->message.role()))
      HeardFrom(*role, Clock::now());
  }
  while (std::optional<wire::Received<msg::Control>> control = control_.Poll()) {
    const Ending ending = HandleControl(control->message);
    if (ending != Ending::kNone) return ending;
    received = true;
  }
  if (!received) (core_.WaitsForSteps() ? steps_waitset_ : waitset_).Wait(idle);
  return Ending::kNone;
}

void ReplayService::HeardFrom(const RoleName& role, Clock::time_point now) {
  if (role.kind() == RoleKind::kLearner) learner_heard_ = now;
  if (!role.is_actor() || role.actor_id() >= core_.num_actors()) return;
  if (core_.HeardFrom(role.actor_id(), now))
    spdlog::warn("replay: {} is back after it was declared lost; it gets credit again", role.str());
}

void ReplayService::DeclareLost(Clock::time_point now) {
  for (const ReplayCore::LostActor& lost : core_.DeclareLost(now, options_.actor_lost_after)) {
    spdlog::warn(
        "replay: {} {}: declared lost; its {} unused steps of credit go to the other actors",
        RoleName::Actor(lost.actor_id).str(),
        lost.never_heard ? fmt::format("not heard from within {:.0f} s of the replay's start",
                                       Seconds(options_.actor_start_grace))
                         : fmt::format("silent for {:.0f} s (no batch, no stats)",
                                       Seconds(options_.actor_lost_after)),
        lost.credit_returned);
  }
  if (!learner_heard_ || now - *learner_heard_ < options_.learner_lost_after ||
      core_.limiter().served() >= total_updates_)
    return;
  const std::string why =
      fmt::format("the learner was silent for {:.0f} s", Seconds(now - *learner_heard_)) +
      " (no sample request, no stats) with " + std::to_string(core_.limiter().served()) + " of " +
      std::to_string(total_updates_) +
      " updates served: taken for lost (its process or the network to its host is gone); the "
      "run stops";
  spdlog::error("replay: {}", why);
  msg::Control stop;
  stop.set_command(msg::Control::COMMAND_STOP);
  stop.set_reason("replay: " + why);
  try {
    control_out_.Publish(stop);
    control_out_.WaitForAcknowledgments(kAckWait);
  } catch (const wire::WireError& error) {
    spdlog::warn("replay: STOP not published: {}", error.what());
  }
  PublishStats();
  throw std::runtime_error("replay: " + why);
}

void ReplayService::HandleBatch(const wire::Received<msg::TransitionBatch>& received) {
  if (received.message.actor_id() < core_.num_actors())
    HeardFrom(RoleName::Actor(received.message.actor_id()), Clock::now());
  const ReplayCounters before = core_.counters();
  const AdmitResult result = core_.Admit(received.message);
  const ReplayCounters& counters = core_.counters();
  switch (result.admission) {
    case Admission::kInserted:
      ServeReady();
      return;
    case Admission::kRejected:
      if (counters.gap_batches > before.gap_batches) {
        resends_.Add("batches refused for a hole before them (their actor sends it again)");
      } else if (counters.beyond_credit_batches > before.beyond_credit_batches) {
        if (ShouldLog(counters.beyond_credit_batches))
          spdlog::warn("replay: refused transitions batch #{} from {}: {}", received.sequence,
                       received.sender, result.reason);
      } else if (ShouldLog(counters.rejected_batches)) {
        spdlog::warn("replay: rejected transitions batch #{} from {} (rejection {}): {}",
                     received.sequence, received.sender, counters.rejected_batches, result.reason);
      }
      return;
    case Admission::kDuplicate:
      resends_.Add("duplicate batches refused (sent again)");
      return;
  }
}

void ReplayService::HandleRequest(const wire::Received<msg::SampleRequest>& received) {
  HeardFrom(RoleName::Learner(), Clock::now());
  if (std::optional<std::string> problem = core_.AddRequest(received.message)) {
    const ReplayCounters& counters = core_.counters();
    if (ShouldLog(counters.rejected_requests + counters.stale_requests))
      spdlog::warn("replay: ignored a sample request from {}: {}", received.sender, *problem);
    return;
  }
  ServeReady();
}

ReplayService::Ending ReplayService::HandleControl(const msg::Control& control) {
  switch (control.command()) {
    case msg::Control::COMMAND_STOP:
      return Ending::kStop;
    case msg::Control::COMMAND_CUT:
      spdlog::info("replay: the learner cut the run after update {} ({} served)", control.update(),
                   core_.limiter().served());
      return Ending::kCut;
    case msg::Control::COMMAND_SNAPSHOT:
      TakeSnapshot("requested");
      return Ending::kNone;
    default:
      return Ending::kNone;
  }
}

bool ReplayService::GateOpen(ReaderGate& gate, int matched, Clock::time_point now) {
  if (gate.open) return true;
  if (matched >= gate.expected) {
    gate.open = true;
  } else if (now >= gate.deadline) {
    spdlog::warn("replay: {} of {} {} readers matched after {} s; publishing anyway", matched,
                 gate.expected, gate.topic,
                 std::chrono::duration_cast<std::chrono::seconds>(kReaderWait).count());
    gate.open = true;
  } else if (now >= gate.next_log) {
    spdlog::info("replay: waiting for {} readers: {} of {} matched", gate.topic, matched,
                 gate.expected);
    gate.next_log = now + kReaderLogEvery;
  }
  return gate.open;
}

void ReplayService::ServeReady() {
  if (!batches_gate_.open && !GateOpen(batches_gate_, batches_.MatchedReaders(), Clock::now()))
    return;
  while (core_.ServeNext(&batch_)) {
    try {
      batches_.Publish(batch_);
    } catch (const wire::WireError& error) {
      ++publish_failures_;
      spdlog::error("replay: sample batch {} not published: {}", batch_.request_index(),
                    error.what());
    }
  }
}

void ReplayService::PublishCredits(Clock::time_point now) {
  if (!credit_gate_.open && !GateOpen(credit_gate_, credit_.MatchedReaders(), now)) return;
  const bool republish = now >= next_credit_republish_;
  if (republish) next_credit_republish_ = now + kCreditRepublish;
  for (uint32_t actor = 0; actor < core_.num_actors(); ++actor) {
    std::optional<msg::Credit>& last = last_credit_[actor];
    msg::Credit credit = core_.CreditFor(actor);
    credit.set_replay_instance(instance_);
    credit.set_actor_persisted(persisted_[actor]);
    if (last && SameCredit(*last, credit) && !republish) continue;
    try {
      credit_.Publish(credit);
      last = std::move(credit);
    } catch (const wire::WireError& error) {
      ++publish_failures_;
      spdlog::error("replay: credit for actor {} not published: {}", actor, error.what());
    }
  }
}

void ReplayService::PublishStats() {
  const RateLimiter& limiter = core_.limiter();
  const ReplayCounters& counters = core_.counters();
  msg::Stats stats;
  stats.set_role(RoleName::Replay().str());
  stats.set_wall_time_s(WallTimeS());
  auto& values = *stats.mutable_values();
  values[stats::kSize] = static_cast<double>(core_.table().size());
  values[stats::kCapacity] = static_cast<double>(core_.table().capacity());
  values[stats::kInsertedTotal] = static_cast<double>(limiter.inserted_total());
  values[stats::kCollectedTotal] = static_cast<double>(limiter.collected_total());
  values["rows_inserted"] = static_cast<double>(core_.table().cursor().rows_inserted);
  values[stats::kServed] = static_cast<double>(limiter.served());
  values["pending_requests"] = static_cast<double>(core_.pending_requests());
  values[stats::kMeasuredRatio] = limiter.MeasuredRatio();
  values[stats::kLead] = limiter.Lead();
  values["allowance"] = static_cast<double>(limiter.Allowance());
  values["granted_total"] = static_cast<double>(limiter.granted_total());
  values["budget_exhausted"] = limiter.budget_exhausted() ? 1.0 : 0.0;
  values["learner_waits"] = static_cast<double>(limiter.learner_waits());
  values["actor_waits"] = static_cast<double>(limiter.actor_waits());
  values["accepted_batches"] = static_cast<double>(counters.accepted_batches);
  values[stats::kRejectedBatches] = static_cast<double>(counters.rejected_batches);
  values[stats::kDuplicateBatches] = static_cast<double>(counters.duplicate_batches);
  values[stats::kRejectedRequests] = static_cast<double>(counters.rejected_requests);
  values[stats::kStaleRequests] = static_cast<double>(counters.stale_requests);
  values[stats::kGapBatches] = static_cast<double>(counters.gap_batches);
  values["repeated_requests"] = static_cast<double>(counters.repeated_requests);
  values["skipped_requests"] = static_cast<double>(counters.skipped_requests);
  values[stats::kTransitionsGaps] = static_cast<double>(transitions_.stats().gaps);
  values[stats::kTransitionsRejectedEnvelopes] =
      static_cast<double>(transitions_.stats().rejected());
  values[stats::kRequestsGaps] = static_cast<double>(requests_.stats().gaps);
  values[stats::kRequestsRejectedEnvelopes] = static_cast<double>(requests_.stats().rejected());
  values["snapshots"] = static_cast<double>(snapshots_taken_);
  values["snapshot_failures"] = static_cast<double>(snapshot_failures_);
  values["publish_failures"] = static_cast<double>(publish_failures_);
  values[stats::kActorsLost] = static_cast<double>(core_.actors_lost());
  values[stats::kBeyondCreditBatches] = static_cast<double>(counters.beyond_credit_batches);
  try {
    stats_.Publish(stats);
  } catch (const wire::WireError& error) {
    ++publish_failures_;
    spdlog::warn("replay: stats not published: {}", error.what());
  }
}

void ReplayService::TakeSnapshot(const char* why) {
  const Clock::time_point start = Clock::now();
  try {
    const std::filesystem::path folder = WriteSnapshot(core_, SnapshotsDir(context_.run_dir));
    ++snapshots_taken_;
    for (uint32_t actor = 0; actor < core_.num_actors(); ++actor)
      persisted_[actor] = core_.limiter().actor_inserted(actor);
    spdlog::info("replay: snapshot ({}) {} of {} rows, {} transitions in {:.3f} s", why,
                 folder.string(), core_.table().size(), core_.limiter().inserted_total(),
                 Seconds(Clock::now() - start));
  } catch (const SnapshotError& error) {
    ++snapshot_failures_;
    spdlog::error("replay: snapshot ({}) failed: {}", why, error.what());
  }
}

void ReplayService::FinishForResume(const char* why, bool snapshot) {
  if (snapshot) TakeSnapshot(why);
  if (!batches_.WaitForAcknowledgments(kAckWait))
    spdlog::warn("replay: the last sample batches were not acknowledged within {} s",
                 std::chrono::duration_cast<std::chrono::seconds>(kAckWait).count());
  PublishStats();
}

}  // namespace unthrottle::replay
