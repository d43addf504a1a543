#include "estimator/factors/linear_prior_factor.h"

#include <Eigen/Geometry>
#include <cassert>
#include <utility>

#include "estimator/math/so3.h"

namespace rtfgo {

namespace {
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
}  // namespace

LinearPriorFactor::LinearPriorFactor(std::vector<BlockKind> kinds,
                                     std::vector<Eigen::VectorXd> x0, Eigen::MatrixXd J,
                                     Eigen::VectorXd r0)
    : kinds_(std::move(kinds)), x0_(std::move(x0)), J_(std::move(J)), r0_(std::move(r0)) {
  assert(kinds_.size() == x0_.size());
  assert(J_.rows() == r0_.size() && r0_.size() >= 1);
  int offset = 0;
  for (std::size_t i = 0; i < kinds_.size(); ++i) {
    assert(x0_[i].size() == ambientSize(kinds_[i]));
    if (kinds_[i] == BlockKind::kPose) {
      x0_[i].segment<4>(3).normalize();  // the linearization point is a unit quaternion
    }
    tangent_offset_.push_back(offset);
    offset += tangentSize(kinds_[i]);
    mutable_parameter_block_sizes()->push_back(ambientSize(kinds_[i]));
  }
  assert(J_.cols() == offset);
  assert(J_.allFinite() && r0_.allFinite());
  (void)offset;
  set_num_residuals(static_cast<int>(r0_.size()));
}

bool LinearPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  const Eigen::Index m = r0_.size();
  Eigen::Map<Eigen::VectorXd> r(residuals, m);
  r = r0_;
  for (std::size_t i = 0; i < kinds_.size(); ++i) {
    const double* x = parameters[i];
    const int c = tangent_offset_[i];
    double* Ji = (jacobians != nullptr) ? jacobians[i] : nullptr;
    if (kinds_[i] != BlockKind::kPose) {
      // Euclidean: δ = x − x0, d δ / d δx = I.
      const int n = ambientSize(kinds_[i]);
      const Eigen::Map<const Eigen::VectorXd> xv(x, n);
      r.noalias() += J_.middleCols(c, n) * (xv - x0_[i]);
      if (Ji != nullptr) Eigen::Map<RowMajorMatrix>(Ji, m, n) = J_.middleCols(c, n);
      continue;
    }
    // Pose: δ = [p − p0, φ], φ = Log(q0⁻¹ q) (pose_manifold.h).
    const Eigen::Map<const Eigen::Vector3d> p(x);
    const Eigen::Map<const Eigen::Quaterniond> q(x + 3);
    const Eigen::Vector3d p0 = x0_[i].head<3>();
    const Eigen::Quaterniond q0(x0_[i][6], x0_[i][3], x0_[i][4], x0_[i][5]);
    const Eigen::Vector3d phi = so3::logQ(q0.conjugate() * q);
    r.noalias() += J_.middleCols<3>(c) * (p - p0);
    r.noalias() += J_.middleCols<3>(c + 3) * phi;
    if (Ji != nullptr) {
      Eigen::Map<RowMajorMatrix> Jp(Ji, m, kPoseSize);
      Jp.leftCols<3>() = J_.middleCols<3>(c);
      Jp.middleCols<3>(3).noalias() = J_.middleCols<3>(c + 3) * so3::rightJacobianInverse(phi);
      Jp.col(6).setZero();  // lifted
    }
  }
  return true;
}

}  // namespace rtfgo
