// Parameter-block layout of a smoother node (one per GNSS epoch / outage node).
//
//   pose[7]        = { p_w_b (x, y, z), q_w_b (x, y, z, w) }   (Eigen quaternion order)
//   speed_bias[9]  = { v_w (3), b_a (3), b_g (3) }
//
// Tangent of pose (6) = [δp, δθ] with p ⊕ δp = p + δp and R ⊕ δθ = R · Exp(δθ)
// (right perturbation, see math/so3.h). The node's full 15-dim error state is
// therefore ordered [δp, δθ, δv, δb_a, δb_g] everywhere (covariances, priors).
//
// Jacobian convention for pose blocks (the "lifted" tangent Jacobian): a cost
// function writes its Jacobian w.r.t. the 6-dim tangent into the first 6
// columns of the r x 7 ambient block and zeros in column 7; PoseManifold's
// PlusJacobian is [I6; 0], so Ceres' product J_ambient * PlusJacobian equals
// the tangent Jacobian. Tests check tangent Jacobians against numeric ones
// taken through PoseManifold::Plus.
#pragma once

namespace rtfgo {

constexpr int kPoseSize = 7;         // ambient parameters of a pose block
constexpr int kPoseTangentSize = 6;  // tangent dimension of a pose block
constexpr int kSpeedBiasSize = 9;    // v_w, b_a, b_g
constexpr int kLeverArmSize = 3;     // l_b_ant (antenna lever arm, body frame, m), when estimated online
constexpr int kTimeOffsetSize = 1;   // t_d (IMU stamp minus GNSS time of the same instant, s), when estimated online
constexpr int kStateTangentSize = 15;

// Offsets inside the 15-dim node error state.
constexpr int kIdxP = 0, kIdxTheta = 3, kIdxV = 6, kIdxBa = 9, kIdxBg = 12;

}  // namespace rtfgo
