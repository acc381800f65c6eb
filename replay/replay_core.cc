#include "replay/replay_core.h"

#include <algorithm>
#include <stdexcept>

#include "common/seeding.h"

namespace unthrottle::replay {
namespace {

BatchSpec SpecOf(const config::RunConfig& config) {
  if (!config.env().has_obs_dim() || !config.env().has_act_dim() || config.env().obs_dim() <= 0 ||
      config.env().act_dim() <= 0) {
    throw std::invalid_argument(
        "replay: env.obs_dim and env.act_dim must be set in the run config (the launcher fills "
        "them in from the environment)");
  }
  BatchSpec spec;
  spec.obs_dim = static_cast<uint32_t>(config.env().obs_dim());
  spec.act_dim = static_cast<uint32_t>(config.env().act_dim());
  spec.num_actors = static_cast<uint32_t>(config.actor().num_actors());
  spec.envs_per_actor = static_cast<uint32_t>(config.actor().envs_per_actor());
  return spec;
}

TableOptions TableOptionsOf(const config::RunConfig& config, const BatchSpec& spec) {
  if (config.replay().capacity() <= 0)
    throw std::invalid_argument("replay: replay.capacity must be positive");
  TableOptions options;
  options.capacity = static_cast<uint64_t>(config.replay().capacity());
  options.obs_dim = spec.obs_dim;
  options.act_dim = spec.act_dim;
  options.sampler_seed = DeriveSeed(config.seed(), SeedRole::kReplaySampler);
  return options;
}

RateLimiterOptions LimiterOptionsOf(const config::RunConfig& config) {
  if (config.replay().learning_starts() < 0 || config.replay().max_step_lead() <= 0 ||
      config.total_steps() <= 0 || config.actor().num_actors() <= 0) {
    throw std::invalid_argument(
        "replay: replay.learning_starts must be >= 0 and replay.max_step_lead, total_steps and "
        "actor.num_actors positive");
  }
  RateLimiterOptions options;
  options.learning_starts = static_cast<uint64_t>(config.replay().learning_starts());
  options.updates_per_step = config.replay().updates_per_step();
  options.max_step_lead = static_cast<uint64_t>(config.replay().max_step_lead());
  options.total_steps = static_cast<uint64_t>(config.total_steps());
  options.num_actors = static_cast<uint32_t>(config.actor().num_actors());
  return options;
}

}  // namespace

ReplayCore::ReplayCore(const config::RunConfig& config)
    : spec_(SpecOf(config)),
      table_(TableOptionsOf(config, spec_)),
      repeat_sampler_(DeriveSeed(config.seed(), SeedRole::kReplaySampler, /*actor_id=*/1)),
      limiter_(LimiterOptionsOf(config)),
      liveness_(limiter_.options().num_actors) {}

AdmitResult ReplayCore::Admit(const msg::TransitionBatch& batch) {
  if (std::optional<std::string> problem = ValidateBatch(batch, spec_)) {
    ++counters_.rejected_batches;
    return {Admission::kRejected, *problem};
  }
  const uint32_t actor = batch.actor_id();
  const uint64_t count = batch.count();
  const uint64_t stored = limiter_.actor_inserted(actor);
  if (batch.has_sent_before() && batch.sent_before() > stored) {
    ++counters_.gap_batches;
    return {Admission::kRejected,
            std::to_string(count) + " transitions of actor " + std::to_string(actor) +
                " after its first " + std::to_string(batch.sent_before()) + ", but " +
                std::to_string(stored) + " are stored: the ones between are missing"};
  }
  if (batch.has_sent_before() ? batch.sent_before() < stored
                              : stored + count > batch.actor_steps()) {
    ++counters_.duplicate_batches;
    return {Admission::kDuplicate,
            std::to_string(count) + " transitions of actor " + std::to_string(actor) +
                " sent after " + std::to_string(batch.actor_steps()) + " steps, of which " +
                std::to_string(stored) + " are stored already: the batch repeats stored ones"};
  }
  if (liveness_[actor].credit_cut_back && batch.actor_steps() > limiter_.actor_credit(actor)) {
    ++counters_.beyond_credit_batches;
    return {Admission::kRejected,
            "actor " + std::to_string(actor) + " reports " + std::to_string(batch.actor_steps()) +
                " steps, beyond the " + std::to_string(limiter_.actor_credit(actor)) +
                " of its credit since it was declared lost: refused (it starts over from the " +
                std::to_string(stored) + " transitions stored)"};
  }
  const uint64_t total_steps = limiter_.options().total_steps;
  if (limiter_.inserted_total() + count > total_steps) {
    ++counters_.rejected_batches;
    return {Admission::kRejected,
            std::to_string(count) + " transitions of actor " + std::to_string(actor) +
                " would take the run past total_steps " + std::to_string(total_steps) + " (" +
                std::to_string(limiter_.inserted_total()) + " stored)"};
  }
  const uint64_t reported = std::max(batch.actor_steps(), limiter_.actor_collected(actor));
  if (limiter_.collected_total() - limiter_.actor_collected(actor) + reported > total_steps) {
    ++counters_.rejected_batches;
    return {Admission::kRejected,
            "actor " + std::to_string(actor) + " reports " + std::to_string(batch.actor_steps()) +
                " steps, which would take the run past total_steps " + std::to_string(total_steps) +
                " (" + std::to_string(limiter_.collected_total()) + " collected)"};
  }
  table_.Insert(batch);
  limiter_.RecordInsert(actor, count);
  limiter_.RecordCollected(actor, batch.actor_steps());
  ++counters_.accepted_batches;
  return {Admission::kInserted, {}};
}

std::optional<std::string> ReplayCore::AddRequest(const msg::SampleRequest& request) {
  const uint64_t k = request.request_index();
  if (k == 0 || request.batch_size() == 0 || request.batch_size() > kMaxSampleBatchSize) {
    ++counters_.rejected_requests;
    return "sample request " + std::to_string(k) + " with batch_size " +
           std::to_string(request.batch_size()) +
           ": request_index must be >= 1 and batch_size in [1, " +
           std::to_string(kMaxSampleBatchSize) + "]";
  }
  if (request.repeat() && k <= last_served_index_) {
    repeats_.emplace(k, request.batch_size());
    return std::nullopt;
  }
  // Asked again for what is about to be served anyway.
  if (request.repeat() && pending_.count(k) > 0) return std::nullopt;
  if (k <= last_served_index_ || pending_.count(k) > 0) {
    ++counters_.stale_requests;
    return "sample request " + std::to_string(k) + " was already " +
           (k <= last_served_index_ ? "served" : "received");
  }
  limiter_.RecordRequest(k);
  pending_.emplace(k, request.batch_size());
  return std::nullopt;
}

bool ReplayCore::ServeNext(msg::SampleBatch* out) {
  if (table_.size() == 0) return false;
  if (!repeats_.empty()) {
    const auto [k, batch_size] = *repeats_.begin();
    repeats_.erase(repeats_.begin());
    table_.Sample(k, batch_size, repeat_sampler_, out);
    out->set_env_steps(limiter_.collected_total());
    ++counters_.repeated_requests;
    return true;
  }
  if (pending_.empty()) return false;
  const auto [k, batch_size] = *pending_.begin();
  while (limiter_.served() + 1 < k) {
    limiter_.RecordServe();
    ++counters_.skipped_requests;
    last_served_index_ = limiter_.served();
  }
  if (!limiter_.CanServe(k)) return false;
  table_.Sample(k, batch_size, out);
  out->set_env_steps(limiter_.collected_total());
  limiter_.RecordServe();
  pending_.erase(pending_.begin());
  last_served_index_ = k;
  return true;
}

bool ReplayCore::WaitsForSteps() const {
  return repeats_.empty() && (table_.size() == 0 || !limiter_.CanServe(limiter_.served() + 1));
}

void ReplayCore::StartWatch(Clock::time_point now, Clock::duration start_grace) {
  for (Liveness& actor : liveness_) actor.expected_by = now + start_grace;
}

bool ReplayCore::HeardFrom(uint32_t actor_id, Clock::time_point now) {
  Liveness& actor = liveness_[actor_id];
  actor.heard = now;
  if (!actor.lost) return false;
  actor.lost = false;
  limiter_.Rejoin(actor_id);
  return true;
}

std::vector<ReplayCore::LostActor> ReplayCore::DeclareLost(Clock::time_point now,
                                                           Clock::duration after) {
  std::vector<LostActor> declared;
  for (uint32_t id = 0; id < num_actors(); ++id) {
    Liveness& actor = liveness_[id];
    const bool silent =
        actor.heard ? now - *actor.heard >= after : actor.expected_by && now >= *actor.expected_by;
    if (actor.lost || !silent) continue;
    actor.lost = true;
    actor.credit_cut_back = true;
    ++actors_lost_;
    declared.push_back({id, limiter_.Withdraw(id), !actor.heard});
  }
  return declared;
}

msg::Credit ReplayCore::CreditFor(uint32_t actor_id) const {
  msg::Credit credit;
  credit.set_actor_id(actor_id);
  credit.set_max_actor_steps(limiter_.actor_credit(actor_id));
  credit.set_inserted_total(limiter_.inserted_total());
  credit.set_actor_inserted(limiter_.actor_inserted(actor_id));
  credit.set_collected_total(limiter_.collected_total());
  credit.set_actor_collected(limiter_.actor_collected(actor_id));
  credit.set_budget_exhausted(limiter_.budget_exhausted());
  return credit;
}

ReplayCore::State ReplayCore::state() const {
  return State{limiter_.state(), counters_, pending_, last_served_index_};
}

void ReplayCore::Restore(const State& state) {
  limiter_.Restore(state.limiter);
  counters_ = state.counters;
  pending_ = state.pending_requests;
  last_served_index_ = state.last_served_index;
}

}  // namespace unthrottle::replay
