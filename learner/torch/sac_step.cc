#include "learner/torch/sac_step.h"

#include <cmath>

namespace unthrottle::learner {
namespace {

torch::optim::AdamOptions Adam(const SacParams& params) {
  return torch::optim::AdamOptions(params.learning_rate).betas({0.9, 0.999}).eps(1e-8);
}

Critic MakeTarget(const Critic& online, const SacParams& params) {
  Critic target(params.obs_dim, params.act_dim, params.hidden);
  CopyParameters(*online, *target);
  for (auto& parameter : target->parameters()) parameter.set_requires_grad(false);
  return target;
}

double SquaredNorm(const std::vector<torch::Tensor>& tensors) {
  double sum = 0;
  for (const auto& tensor : tensors)
    if (tensor.defined()) sum += tensor.square().sum().item<double>();
  return sum;
}

std::vector<double> ToVector(const torch::Tensor& tensor) {
  const torch::Tensor values = tensor.to(torch::kDouble).contiguous();
  return std::vector<double>(values.data_ptr<double>(), values.data_ptr<double>() + values.numel());
}

// sat_frac in both arms: the saturation of the current policy's mean is what the study
// compares.
std::vector<DimDiagnostics> Saturation(const torch::Tensor& a_mu, const SacParams& params) {
  const std::vector<double> sat = ToVector((a_mu.abs() >= params.a_on).to(torch::kFloat).mean(0));
  std::vector<DimDiagnostics> dims(params.act_dim);
  for (int d = 0; d < params.act_dim; ++d) dims[d].sat_frac = sat[d];
  return dims;
}

void DescribeMask(const BypassTerm& bypass, std::vector<DimDiagnostics>& dims) {
  const torch::Tensor& m = bypass.mask;
  const torch::Tensor into_wall = ((bypass.w * bypass.a_mu.sign()) > 0).to(torch::kFloat);
  const std::vector<double> mask_frac = ToVector(m.mean(0));
  const std::vector<double> masked = ToVector(m.sum(0));
  const std::vector<double> w = ToVector((m * bypass.w).sum(0));
  const std::vector<double> w_abs = ToVector((m * bypass.w.abs()).sum(0));
  const std::vector<double> wall = ToVector((m * into_wall).sum(0));
  for (size_t d = 0; d < dims.size(); ++d) {
    dims[d].mask_frac = mask_frac[d];
    dims[d].masked = static_cast<int64_t>(masked[d]);
    if (dims[d].masked == 0) continue;
    dims[d].w_mean = w[d] / masked[d];
    dims[d].w_abs = w_abs[d] / masked[d];
    dims[d].into_wall_frac = wall[d] / masked[d];
  }
}

}  // namespace

SacModel MakeSacModel(const SacParams& params, at::Generator& init) {
  SacModel model;
  model.actor = Actor(params.obs_dim, params.act_dim, params.hidden);
  model.critic1 = Critic(params.obs_dim, params.act_dim, params.hidden);
  model.critic2 = Critic(params.obs_dim, params.act_dim, params.hidden);
  InitLinearLayers(*model.actor, init);
  InitLinearLayers(*model.critic1, init);
  InitLinearLayers(*model.critic2, init);
  model.target1 = MakeTarget(model.critic1, params);
  model.target2 = MakeTarget(model.critic2, params);
  model.log_alpha =
      torch::full({1}, params.initial_log_alpha, torch::kFloat).set_requires_grad(true);
  model.actor_optimizer =
      std::make_unique<torch::optim::Adam>(model.actor->parameters(), Adam(params));
  std::vector<torch::Tensor> critic_parameters = model.critic1->parameters();
  for (const auto& parameter : model.critic2->parameters()) critic_parameters.push_back(parameter);
  model.critic_optimizer = std::make_unique<torch::optim::Adam>(critic_parameters, Adam(params));
  model.alpha_optimizer = std::make_unique<torch::optim::Adam>(
      std::vector<torch::Tensor>{model.log_alpha}, Adam(params));
  return model;
}

torch::Tensor MinQ(Critic& critic1, Critic& critic2, const torch::Tensor& obs,
                   const torch::Tensor& action) {
  const torch::Tensor both =
      torch::cat({critic1->forward(obs, action), critic2->forward(obs, action)},
                 /*dim=*/1);
  return std::get<0>(both.min(/*dim=*/1, /*keepdim=*/true));
}

torch::Tensor BypassMask(const torch::Tensor& a_mu, const torch::Tensor& blame,
                         const SacParams& params) {
  const torch::Tensor magnitude = a_mu.abs();
  std::vector<uint8_t> dims(params.bypass_dims.begin(), params.bypass_dims.end());
  const torch::Tensor in_dims =
      torch::from_blob(dims.data(), {1, params.act_dim}, torch::kUInt8).to(torch::kBool);
  const torch::Tensor mask =
      (blame > 0) & (magnitude >= params.a_on) & (magnitude <= 1 - params.delta) & in_dims;
  return mask.to(a_mu.scalar_type());
}

BypassTerm ComputeBypass(Critic& critic1, Critic& critic2, const torch::Tensor& obs,
                         const torch::Tensor& u, const torch::Tensor& blame,
                         const SacParams& params) {
  BypassTerm term;
  term.a_mu = torch::tanh(u.detach());
  const torch::Tensor leaf = term.a_mu.clone().set_requires_grad(true);
  const torch::Tensor q_min = MinQ(critic1, critic2, obs.detach(), leaf);
  // Rows are independent, so the gradient of the sum is each row's dQmin/da.
  term.w = torch::autograd::grad({q_min.sum()}, {leaf})[0].detach();
  term.mask = BypassMask(term.a_mu, blame, params);
  term.loss = -(term.mask * term.w * u).sum(/*dim=*/1).mean();
  return term;
}

UpdateDiagnostics SacStep(SacModel& model, const SacParams& params, const BatchTensors& batch,
                          const torch::Tensor& eps, const torch::Tensor& next_eps) {
  UpdateDiagnostics report;

  // 2. a_pi, logp_pi for s from the current actor, keeping the graph.
  const SquashedSample pi = model.actor->Sample(batch.obs, eps);

  // 3. Entropy: alpha is read before its own update and used by steps 4 and 6.
  const torch::Tensor alpha = params.entropy == config::ENTROPY_OFF
                                  ? torch::zeros({1}, torch::kFloat)
                                  : model.log_alpha.detach().exp();
  report.alpha = alpha.item<double>();
  if (params.entropy == config::ENTROPY_AUTO) {
    const torch::Tensor alpha_loss =
        -(model.log_alpha * (pi.log_prob + params.target_entropy).detach()).mean();
    model.alpha_optimizer->zero_grad();
    alpha_loss.backward();
    model.alpha_optimizer->step();
    report.alpha_loss = alpha_loss.item<double>();
  }

  // 4. Critic target from the target critics; truncations bootstrap (only `terminated` cuts).
  torch::Tensor target;
  {
    torch::NoGradGuard no_grad;
    const SquashedSample next = model.actor->Sample(batch.next_obs, next_eps);
    const torch::Tensor next_q =
        MinQ(model.target1, model.target2, batch.next_obs, next.action) - alpha * next.log_prob;
    target = batch.reward + (1 - batch.terminated) * params.gamma * next_q;
  }

  // 5. Critic loss and one Adam step on both critics.
  const torch::Tensor critic_loss =
      0.5 * (torch::mse_loss(model.critic1->forward(batch.obs, batch.action), target) +
             torch::mse_loss(model.critic2->forward(batch.obs, batch.action), target));
  model.critic_optimizer->zero_grad();
  critic_loss.backward();
  model.critic_optimizer->step();
  report.critic_loss = critic_loss.item<double>();

  // 6. Actor loss against the critics as they are now, plus the bypass term when it is on.
  const torch::Tensor actor_loss =
      (alpha * pi.log_prob - MinQ(model.critic1, model.critic2, batch.obs, pi.action)).mean();
  report.actor_loss = actor_loss.item<double>();
  std::vector<torch::Tensor> parameters = model.actor->parameters();
  // The graph is retained for the bypass term, which backpropagates through the same actor
  // forward; it is freed with `pi` at the end of the step in both arms.
  std::vector<torch::Tensor> gradients =
      torch::autograd::grad({actor_loss}, parameters, /*grad_outputs=*/{},
                            /*retain_graph=*/true);
  const torch::Tensor a_mu = torch::tanh(pi.mu.detach());
  report.dims = Saturation(a_mu, params);
  // The mask needs no critic. While it is empty the term and its gradient are exactly zero:
  // skipping them then keeps this arm bit-identical to the baseline until the mask first
  // fires, and saves computing w.
  if (!params.bypass_off) {
    report.bypass = true;
    if (BypassMask(a_mu, batch.blame, params).any().item<bool>()) {
      const BypassTerm bypass =
          ComputeBypass(model.critic1, model.critic2, batch.obs, pi.mu, batch.blame, params);
      DescribeMask(bypass, report.dims);
      const std::vector<torch::Tensor> bypass_gradients = torch::autograd::grad(
          {bypass.loss}, parameters, /*grad_outputs=*/{}, /*retain_graph=*/false,
          /*create_graph=*/false, /*allow_unused=*/true);
      report.bypass_grad_ratio =
          std::sqrt(SquaredNorm(bypass_gradients)) / (std::sqrt(SquaredNorm(gradients)) + 1e-8);
      for (size_t i = 0; i < parameters.size(); ++i)
        if (bypass_gradients[i].defined()) gradients[i] = gradients[i] + bypass_gradients[i];
    }
  }
  for (size_t i = 0; i < parameters.size(); ++i) parameters[i].mutable_grad() = gradients[i];
  model.actor_optimizer->step();

  // 7. Polyak averaging of the target critics.
  {
    torch::NoGradGuard no_grad;
    const std::pair<Critic*, Critic*> pairs[] = {{&model.critic1, &model.target1},
                                                 {&model.critic2, &model.target2}};
    for (const auto& [online, target_critic] : pairs) {
      const auto source = (*online)->parameters();
      auto destination = (*target_critic)->parameters();
      for (size_t i = 0; i < source.size(); ++i) {
        destination[i].mul_(1 - params.tau);
        destination[i].add_(source[i], params.tau);
      }
    }
  }
  return report;
}

}  // namespace unthrottle::learner
