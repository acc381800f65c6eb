#include "actors/blame_window.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace unthrottle::actors {

BlameWindow::BlameWindow(int obs_dim, int act_dim, const BlameRule& rule)
    : obs_dim_(obs_dim), act_dim_(act_dim), rule_(rule), blame_(std::max(act_dim, 0)) {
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
  if (!Fits(transition)) {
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

bool BlameWindow::Fits(const Transition& transition) const {
  const size_t obs_dim = static_cast<size_t>(obs_dim_), act_dim = static_cast<size_t>(act_dim_);
  return transition.obs.size() == obs_dim && transition.next_obs.size() == obs_dim &&
         transition.action.size() == act_dim && transition.mean_action.size() == act_dim;
}

std::vector<Transition> BlameWindow::Held() const {
  std::vector<Transition> held;
  held.reserve(count_);
  for (int i = 0; i < count_; ++i) held.push_back(ring_[(begin_ + i) % rule_.history]);
  return held;
}

std::string BlameWindow::HeldProblem(const std::vector<Transition>& held) const {
  const int limit = rule_.has_failures ? rule_.history : 0;
  if (static_cast<int>(held.size()) > limit) {
    return std::to_string(held.size()) + " held transitions, the blame window holds at most " +
           std::to_string(limit);
  }
  for (size_t i = 0; i < held.size(); ++i) {
    if (!Fits(held[i]))
      return "held transition " + std::to_string(i) + " does not have the window's dimensions";
  }
  return "";
}

void BlameWindow::Hold(const std::vector<Transition>& held) {
  if (const std::string problem = HeldProblem(held); !problem.empty())
    throw std::invalid_argument("BlameWindow::Hold: " + problem);
  begin_ = 0;
  count_ = static_cast<int>(held.size());
  std::copy(held.begin(), held.end(), ring_.begin());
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
