#pragma once
// Both critics' explicit forward and backward passes, fused: the first layers of Q1 and Q2
// read the same concat(obs, action) and run as one stacked product (critic1's rows first);
// deeper layers run per critic on row blocks of stacked activations. Columns are batch rows.
//
// The obs part of the first layer is computed once per distinct obs column and reused for
// every action evaluated there (step 6 evaluates the critics at a_pi and at a_mu for the
// same s). The backward can stop at the action input and skip the parameter gradients:
// step 6 needs dQ/da only, and only through the critic that min(Q1, Q2) picks per column.

#include <Eigen/Core>
#include <vector>

#include "learner/eigen/gemm.h"
#include "learner/eigen/layout.h"

namespace unthrottle::learner::eigen {

struct CriticActivations {
  std::vector<Eigen::MatrixXf> hidden;  // post-ReLU, 2 h_i x 2B: critic1's rows, then critic2's
  Eigen::MatrixXf q;                    // 2B x 2: Q1, Q2 per column
  std::vector<Eigen::MatrixXf> delta;   // backward scratch, like `hidden`
  // CriticActionGradient's scratch for one critic at a time: h_i x 2B, A x 2B, 2B columns.
  std::vector<Eigen::MatrixXf> routed_delta;
  Eigen::MatrixXf routed_action_grad;
  std::vector<Eigen::Index> routed;
};

// Sizes every matrix for up to 2 * batch columns.
void PrepareActivations(const CriticPairLayout& layout, int batch, CriticActivations& activations);

// Q1 and Q2 with parameters `theta` at n = action.cols() columns (at most 2B): column j is
// (obs column j mod m, action column j), where m = obs.cols() divides n.
void CriticForward(const CriticPairLayout& layout, const float* theta,
                   const Eigen::Ref<const Eigen::MatrixXf>& obs,
                   const Eigen::Ref<const Eigen::MatrixXf>& action, CriticActivations& activations,
                   GemmWorkspace& workspace);

// Backpropagates dq (n x 2: dLoss/dQ1, dLoss/dQ2 per column) through the last CriticForward,
// which had n columns and read `obs` (d x n) and `action` (A x n), into the parameter
// gradient `gradient` (theta's layout, overwritten).
void CriticParameterGradient(const CriticPairLayout& layout, const float* theta,
                             const Eigen::Ref<const Eigen::MatrixXf>& obs,
                             const Eigen::Ref<const Eigen::MatrixXf>& action,
                             const Eigen::Ref<const Eigen::MatrixXf>& dq,
                             CriticActivations& activations, float* gradient,
                             GemmWorkspace& workspace);

// Backpropagates dq (n x 2) through the last CriticForward of n columns to its action input
// only: action_grad (A x n) = dLoss/daction. No parameter gradient is formed, and each critic
// runs backward only on the columns where its dq is non-zero (step 6 routes every column
// through the one critic that min(Q1, Q2) picks, which halves this pass).
void CriticActionGradient(const CriticPairLayout& layout, const float* theta,
                          const Eigen::Ref<const Eigen::MatrixXf>& dq,
                          CriticActivations& activations, Eigen::Ref<Eigen::MatrixXf> action_grad,
                          GemmWorkspace& workspace);

}  // namespace unthrottle::learner::eigen
