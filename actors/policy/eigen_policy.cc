#include "actors/policy/eigen_policy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace unthrottle::actors {
namespace {

using RowMajorMap =
    Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

std::string ShapeText(const std::vector<int64_t>& shape) {
  std::string text = "[";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) text += ", ";
    text += std::to_string(shape[i]);
  }
  return text + "]";
}

// The tensors of one weights message, looked up by name, with every check done; nothing
// here is stored in the policy until all of it is valid.
struct ParsedWeights {
  std::vector<const msg::Tensor*> hidden_weight;
  std::vector<const msg::Tensor*> hidden_bias;
  const msg::Tensor* mu_weight = nullptr;
  const msg::Tensor* mu_bias = nullptr;
  const msg::Tensor* log_std_weight = nullptr;
  const msg::Tensor* log_std_bias = nullptr;
};

// "hidden.<i>.weight" -> (i, "weight"); false when the name is not of that form.
bool ParseHiddenName(const std::string& name, size_t* index, std::string* kind) {
  static const std::string kPrefix = "hidden.";
  if (name.compare(0, kPrefix.size(), kPrefix) != 0) return false;
  const size_t dot = name.find('.', kPrefix.size());
  if (dot == std::string::npos || dot == kPrefix.size()) return false;
  const std::string digits = name.substr(kPrefix.size(), dot - kPrefix.size());
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
      digits.size() > 6 || (digits.size() > 1 && digits[0] == '0')) {
    return false;
  }
  *index = std::stoul(digits);
  *kind = name.substr(dot + 1);
  return *kind == "weight" || *kind == "bias";
}

class WeightsChecker {
 public:
  explicit WeightsChecker(const msg::PolicyWeights& weights)
      : where_("PolicyWeights version " + std::to_string(weights.version()) + ": ") {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw std::invalid_argument(where_ + what);
  }

  void CheckTensor(const msg::Tensor* tensor, const std::string& name,
                   const std::vector<int64_t>& expected) const {
    if (tensor == nullptr) Fail("missing tensor '" + name + "'");
    const std::vector<int64_t> shape(tensor->shape().begin(), tensor->shape().end());
    if (shape != expected) {
      Fail("tensor '" + name + "' has shape " + ShapeText(shape) + ", expected " +
           ShapeText(expected));
    }
    int64_t size = 1;
    for (int64_t d : expected) size *= d;
    if (tensor->data_size() != size) {
      Fail("tensor '" + name + "' of shape " + ShapeText(shape) + " has " +
           std::to_string(tensor->data_size()) + " values, expected " + std::to_string(size));
    }
    for (int i = 0; i < tensor->data_size(); ++i) {
      if (!std::isfinite(tensor->data(i))) {
        Fail("tensor '" + name + "' has a non-finite value at flat index " + std::to_string(i));
      }
    }
  }

 private:
  std::string where_;
};

ParsedWeights ParseWeights(const msg::PolicyWeights& weights) {
  const WeightsChecker check(weights);
  if (weights.obs_dim() == 0) check.Fail("obs_dim is 0");
  if (weights.act_dim() == 0) check.Fail("act_dim is 0");

  ParsedWeights parsed;
  auto claim = [&](const msg::Tensor*& slot, const msg::Tensor& tensor) {
    if (slot != nullptr) check.Fail("duplicate tensor '" + tensor.name() + "'");
    slot = &tensor;
  };
  for (const msg::Tensor& tensor : weights.tensors()) {
    const std::string& name = tensor.name();
    size_t index = 0;
    std::string kind;
    if (name == "mu.weight") {
      claim(parsed.mu_weight, tensor);
    } else if (name == "mu.bias") {
      claim(parsed.mu_bias, tensor);
    } else if (name == "log_std.weight") {
      claim(parsed.log_std_weight, tensor);
    } else if (name == "log_std.bias") {
      claim(parsed.log_std_bias, tensor);
    } else if (ParseHiddenName(name, &index, &kind)) {
      if (index >= static_cast<size_t>(weights.tensors_size())) {
        check.Fail("tensor '" + name + "': hidden layer index out of range");
      }
      auto& slots = kind == "weight" ? parsed.hidden_weight : parsed.hidden_bias;
      if (slots.size() <= index) slots.resize(index + 1, nullptr);
      claim(slots[index], tensor);
    } else {
      check.Fail("unknown tensor '" + name +
                 "' (expected hidden.<i>.weight/bias, mu.weight/bias, log_std.weight/bias)");
    }
  }

  const size_t num_hidden = std::max(parsed.hidden_weight.size(), parsed.hidden_bias.size());
  parsed.hidden_weight.resize(num_hidden, nullptr);
  parsed.hidden_bias.resize(num_hidden, nullptr);
  int64_t in = weights.obs_dim();
  for (size_t i = 0; i < num_hidden; ++i) {
    const std::string prefix = "hidden." + std::to_string(i) + ".";
    const msg::Tensor* weight = parsed.hidden_weight[i];
    if (weight == nullptr) check.Fail("missing tensor '" + prefix + "weight'");
    if (weight->shape_size() != 2) {
      check.Fail("tensor '" + prefix + "weight' has shape " +
                 ShapeText({weight->shape().begin(), weight->shape().end()}) + ", expected [out, " +
                 std::to_string(in) + "]");
    }
    const int64_t out = weight->shape(0);
    if (out <= 0) check.Fail("tensor '" + prefix + "weight' has no outputs");
    check.CheckTensor(weight, prefix + "weight", {out, in});
    check.CheckTensor(parsed.hidden_bias[i], prefix + "bias", {out});
    in = out;
  }
  const int64_t act_dim = weights.act_dim();
  check.CheckTensor(parsed.mu_weight, "mu.weight", {act_dim, in});
  check.CheckTensor(parsed.mu_bias, "mu.bias", {act_dim});
  check.CheckTensor(parsed.log_std_weight, "log_std.weight", {act_dim, in});
  check.CheckTensor(parsed.log_std_bias, "log_std.bias", {act_dim});
  return parsed;
}

// dst = weight * input. Eigen packs the operands of a matrix product into scratch blocks that
// it places on the stack up to EIGEN_STACK_ALLOCATION_LIMIT and on the heap above it; tiles of
// at most that many operand values keep every step free of allocation (for layers with fewer
// than EIGEN_STACK_ALLOCATION_LIMIT / 4 inputs) at the speed of one product.
void TiledProduct(const Eigen::MatrixXf& weight, const Eigen::Ref<const Eigen::MatrixXf>& input,
                  Eigen::MatrixXf& dst) {
  if (input.cols() == 1) {  // a matrix-vector product packs nothing
    dst.noalias() = weight * input;
    return;
  }
  constexpr Eigen::Index kLimit = EIGEN_STACK_ALLOCATION_LIMIT / sizeof(float);
  const Eigen::Index tile = std::max<Eigen::Index>(1, kLimit / weight.cols());
  for (Eigen::Index col = 0; col < input.cols(); col += tile) {
    const Eigen::Index cols = std::min(tile, input.cols() - col);
    for (Eigen::Index row = 0; row < weight.rows(); row += tile) {
      const Eigen::Index rows = std::min(tile, weight.rows() - row);
      dst.block(row, col, rows, cols).noalias() =
          weight.middleRows(row, rows) * input.middleCols(col, cols);
    }
  }
}

void Assign(const msg::Tensor& weight, const msg::Tensor& bias, Eigen::MatrixXf& weight_out,
            Eigen::VectorXf& bias_out) {
  weight_out = RowMajorMap(weight.data().data(), weight.shape(0), weight.shape(1));
  bias_out = Eigen::Map<const Eigen::VectorXf>(bias.data().data(), bias.data_size());
}

}  // namespace

EigenPolicy::EigenPolicy(const msg::PolicyWeights& weights) { Load(weights); }

void EigenPolicy::Load(const msg::PolicyWeights& weights) {
  const ParsedWeights parsed = ParseWeights(weights);
  const size_t num_hidden = parsed.hidden_weight.size();
  hidden_.resize(num_hidden);
  activations_.resize(num_hidden);
  for (size_t i = 0; i < num_hidden; ++i) {
    Assign(*parsed.hidden_weight[i], *parsed.hidden_bias[i], hidden_[i].weight, hidden_[i].bias);
  }
  Assign(*parsed.mu_weight, *parsed.mu_bias, mu_.weight, mu_.bias);
  Assign(*parsed.log_std_weight, *parsed.log_std_bias, log_std_.weight, log_std_.bias);
  version_ = weights.version();
  obs_dim_ = static_cast<int>(weights.obs_dim());
  act_dim_ = static_cast<int>(weights.act_dim());
}

void EigenPolicy::Evaluate(const float* obs, int n) {
  const Eigen::Map<const Matrix> input(obs, obs_dim_, n);
  for (size_t i = 0; i < hidden_.size(); ++i) {
    Matrix& h = activations_[i];
    h.resize(hidden_[i].weight.rows(), n);
    if (i == 0) {
      TiledProduct(hidden_[i].weight, input, h);
    } else {
      TiledProduct(hidden_[i].weight, activations_[i - 1], h);
    }
    h = (h.colwise() + hidden_[i].bias).cwiseMax(0.0f);
  }
  const Eigen::Ref<const Matrix> latent = hidden_.empty()
                                              ? Eigen::Ref<const Matrix>(input)
                                              : Eigen::Ref<const Matrix>(activations_.back());
  mu_out_.resize(act_dim_, n);
  TiledProduct(mu_.weight, latent, mu_out_);
  mu_out_.colwise() += mu_.bias;
  log_std_out_.resize(act_dim_, n);
  TiledProduct(log_std_.weight, latent, log_std_out_);
  log_std_out_ = (log_std_out_.colwise() + log_std_.bias).cwiseMax(kLogStdMin).cwiseMin(kLogStdMax);
}

void EigenPolicy::Forward(const float* obs, int n, float* mu, float* log_std) {
  Evaluate(obs, n);
  Eigen::Map<Matrix>(mu, act_dim_, n) = mu_out_;
  Eigen::Map<Matrix>(log_std, act_dim_, n) = log_std_out_;
}

void EigenPolicy::Act(const float* obs, int n, const float* noise, float* action,
                      float* mean_action) {
  Evaluate(obs, n);
  // Scalar std::tanh / std::exp rather than Eigen's vectorised approximations: exact libm
  // values, so the band test of the blame bits and the learner's tanh agree at the margins.
  const int size = act_dim_ * n;
  const float* mu = mu_out_.data();
  const float* log_std = log_std_out_.data();
  for (int i = 0; i < size; ++i) {
    mean_action[i] = std::tanh(mu[i]);
    action[i] =
        noise == nullptr ? mean_action[i] : std::tanh(mu[i] + std::exp(log_std[i]) * noise[i]);
  }
}

void RequireSpaces(const msg::PolicyWeights& weights, int obs_dim, int act_dim,
                   const std::string& env_name) {
  if (weights.obs_dim() != static_cast<uint32_t>(obs_dim) ||
      weights.act_dim() != static_cast<uint32_t>(act_dim)) {
    throw std::invalid_argument("obs_dim/act_dim " + std::to_string(weights.obs_dim()) + "/" +
                                std::to_string(weights.act_dim()) + " but environment '" +
                                env_name + "' has " + std::to_string(obs_dim) + "/" +
                                std::to_string(act_dim));
  }
}

}  // namespace unthrottle::actors
