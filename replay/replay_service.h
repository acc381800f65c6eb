#pragma once
// The replay role: ReplayCore on the wire. Takes transition batches and sample requests,
// publishes sample batches, actors' credit and stats, and snapshots (replay/snapshot.h).
//
// Protocol (docs/ARCHITECTURE.md "The run protocol"): request k is served once
// collected_total >= ls + ceil(k/ups), with env_steps = collected_total at that moment
// (replay/rate_limiter.h: the steps actors reported, not the rows stored); each
// actor's Credit is published whenever it changes and all of them again every 200 ms (a
// restarted actor learns where it stands); before the first sample batch it waits for 1
// matched reader, before the first credit for num_actors, each at most 10 s, logging while it
// waits. While no request can be served before more steps come (ReplayCore::WaitsForSteps) it
// does not wake for requests: it takes them with the next transition batch, or within 10 ms
// (its longest sleep). Stats about once per second. Batches an actor sent again (duplicates,
// refused) and batches after a hole (refused until the actor sends the missing ones) are expected
// after a delay or a loss: counted on stats (duplicate_batches, gap_batches) and logged as one line
// per IntervalTally::kInterval, not one warning each.
//
// Snapshots go to <run_dir>/replay_snapshots/: on Control SNAPSHOT, every
// replay.snapshot_every_s seconds when positive, on Control CUT (the learner cut the run for
// a resume: the snapshot is this role's resume state, and Run returns), and on the way out
// when ctx.stop ends the run and ReplayServiceOptions::snapshot_on_stop is set. A snapshot
// that fails is logged and counted; the replay goes on. Before Run returns on CUT or ctx.stop
// it waits (at most 5 s) until the sample batches it served are acknowledged, so that the
// learner's cut and this snapshot agree on what was served.
//
// Lost roles (deploy/dds/README.md "Network faults" says why these times):
// - An actor heard from once (a batch on `transitions`, or its stats, which it publishes
//   about once a second from its start until it ends) and then silent for actor_lost_after
//   (10 s), or not heard from within actor_start_grace (60 s) of Run's start, is declared
//   lost: logged, counted (actors_lost), and its unused credit goes to the other
//   actors, so the run completes without it. Heard from again (a network that came back, a
//   restarted process), it takes part again; steps it reports beyond the credit it was cut
//   back to are refused (beyond_credit_batches) and it starts over from what is stored
//   (ReplayCore::DeclareLost).
// - The learner heard from once (a sample request, or its stats) and then silent for
//   learner_lost_after (dds.replay_learner_lost_after_s, 60 s) while updates are still to be
//   served is taken for lost: the run cannot go on without it. The replay publishes Control
//   STOP with the reason (every role that hears it ends and logs it; the launcher reports it
//   as the run's error), and Run throws std::runtime_error with the same message.
//
// Each credit carries replay_instance (one value per start of this service) and
// actor_persisted (the actor's transitions in the newest snapshot this service wrote or
// restored), so actors know what a restarted replay lacks (actors/resend_log.h).

#include <chrono>
#include <cstdint>
#include <optional>
#include <vector>

#include "common/interval_tally.h"
#include "common/role_context.h"
#include "common/role_name.h"
#include "common/run_config.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/waitset.h"
#include "replay/replay_core.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::replay {

struct ReplayServiceOptions {
  // Resume from the newest complete snapshot in <run_dir>/replay_snapshots/ (start empty,
  // with a warning, when there is none).
  bool restore = false;
  // Snapshot when Run returns because ctx.stop was set. The process main sets it: there only
  // SIGINT/SIGTERM set ctx.stop. A Control STOP (a finished run) never snapshots.
  bool snapshot_on_stop = false;
  // How long an actor, or the learner, may be silent before it is taken for lost (above);
  // the learner's from dds.replay_learner_lost_after_s where the options are built from the
  // config (replay/main.cc, deploy/embedded_host.cc).
  std::chrono::steady_clock::duration actor_lost_after = std::chrono::seconds(10);
  std::chrono::steady_clock::duration actor_start_grace = std::chrono::seconds(60);
  std::chrono::steady_clock::duration learner_lost_after =
      ReplayLearnerLostAfter(config::RunConfig::default_instance());
};

class ReplayService {
 public:
  // Builds (or restores) the table and creates the endpoints. Throws std::invalid_argument
  // for a config the table cannot use, SnapshotError when restoring finds snapshots but none
  // loads, wire::WireError when an endpoint cannot be created.
  explicit ReplayService(const RoleContext& context, ReplayServiceOptions options = {});

  // Serves until a Control STOP arrives or ctx.stop is set; returns then. Throws
  // std::runtime_error when the learner is taken for lost (above).
  void Run();

 private:
  using Clock = std::chrono::steady_clock;

  // Before the first publish on a topic, waits (without blocking the loop) until its expected
  // readers are matched or a deadline passes.
  struct ReaderGate {
    const char* topic;
    int expected;
    Clock::time_point deadline;
    Clock::time_point next_log;
    bool open = false;
  };

  enum class Ending { kNone, kStop, kCut };
  // The sender of a batch, a request or stats was heard from now.
  void HeardFrom(const RoleName& role, Clock::time_point now);
  // Declares actors silent for actor_lost_after lost; throws when the learner is lost.
  void DeclareLost(Clock::time_point now);
  // Handles what is there on the three topics, waiting on them up to `idle` when nothing
  // is; returns what ends the run, if a Control STOP or CUT arrived.
  Ending ReceiveOnce(Clock::duration idle);
  void HandleBatch(const wire::Received<msg::TransitionBatch>& received);
  void HandleRequest(const wire::Received<msg::SampleRequest>& received);
  Ending HandleControl(const msg::Control& control);
  void ServeReady();
  void PublishCredits(Clock::time_point now);
  void PublishStats();
  void TakeSnapshot(const char* why);
  // Snapshots (when `snapshot`) and waits for the served batches to be acknowledged.
  void FinishForResume(const char* why, bool snapshot);
  // Whether `gate` is open, opening it when `matched` readers suffice or its deadline passed.
  bool GateOpen(ReaderGate& gate, int matched, Clock::time_point now);

  const RoleContext& context_;
  ReplayServiceOptions options_;
  ReplayCore core_;
  wire::Subscriber<msg::TransitionBatch> transitions_;
  wire::Subscriber<msg::SampleRequest> requests_;
  wire::Subscriber<msg::Control> control_;
  // Every role's stats, as an observer: which actors, and whether the learner, are alive.
  wire::Subscriber<msg::Stats> stats_in_;
  wire::Publisher<msg::SampleBatch> batches_;
  wire::Publisher<msg::Control> control_out_;  // STOP when the learner is lost
  wire::Publisher<msg::Credit> credit_;
  wire::Publisher<msg::Stats> stats_;
  wire::WaitSet waitset_;  // transitions, requests, control
  // transitions and control: while the core waits for steps (ReplayCore::WaitsForSteps) a
  // request cannot be served, and in lockstep one arrives every step while the learner is
  // still to publish its weights, the step's critical path; it is taken with the next batch.
  wire::WaitSet steps_waitset_;

  ReaderGate batches_gate_{"sample_batches", 1, {}, {}};
  ReaderGate credit_gate_{"credit", 1, {}, {}};
  std::vector<std::optional<msg::Credit>> last_credit_;
  Clock::time_point next_credit_republish_;
  msg::SampleBatch batch_;           // reused for every served request
  uint64_t instance_ = 0;            // Credit.replay_instance
  std::vector<uint64_t> persisted_;  // per actor: transitions in the newest snapshot
  uint64_t snapshots_taken_ = 0;
  uint64_t snapshot_failures_ = 0;
  uint64_t publish_failures_ = 0;
  std::optional<Clock::time_point> learner_heard_;  // nullopt: never
  const uint64_t total_updates_;                    // RunProtocol::total_updates
  // Batches an actor sent again (duplicates) or after a loss (holes): expected, logged per
  // interval.
  IntervalTally resends_;
};

}  // namespace unthrottle::replay
