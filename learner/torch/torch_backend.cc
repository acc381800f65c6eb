#include "learner/torch/torch_backend.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "common/seeding.h"
#include "learner/blas_info.h"
#include "learner/checkpoint_file.h"
#include "learner/checkpoint_layout.h"
#include "learner/torch/networks.h"
#include "learner/torch/sac_step.h"

namespace unthrottle::learner {
namespace {

constexpr char kBackendName[] = "torch";

// A view of caller-owned floats; nothing in a gradient step writes to its inputs.
torch::Tensor View(const float* data, int64_t rows, int64_t columns) {
  return torch::from_blob(const_cast<float*>(data), {rows, columns}, torch::kFloat);
}

void ToProto(const std::string& name, const torch::Tensor& tensor, msg::Tensor& out) {
  const torch::Tensor values = tensor.detach().to(torch::kFloat).contiguous();
  TensorToProto(name, values.sizes().vec(), values.data_ptr<float>(), values.numel(), out);
}

torch::Tensor FromProto(const msg::Tensor& proto, const torch::Tensor& like) {
  return torch::from_blob(const_cast<float*>(proto.data().data()), like.sizes(), torch::kFloat)
      .clone();
}

// A module's parameters under a prefix: "actor.hidden.0.weight", ...
std::vector<std::pair<std::string, torch::Tensor>> Named(const std::string& prefix,
                                                         const torch::nn::Module& module) {
  std::vector<std::pair<std::string, torch::Tensor>> named;
  for (const auto& item : module.named_parameters())
    named.emplace_back(prefix + item.key(), item.value());
  return named;
}

std::string StateKey(const torch::Tensor& parameter) {
  return c10::guts::to_string(parameter.unsafeGetTensorImpl());
}

class TorchBackend final : public LearnerBackend {
 public:
  TorchBackend(const SacParams& params, uint64_t run_seed)
      : params_(params),
        noise_(at::make_generator<at::CPUGeneratorImpl>(
            DeriveSeed(run_seed, SeedRole::kLearnerNoise))) {
    torch::set_num_threads(params_.num_threads);
    SetBlasThreads(params_.num_threads);
    at::Generator init =
        at::make_generator<at::CPUGeneratorImpl>(DeriveSeed(run_seed, SeedRole::kLearnerInit));
    model_ = MakeSacModel(params_, init);
  }

  const SacParams& params() const override { return params_; }
  uint64_t updates() const override { return updates_; }
  double log_alpha() const override { return model_.log_alpha.item<float>(); }

  UpdateDiagnostics Update(const BatchView& batch) override {
    CheckBatch(batch, params_.obs_dim, params_.act_dim);
    const torch::Tensor eps = torch::randn({batch.size, params_.act_dim}, noise_, torch::kFloat);
    const torch::Tensor next_eps =
        torch::randn({batch.size, params_.act_dim}, noise_, torch::kFloat);
    return Step(batch, eps, next_eps);
  }

  UpdateDiagnostics Update(const BatchView& batch, const UpdateNoise& noise) override {
    CheckBatch(batch, params_.obs_dim, params_.act_dim);
    if (noise.obs == nullptr || noise.next_obs == nullptr)
      throw BatchError("update noise for s and s' must both be given");
    return Step(batch, View(noise.obs, batch.size, params_.act_dim),
                View(noise.next_obs, batch.size, params_.act_dim));
  }

  msg::PolicyWeights ExportPolicy(uint64_t version) const override {
    msg::PolicyWeights weights;
    weights.set_version(version);
    weights.set_obs_dim(params_.obs_dim);
    weights.set_act_dim(params_.act_dim);
    for (const auto& [name, tensor] : Named("", *model_.actor))
      ToProto(name, tensor, *weights.add_tensors());
    return weights;
  }

  ckpt::Checkpoint SaveCheckpoint() const override {
    ckpt::Checkpoint checkpoint;
    checkpoint.set_format_version(kCheckpointFormatVersion);
    checkpoint.set_backend(kBackendName);
    checkpoint.set_obs_dim(params_.obs_dim);
    checkpoint.set_act_dim(params_.act_dim);
    for (int size : params_.hidden) checkpoint.add_hidden(size);
    for (const auto& [name, tensor] : AllParameters())
      ToProto(name, tensor, *checkpoint.add_parameters());
    SaveOptimizer(*model_.actor_optimizer, ActorNames(), *checkpoint.mutable_actor_optimizer());
    SaveOptimizer(*model_.critic_optimizer, CriticNames(), *checkpoint.mutable_critic_optimizer());
    SaveOptimizer(*model_.alpha_optimizer, {"log_alpha"}, *checkpoint.mutable_alpha_optimizer());
    checkpoint.set_log_alpha(model_.log_alpha.item<float>());
    checkpoint.set_updates(updates_);
    const torch::Tensor state = noise_.get_state().contiguous();
    checkpoint.set_rng_state(std::string(reinterpret_cast<const char*>(state.data_ptr<uint8_t>()),
                                         static_cast<size_t>(state.numel())));
    return checkpoint;
  }

  void LoadCheckpoint(const ckpt::Checkpoint& checkpoint) override {
    // Everything is checked before anything is changed.
    const auto parameters = AllParameters();
    std::map<std::string, const msg::Tensor*> stored =
        CheckCheckpoint(checkpoint, params_, Layout(parameters));
    const bool restore_generator = checkpoint.backend() == kBackendName;
    torch::Tensor generator_state;
    if (restore_generator) {
      generator_state =
          torch::empty({static_cast<int64_t>(checkpoint.rng_state().size())}, torch::kUInt8);
      std::copy(checkpoint.rng_state().begin(), checkpoint.rng_state().end(),
                reinterpret_cast<char*>(generator_state.data_ptr<uint8_t>()));
      try {
        at::make_generator<at::CPUGeneratorImpl>().set_state(generator_state);
      } catch (const c10::Error& error) {
        throw CheckpointError(std::string("checkpoint rng_state is not a torch generator state: ") +
                              error.what_without_backtrace());
      }
    }

    {
      torch::NoGradGuard no_grad;
      for (const auto& [name, tensor] : parameters) tensor.copy_(FromProto(*stored[name], tensor));
      model_.log_alpha.fill_(checkpoint.log_alpha());
    }
    LoadOptimizer(checkpoint.actor_optimizer(), *model_.actor_optimizer, ActorNames());
    LoadOptimizer(checkpoint.critic_optimizer(), *model_.critic_optimizer, CriticNames());
    LoadOptimizer(checkpoint.alpha_optimizer(), *model_.alpha_optimizer, {"log_alpha"});
    if (restore_generator) noise_.set_state(generator_state);
    updates_ = checkpoint.updates();
  }

 private:
  UpdateDiagnostics Step(const BatchView& batch, const torch::Tensor& eps,
                         const torch::Tensor& next_eps) {
    BatchTensors tensors;
    tensors.obs = View(batch.obs, batch.size, params_.obs_dim);
    tensors.action = View(batch.action, batch.size, params_.act_dim);
    tensors.reward = View(batch.reward, batch.size, 1);
    tensors.next_obs = View(batch.next_obs, batch.size, params_.obs_dim);
    tensors.terminated = View(batch.terminated, batch.size, 1);
    tensors.blame = View(batch.blame, batch.size, params_.act_dim);
    UpdateDiagnostics report = SacStep(model_, params_, tensors, eps, next_eps);
    ++updates_;
    return report;
  }

  std::vector<std::pair<std::string, torch::Tensor>> AllParameters() const {
    std::vector<std::pair<std::string, torch::Tensor>> all;
    const std::pair<std::string, const torch::nn::Module*> modules[] = {
        {"actor.", model_.actor.get()},
        {"critic1.", model_.critic1.get()},
        {"critic2.", model_.critic2.get()},
        {"target1.", model_.target1.get()},
        {"target2.", model_.target2.get()}};
    for (const auto& [prefix, module] : modules)
      for (auto& named : Named(prefix, *module)) all.push_back(std::move(named));
    return all;
  }

  // Slot names in the optimisers' parameter order.
  std::vector<std::string> ActorNames() const {
    std::vector<std::string> names;
    for (const auto& named : Named("actor.", *model_.actor)) names.push_back(named.first);
    return names;
  }
  std::vector<std::string> CriticNames() const {
    std::vector<std::string> names;
    for (const auto& named : Named("critic1.", *model_.critic1)) names.push_back(named.first);
    for (const auto& named : Named("critic2.", *model_.critic2)) names.push_back(named.first);
    return names;
  }

  // Parameters that have not been stepped yet have no state and no slot.
  static void SaveOptimizer(const torch::optim::Adam& optimizer,
                            const std::vector<std::string>& names, ckpt::OptimizerState& out) {
    const auto& parameters = optimizer.param_groups().at(0).params();
    for (size_t i = 0; i < parameters.size(); ++i) {
      const auto found = optimizer.state().find(StateKey(parameters[i]));
      if (found == optimizer.state().end()) continue;
      const auto& state = static_cast<const torch::optim::AdamParamState&>(*found->second);
      ckpt::AdamSlot& slot = *out.add_slots();
      slot.set_name(names[i]);
      slot.set_step(state.step());
      ToProto(names[i], state.exp_avg(), *slot.mutable_exp_avg());
      ToProto(names[i], state.exp_avg_sq(), *slot.mutable_exp_avg_sq());
    }
  }

  CheckpointLayout Layout(
      const std::vector<std::pair<std::string, torch::Tensor>>& parameters) const {
    CheckpointLayout layout;
    for (const auto& [name, tensor] : parameters)
      layout.parameters.push_back({name, tensor.sizes().vec()});
    const auto slots = [](const torch::optim::Adam& optimizer,
                          const std::vector<std::string>& names) {
      const auto& tensors = optimizer.param_groups().at(0).params();
      std::vector<NamedShape> named;
      for (size_t i = 0; i < names.size(); ++i)
        named.push_back({names[i], tensors[i].sizes().vec()});
      return named;
    };
    layout.actor_optimizer = slots(*model_.actor_optimizer, ActorNames());
    layout.critic_optimizer = slots(*model_.critic_optimizer, CriticNames());
    layout.alpha_optimizer = slots(*model_.alpha_optimizer, {"log_alpha"});
    return layout;
  }

  static void LoadOptimizer(const ckpt::OptimizerState& stored, torch::optim::Adam& optimizer,
                            const std::vector<std::string>& names) {
    const auto& parameters = optimizer.param_groups().at(0).params();
    optimizer.state().clear();
    for (const auto& slot : stored.slots()) {
      const size_t index =
          static_cast<size_t>(std::find(names.begin(), names.end(), slot.name()) - names.begin());
      auto state = std::make_unique<torch::optim::AdamParamState>();
      state->step(slot.step());
      state->exp_avg(FromProto(slot.exp_avg(), parameters[index]));
      state->exp_avg_sq(FromProto(slot.exp_avg_sq(), parameters[index]));
      optimizer.state()[StateKey(parameters[index])] = std::move(state);
    }
  }

  SacParams params_;
  at::Generator noise_;
  SacModel model_;
  uint64_t updates_ = 0;
};

}  // namespace

std::unique_ptr<LearnerBackend> MakeTorchBackend(const SacParams& params, uint64_t run_seed) {
  return std::make_unique<TorchBackend>(params, run_seed);
}

}  // namespace unthrottle::learner

extern "C" unthrottle::learner::LearnerBackend* unthrottle_make_torch_backend(
    const unthrottle::learner::SacParams& params, uint64_t run_seed) {
  return unthrottle::learner::MakeTorchBackend(params, run_seed).release();
}
