#include "actors/blame_window.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace unthrottle::actors {

BlameWindow::BlameWindow(int obs_dim, int act_dim, const BlameRule& rule)
    : act_dim_(act_dim), rule_(rule), blame_(std::max(act_dim, 0)) {
  if (obs_dim <= 0 || act_dim <= 0) {
    throw std::invalid_argument("BlameWindow: obs_dim and act_dim must be positive (got " +
                                std::to_string(obs_dim) + ", " + std::to_string(act_dim) + ")");
  }
  if (rule.history < 0) {
    throw std::invalid_argument("BlameWindow: history must be >= 0 (got " +
                                std::to_string(rule.history) + ")");
  }
  if (rule.has_failures) ring_.assign(rule.history, Transition(obs_dim, act_dim));
}

void BlameWindow::Add(const Transition& transition, msg::TransitionBatch& out) {
  if (transition.action.size() != blame_.size() || transition.mean_action.size() != blame_.size() ||
      (!ring_.empty() && (transition.obs.size() != ring_[0].obs.size() ||
                          transition.next_obs.size() != ring_[0].next_obs.size()))) {
    throw std::invalid_argument("BlameWindow::Add: transition of env " +
                                std::to_string(transition.env_index) +
                                " does not have the window's dimensions");
  }
  if (!rule_.has_failures) {
    std::fill(blame_.begin(), blame_.end(), 1.0f);
    AppendTransition(transition, blame_.data(), out);
    return;
  }
  if (rule_.history == 0) {
    std::fill(blame_.begin(), blame_.end(), 0.0f);
    AppendTransition(transition, blame_.data(), out);
    return;
  }
  if (count_ == rule_.history) {
    std::fill(blame_.begin(), blame_.end(), 0.0f);
    AppendTransition(ring_[begin_], blame_.data(), out);
    begin_ = (begin_ + 1) % rule_.history;
    --count_;
  }
  ring_[(begin_ + count_) % rule_.history] = transition;
  ++count_;
}

void BlameWindow::Flush(msg::FailureKind failure, msg::TransitionBatch& out) {
  const bool failed = failure != msg::FAILURE_NONE;
  for (; count_ > 0; --count_) {
    const Transition& held = ring_[begin_];
    for (int d = 0; d < act_dim_; ++d) {
      const double magnitude = std::abs(static_cast<double>(held.mean_action[d]));
      blame_[d] = failed && rule_.a_on <= magnitude && magnitude <= 1.0 - rule_.delta;
    }
    AppendTransition(held, blame_.data(), out);
    begin_ = (begin_ + 1) % rule_.history;
  }
  begin_ = 0;
}

}  // namespace unthrottle::actors
