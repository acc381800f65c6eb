#pragma once
// The names of the values in Stats.values (messages.proto) that another component reads: the
// role that publishes a value and every reader (the monitor, the launcher, TensorBoard, the
// study tools) use these constants, so a name is written once. Values only their own role
// reads back (its logs, a test of that role) may stay literal there.

namespace unthrottle::stats {

// Actors ("actor/<id>").
inline constexpr char kActorSteps[] = "actor_steps";  // steps taken
inline constexpr char kStepsPerS[] = "steps_per_s";
inline constexpr char kEpisodes[] = "episodes";
inline constexpr char kPolicyVersion[] = "policy_version";
// Updates between the policy acted with and the one the protocol would have by now.
inline constexpr char kPolicyLag[] = "policy_lag";
// 1 while the actor has taken every step its credit allows and waits for more or for STOP.
inline constexpr char kFinished[] = "finished";
inline constexpr char kCreditGaps[] = "credit_gaps";

// Replay.
inline constexpr char kSize[] = "size";
inline constexpr char kCapacity[] = "capacity";
inline constexpr char kInsertedTotal[] = "inserted_total";
inline constexpr char kCollectedTotal[] = "collected_total";
inline constexpr char kServed[] = "served";
inline constexpr char kMeasuredRatio[] = "measured_ratio";
inline constexpr char kLead[] = "lead";
inline constexpr char kRejectedBatches[] = "rejected_batches";  // also the learner's
inline constexpr char kDuplicateBatches[] = "duplicate_batches";
inline constexpr char kRejectedRequests[] = "rejected_requests";
inline constexpr char kStaleRequests[] = "stale_requests";
inline constexpr char kGapBatches[] = "gap_batches";
inline constexpr char kTransitionsGaps[] = "transitions_gaps";
inline constexpr char kTransitionsRejectedEnvelopes[] = "transitions_rejected_envelopes";
inline constexpr char kRequestsGaps[] = "requests_gaps";
inline constexpr char kRequestsRejectedEnvelopes[] = "requests_rejected_envelopes";
// Actors declared lost (silent too long, docs in deploy/dds/README.md), and batches refused
// because they went beyond the credit a lost actor that came back was cut back to.
inline constexpr char kActorsLost[] = "actors_lost";
inline constexpr char kBeyondCreditBatches[] = "beyond_credit_batches";

// Learner.
inline constexpr char kUpdates[] = "updates";  // request indices done
inline constexpr char kTotalUpdates[] = "total_updates";
inline constexpr char kUpdatesPerS[] = "updates_per_s";
inline constexpr char kWaitFrac[] = "wait_frac";
inline constexpr char kEnvSteps[] = "env_steps";
inline constexpr char kWeightsVersion[] = "weights_version";
inline constexpr char kUnexpectedBatches[] = "unexpected_batches";
inline constexpr char kBatchGaps[] = "batch_gaps";
inline constexpr char kBatchMalformed[] = "batch_malformed";
// Learner diagnostics (learner/diagnostics.h), means since the previous stats; the
// per-dimension ones carry a "/<dimension>" suffix.
inline constexpr char kAlpha[] = "alpha";
inline constexpr char kActorLoss[] = "actor_loss";
inline constexpr char kCriticLoss[] = "critic_loss";
inline constexpr char kAlphaLoss[] = "alpha_loss";
inline constexpr char kBypassGradRatio[] = "bypass_grad_ratio";
inline constexpr char kSatFrac[] = "sat_frac";
inline constexpr char kMaskFrac[] = "mask_frac";
inline constexpr char kWMean[] = "w_mean";
inline constexpr char kWAbs[] = "w_abs";
inline constexpr char kIntoWallFrac[] = "into_wall_frac";

// Evaluator.
inline constexpr char kEvaluations[] = "evaluations";
inline constexpr char kLastEvalS[] = "last_eval_s";

// The counters of refused input, summed by the monitor as the run's integrity.
inline constexpr const char* kRejectionCounters[] = {kRejectedBatches,
                                                     kDuplicateBatches,
                                                     kRejectedRequests,
                                                     kStaleRequests,
                                                     kUnexpectedBatches,
                                                     kBatchMalformed,
                                                     kTransitionsRejectedEnvelopes,
                                                     kRequestsRejectedEnvelopes,
                                                     kGapBatches,
                                                     kBeyondCreditBatches};
// The counters of messages lost on the wire (sequence gaps).
inline constexpr const char* kGapCounters[] = {kTransitionsGaps, kRequestsGaps, kBatchGaps,
                                               kCreditGaps};

}  // namespace unthrottle::stats
