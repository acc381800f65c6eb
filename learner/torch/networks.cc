#include "learner/torch/networks.h"

#include <cmath>
#include <string>

namespace unthrottle::learner {
namespace {

// Linear layers obs -> hidden[0] -> ... registered as "0", "1", ... in `list`.
std::vector<torch::nn::Linear> MakeHidden(torch::nn::ModuleList& list, int in,
                                          const std::vector<int>& hidden) {
  std::vector<torch::nn::Linear> layers;
  for (int size : hidden) {
    layers.emplace_back(torch::nn::LinearOptions(in, size));
    list->push_back(layers.back());
    in = size;
  }
  return layers;
}

torch::Tensor RunHidden(const std::vector<torch::nn::Linear>& layers, torch::Tensor x) {
  for (auto layer : layers) x = torch::relu(layer->forward(x));
  return x;
}

}  // namespace

SquashedSample SampleSquashed(const torch::Tensor& mu, const torch::Tensor& log_std,
                              const torch::Tensor& eps) {
  SquashedSample sample;
  sample.mu = mu;
  sample.log_std = log_std;
  const torch::Tensor std = log_std.exp();
  const torch::Tensor x = mu + eps * std;
  sample.action = torch::tanh(x);
  // torch.distributions.Normal.log_prob, term by term.
  const torch::Tensor var = std * std;
  const torch::Tensor normal_log_prob =
      -((x - mu) * (x - mu)) / (2 * var) - std.log() - std::log(std::sqrt(2 * M_PI));
  sample.log_prob =
      normal_log_prob.sum(1, /*keepdim=*/true) -
      torch::log(1 - sample.action * sample.action + kTanhLogEpsilon).sum(1, /*keepdim=*/true);
  return sample;
}

ActorImpl::ActorImpl(int obs_dim, int act_dim, const std::vector<int>& hidden) {
  hidden_ = register_module("hidden", torch::nn::ModuleList());
  layers_ = MakeHidden(hidden_, obs_dim, hidden);
  const int latent = hidden.empty() ? obs_dim : hidden.back();
  mu_ = register_module("mu", torch::nn::Linear(latent, act_dim));
  log_std_ = register_module("log_std", torch::nn::Linear(latent, act_dim));
}

ActorImpl::Output ActorImpl::forward(const torch::Tensor& obs) {
  const torch::Tensor latent = RunHidden(layers_, obs);
  return {mu_->forward(latent), torch::clamp(log_std_->forward(latent), kLogStdMin, kLogStdMax)};
}

SquashedSample ActorImpl::Sample(const torch::Tensor& obs, const torch::Tensor& eps) {
  const Output out = forward(obs);
  return SampleSquashed(out.mu, out.log_std, eps);
}

CriticImpl::CriticImpl(int obs_dim, int act_dim, const std::vector<int>& hidden) {
  hidden_ = register_module("hidden", torch::nn::ModuleList());
  layers_ = MakeHidden(hidden_, obs_dim + act_dim, hidden);
  const int latent = hidden.empty() ? obs_dim + act_dim : hidden.back();
  out_ = register_module("out", torch::nn::Linear(latent, 1));
}

torch::Tensor CriticImpl::forward(const torch::Tensor& obs, const torch::Tensor& action) {
  return out_->forward(RunHidden(layers_, torch::cat({obs, action}, /*dim=*/1)));
}

void InitLinearLayers(torch::nn::Module& module, at::Generator& generator) {
  torch::NoGradGuard no_grad;
  for (const auto& child : module.modules(/*include_self=*/true)) {
    auto* linear = child->as<torch::nn::Linear>();
    if (linear == nullptr) continue;
    // kaiming_uniform_(a = sqrt(5)) gives bound = sqrt(6 / 6) / sqrt(fan_in); the bias uses
    // the same bound.
    const double bound = 1.0 / std::sqrt(static_cast<double>(linear->options.in_features()));
    linear->weight.uniform_(-bound, bound, generator);
    linear->bias.uniform_(-bound, bound, generator);
  }
}

void CopyParameters(const torch::nn::Module& from, torch::nn::Module& to) {
  torch::NoGradGuard no_grad;
  const auto source = from.parameters();
  auto target = to.parameters();
  TORCH_CHECK(source.size() == target.size(), "CopyParameters: architectures differ");
  for (size_t i = 0; i < source.size(); ++i) target[i].copy_(source[i]);
}

}  // namespace unthrottle::learner
