#include "replay/rate_limiter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace unthrottle::replay {

RateLimiter::RateLimiter(const RateLimiterOptions& options) : options_(options) {
  if (!(options.updates_per_step > 0) || !std::isfinite(options.updates_per_step)) {
    throw std::invalid_argument("rate limiter: updates_per_step must be positive and finite (got " +
                                std::to_string(options.updates_per_step) + ")");
  }
  if (options.max_step_lead == 0)
    throw std::invalid_argument("rate limiter: max_step_lead must be positive");
  if (options.total_steps == 0)
    throw std::invalid_argument("rate limiter: total_steps must be positive");
  if (options.num_actors == 0)
    throw std::invalid_argument("rate limiter: num_actors must be positive");
  state_.actor_inserted.assign(options.num_actors, 0);
  state_.actor_credit.assign(options.num_actors, 0);
  state_.actor_collected.assign(options.num_actors, 0);
  withdrawn_.assign(options.num_actors, false);
  Grant();
}

uint64_t RateLimiter::Withdraw(uint32_t actor_id) {
  if (withdrawn_[actor_id]) return 0;
  withdrawn_[actor_id] = true;
  uint64_t& credit = state_.actor_credit[actor_id];
  const uint64_t unused = credit - state_.actor_collected[actor_id];
  credit -= unused;
  granted_total_ -= unused;
  Grant();
  return unused;
}

void RateLimiter::Rejoin(uint32_t actor_id) {
  if (!withdrawn_[actor_id]) return;
  withdrawn_[actor_id] = false;
  Grant();
}

uint64_t RateLimiter::StepsToServe(uint64_t k) const {
  if (k == 0) return options_.learning_starts;
  const double ups = options_.updates_per_step;
  const double target = static_cast<double>(k);
  auto updates_after = [ups](uint64_t steps) {
    return std::floor(static_cast<double>(steps) * ups);
  };
  // Start from the real-number answer and correct the rounding both ways.
  uint64_t steps = static_cast<uint64_t>(std::ceil(target / ups));
  while (steps > 0 && updates_after(steps - 1) >= target) --steps;
  while (updates_after(steps) < target) ++steps;
  return options_.learning_starts + steps;
}

void RateLimiter::RecordRequest(uint64_t k) {
  if (!CanServe(k)) ++state_.learner_waits;
}

void RateLimiter::RecordInsert(uint32_t actor_id, uint64_t steps) {
  state_.inserted_total += steps;
  state_.actor_inserted[actor_id] += steps;
  RecordCollected(actor_id, state_.actor_inserted[actor_id]);
}

void RateLimiter::RecordCollected(uint32_t actor_id, uint64_t actor_steps) {
  uint64_t& collected = state_.actor_collected[actor_id];
  if (actor_steps <= collected) return;
  collected_total_ += actor_steps - collected;
  collected = actor_steps;
  uint64_t& credit = state_.actor_credit[actor_id];
  if (collected > credit) {
    granted_total_ += collected - credit;
    credit = collected;
  }
  if (collected == credit && !budget_exhausted()) ++state_.actor_waits;
}

void RateLimiter::RecordServe() {
  ++state_.served;
  Grant();
}

uint64_t RateLimiter::Allowance() const {
  return std::min(options_.total_steps,
                  StepsToServe(state_.served + 1) + options_.max_step_lead - 1);
}

double RateLimiter::MeasuredRatio() const {
  if (collected_total_ <= options_.learning_starts) return 0.0;
  return static_cast<double>(state_.served) /
         static_cast<double>(collected_total_ - options_.learning_starts);
}

double RateLimiter::Lead() const {
  return static_cast<double>(collected_total_) - static_cast<double>(options_.learning_starts) -
         static_cast<double>(state_.served) / options_.updates_per_step;
}

void RateLimiter::Grant() {
  const uint64_t allowance = Allowance();
  if (allowance <= granted_total_) return;
  const uint64_t room = allowance - granted_total_;
  std::vector<uint64_t>& credit = state_.actor_credit;
  auto unused = [this](uint32_t i) { return state_.actor_credit[i] - state_.actor_collected[i]; };

  std::vector<uint32_t> order;
  for (uint32_t i = 0; i < options_.num_actors; ++i)
    if (!withdrawn_[i]) order.push_back(i);
  // With every actor withdrawn the room waits for one to come back.
  if (order.empty()) return;
  const uint32_t n = static_cast<uint32_t>(order.size());
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return unused(a) != unused(b) ? unused(a) < unused(b) : a < b;
  });
  // Water-filling: raise the `members` least-credited actors to a common `level` of unused
  // credit, taking in the next actor whenever the group reaches its level.
  uint64_t level = unused(order[0]);
  uint64_t left = room;
  uint32_t members = 1;
  for (;;) {
    while (members < n && unused(order[members]) == level) ++members;
    if (members == n) break;
    const uint64_t step = unused(order[members]) - level;
    if (step > left / members) break;
    left -= step * members;
    level += step;
  }
  level += left / members;
  uint64_t remainder = left % members;
  for (uint32_t k = 0; k < members; ++k) credit[order[k]] += level - unused(order[k]);
  std::sort(order.begin(), order.begin() + members, [&](uint32_t a, uint32_t b) {
    return credit[a] != credit[b] ? credit[a] < credit[b] : a < b;
  });
  for (uint32_t k = 0; k < members && remainder > 0; ++k, --remainder) ++credit[order[k]];
  granted_total_ = allowance;
}

void RateLimiter::Restore(const State& state) {
  const uint32_t n = options_.num_actors;
  if (state.actor_inserted.size() != n || state.actor_credit.size() != n) {
    throw std::invalid_argument("rate limiter: state has " +
                                std::to_string(state.actor_inserted.size()) + " actors, the run " +
                                std::to_string(n));
  }
  State restored = state;
  if (restored.actor_collected.empty()) restored.actor_collected = restored.actor_inserted;
  if (restored.actor_collected.size() != n) {
    throw std::invalid_argument("rate limiter: state has collected steps of " +
                                std::to_string(restored.actor_collected.size()) +
                                " actors, the run " + std::to_string(n));
  }
  uint64_t inserted = 0;
  uint64_t granted = 0;
  uint64_t collected = 0;
  for (uint32_t i = 0; i < n; ++i) {
    if (restored.actor_collected[i] < restored.actor_inserted[i]) {
      throw std::invalid_argument("rate limiter: actor " + std::to_string(i) + " collected " +
                                  std::to_string(restored.actor_collected[i]) +
                                  " steps, fewer than its " +
                                  std::to_string(restored.actor_inserted[i]) + " inserted ones");
    }
    if (restored.actor_credit[i] < restored.actor_collected[i]) {
      throw std::invalid_argument("rate limiter: actor " + std::to_string(i) + " has credit " +
                                  std::to_string(restored.actor_credit[i]) + " below its " +
                                  std::to_string(restored.actor_collected[i]) + " collected steps");
    }
    inserted += restored.actor_inserted[i];
    granted += restored.actor_credit[i];
    collected += restored.actor_collected[i];
  }
  if (inserted != state.inserted_total) {
    throw std::invalid_argument("rate limiter: actors' inserted steps sum to " +
                                std::to_string(inserted) + ", inserted_total is " +
                                std::to_string(state.inserted_total));
  }
  state_ = std::move(restored);
  granted_total_ = granted;
  collected_total_ = collected;
  Grant();
}

}  // namespace unthrottle::replay
