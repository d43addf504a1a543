// FixedLagSmoother: marginalization of the oldest node into a linear prior on the
// nodes and graph-wide blocks it touches (marginalization.h), with the random walk
// of the time offset.
#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "estimator/factors/linear_prior_factor.h"
#include "estimator/marginalization.h"
#include "estimator/smoother.h"
#include "estimator/smoother_internal.h"

namespace rtfgo {
namespace {

// Adds the variance q (s²) to the time-offset column `c` of a marginalization prior
// r = J δx + r0 (information H = JᵀJ, b = Jᵀr0, mean −H⁺b): the random walk of
// t_d over the marginalized interval. In information form (Woodbury, valid for a
// singular H): H' = H − h hᵀ/(h_c + 1/q), b' = b − h b_c/(h_c + 1/q), h = H e_c,
// which keeps the mean; then J', r0' from H' = D⁻¹ V S Vᵀ D⁻¹ (Jacobi-scaled
// eigen-decomposition, as in marginalization.cc): J' = S^½ Vᵀ D⁻¹, r0' = S^-½ Vᵀ D b'.
bool inflateColumn(Eigen::MatrixXd* J, Eigen::VectorXd* r0, int c, double q) {
  const Eigen::MatrixXd H = J->transpose() * *J;
  const Eigen::VectorXd b = J->transpose() * *r0;
  const Eigen::VectorXd h = H.col(c);
  const double den = H(c, c) + 1.0 / q;
  const Eigen::MatrixXd H1 = H - h * h.transpose() / den;
  const Eigen::VectorXd b1 = b - h * (b[c] / den);
  // Jacobi scale, 1 where the diagonal is not clearly positive (a rounding remnant of
  // the subtraction must not be blown up into a direction of its own).
  const double diag_max = H1.diagonal().maxCoeff();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(H1.rows());
  for (Eigen::Index i = 0; i < H1.rows(); ++i) {
    if (diag_max > 0.0 && H1(i, i) > 1e-12 * diag_max) d[i] = 1.0 / std::sqrt(H1(i, i));
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(d.asDiagonal() * H1 * d.asDiagonal());
  if (es.info() != Eigen::Success) return false;
  const Eigen::VectorXd& s = es.eigenvalues();
  const double s_max = s.maxCoeff();
  std::vector<int> keep;
  for (int i = static_cast<int>(s.size()) - 1; i >= 0; --i) {
    if (s_max > 0.0 && s[i] > kMarginalizationEigenEps * s_max) keep.push_back(i);
  }
  Eigen::MatrixXd J1(keep.size(), H.cols());
  Eigen::VectorXd r1(keep.size());
  const Eigen::VectorXd Db = d.cwiseProduct(b1);
  for (std::size_t row = 0; row < keep.size(); ++row) {
    const auto v = es.eigenvectors().col(keep[row]);
    const double sqrt_s = std::sqrt(s[keep[row]]);
    J1.row(static_cast<Eigen::Index>(row)) = sqrt_s * v.cwiseQuotient(d).transpose();
    r1[static_cast<Eigen::Index>(row)] = v.dot(Db) / sqrt_s;
  }
  if (!J1.allFinite() || !r1.allFinite()) return false;
  *J = std::move(J1);
  *r0 = std::move(r1);
  return true;
}

}  // namespace

void FixedLagSmoother::marginalizeOldest(UpdateSummary* summary) {
  Node* k = nodes_.front().get();
  std::vector<MargBlock> blocks;
  std::vector<MargFactor> factors;
  auto blockIndex = [&](Node* n, BlockKind kind) {
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      if (blocks[b].state_id == n->id && blocks[b].kind == kind) return static_cast<int>(b);
    }
    blocks.push_back(MargBlock{n->id, kind, n->data(kind), n == k});
    return static_cast<int>(blocks.size()) - 1;
  };
  for (auto& rec : factors_) {
    if (!rec->touches(k)) continue;
    MargFactor f{rec->cost, rec->loss, {}};
    for (auto& b : rec->blocks) f.blocks.push_back(blockIndex(b.first, b.second));
    factors.push_back(std::move(f));
  }
  Result<LinearPrior> prior = marginalize(blocks, factors);
  if (prior.ok() && time_offset_ && options_.time_offset_rw_s_sqrts > 0.0 && nodes_.size() > 1) {
    // The time offset may drift (logger buffering, IMU clock vs GPS time): what the
    // window has learnt about it from the node leaving it is aged by the random walk
    // over that node's interval, q = σ_rw² Δt (the block itself is never marginalized).
    const double q = options_.time_offset_rw_s_sqrts * options_.time_offset_rw_s_sqrts *
                     nsToSeconds(nodes_[1]->t_ns - k->t_ns);
    int col = 0;
    for (std::size_t i = 0; i < prior->kept.size(); ++i) {
      if (prior->kinds[i] == BlockKind::kTimeOffset) {
        if (q > 0.0 && prior->J.rows() > 0) inflateColumn(&prior->J, &prior->r0, col, q);
        break;
      }
      col += tangentSize(prior->kinds[i]);
    }
  }

  // Release k, then remove it (Ceres removes and deletes its residual blocks).
  k->sync();
  if (!k->smoothed_released) {
    smoothed_out_.push_back(output(*k));
    k->smoothed_released = true;
  }
  final_out_.push_back(output(*k));
  summary->marginalized_ids.push_back(k->id);
  factors_.erase(std::remove_if(factors_.begin(), factors_.end(),
                                [k](const std::unique_ptr<FactorRecord>& r) { return r->touches(k); }),
                 factors_.end());
  problem_->RemoveParameterBlock(k->pose);
  problem_->RemoveParameterBlock(k->sb);
  std::unique_ptr<Node> k_owned = std::move(nodes_.front());
  nodes_.pop_front();

  Node* next = nodes_.front().get();
  if (prior.ok() && !prior->kept.empty() && prior->J.rows() > 0) {
    std::vector<std::pair<Node*, BlockKind>> kept;
    for (int idx : prior->kept) {
      if (lever_ && blocks[idx].state_id == lever_->id) kept.emplace_back(lever_.get(), blocks[idx].kind);
      if (time_offset_ && blocks[idx].state_id == time_offset_->id) kept.emplace_back(time_offset_.get(), blocks[idx].kind);
      for (auto& n : nodes_) {
        if (n->id == blocks[idx].state_id) kept.emplace_back(n.get(), blocks[idx].kind);
      }
    }
    addFactor(new LinearPriorFactor(prior->kinds, prior->x0, prior->J, prior->r0), nullptr, std::move(kept));
  } else {
    // Marginalization failed (non-finite linearization): fall back to the filter
    // covariance of the next node as its prior, so no information is invented.
    // A covariance without a Cholesky factor gives no prior at all: one of
    // NaNs would poison every later solve.
    const Eigen::LLT<Eigen::MatrixXd> llt(next->P);
    if (!next->P.allFinite() || llt.info() != Eigen::Success) return;
    Eigen::MatrixXd J = llt.matrixL().solve(Eigen::MatrixXd::Identity(15, 15));
    addFactor(new LinearPriorFactor({BlockKind::kPose, BlockKind::kSpeedBias},
                                    {poseVector(next->pose), sbVector(next->sb)}, J, Eigen::VectorXd::Zero(15)),
              nullptr, {{next, BlockKind::kPose}, {next, BlockKind::kSpeedBias}});
  }
}

}  // namespace rtfgo
