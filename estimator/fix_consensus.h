// FixConsensus: recovery of a state the GNSS fixes all disagree with.
//
// The chi^2 gate trusts the state: once the state has drifted (an outlier taken in,
// a long outage, a wrong cold start) it rejects every correct fix and the estimate
// never comes back. The remedy is the one a human would use: fixes that agree with
// EACH OTHER over several seconds, while disagreeing with the state, win.
//
// Every fix (accepted or gated) is kept for window_s with its offset from the state's
// trajectory, o_k = z_k − p̂_ant(t_k) (p̂ = the IMU prediction before fix k was used).
// When a later update moves the newest state by (δp, δv), the trajectory the offsets
// refer to moves with it, to first order δp + δv (t_k − t_now), and so do the offsets:
// o_k ← o_k − δp − δv (t_k − t_now). A drifted state thus shows as a smooth error
// d(t) ≈ a + b (t − t_now) common to the correct fixes; outliers scatter.
//
// find(): RANSAC over pairs of fixes for the line (a, b); inliers by a chi^2(3, 0.999)
// test on the fix covariance; refit by weighted least squares. A consensus re-anchors
// the state at (p̂ + a, v̂ + b) only when all of:
//   * at least min_fixes inliers spanning at least min_span_s (a line, so that a
//     receiver ramping away from the truth shows as a velocity b, not as an offset);
//   * more inliers than fixes that agree with the state as it is;
//   * the offset a is significant against the state's own position covariance
//     (chi^2(3, 0.999) on a with P_pp + cov(a)): the state really is elsewhere;
//   * the velocity change b is plausible against the state's velocity covariance
//     (chi^2(3, 0.999) on b with P_vv + cov(b)): a receiver whose fixes drift away
//     together (a coasting receiver filter) asks for a velocity the IMU rules out.
// An estimate in agreement with its fixes never triggers it: the gate-and-smooth path
// is unchanged for clean data.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <vector>

#include "rtfgo/time.h"

namespace rtfgo {

struct ConsensusOptions {
  double window_s = 30.0;    // fixes kept this long, s (<= 0: off)
  int min_fixes = 4;         // inliers a consensus needs, 1
  double min_span_s = 4.0;   // time they must span, s
};

// The correction a consensus asks for, at t_ns (the newest fix).
struct Consensus {
  Eigen::Vector3d dp_w = Eigen::Vector3d::Zero();  // antenna position change, world, m
  Eigen::Vector3d dv_w = Eigen::Vector3d::Zero();  // velocity change, world, m/s
  Eigen::Matrix3d cov_p_m2 = Eigen::Matrix3d::Identity();   // of dp (line fit), m²
  Eigen::Matrix3d cov_v_m2ps2 = Eigen::Matrix3d::Identity(); // of dv (line fit), (m/s)²
  int inliers = 0;            // fixes agreeing with the line
  int agree_with_state = 0;   // fixes agreeing with the state as it is
  double span_s = 0.0;        // time the inliers span, s
  bool newest_is_inlier = false;
  // How much the receiver understates its covariance, from the inliers' scatter about
  // the line (Σ r'Σ⁻¹r / (3n − 6)); independent of the state, unlike the innovations.
  double receiver_scale = 1.0;
};

class FixConsensus {
 public:
  explicit FixConsensus(const ConsensusOptions& options) : options_(options) {}
  bool enabled() const { return options_.window_s > 0.0; }

  // A fix at t_ns: offset from the predicted antenna position, and its covariance as
  // weighted (m, m²). Drops fixes older than window_s.
  void add(TimeNs t_ns, const Eigen::Vector3d& offset_w, const Eigen::Matrix3d& cov_w_m2);
  // The newest state (at t_ns) moved by dp_w / dv_w: re-express the offsets.
  void correct(TimeNs t_ns, const Eigen::Vector3d& dp_w, const Eigen::Vector3d& dv_w);
  // The consensus at t_ns if it overrules the state (see the header), given the state's
  // position and velocity covariance at t_ns.
  std::optional<Consensus> find(TimeNs t_ns, const Eigen::Matrix3d& P_pp, const Eigen::Matrix3d& P_vv) const;
  void clear() { fixes_.clear(); }
  std::size_t size() const { return fixes_.size(); }

  static constexpr double kInlierChi2 = 16.27;   // chi^2(3, 0.999)
  // Memory and time bound (RANSAC over pairs is cubic): a receiver faster than
  // kMaxFixes / window_s (about 2 Hz at 30 s) keeps a shorter window.
  static constexpr int kMaxFixes = 64;

 private:
  struct Fix {
    TimeNs t_ns;
    Eigen::Vector3d offset_w;
    Eigen::Matrix3d cov_w;
  };
  // (cov_w + the model's misfit at the age t_ns − t) ⁻¹ of every fix; a fix whose
  // matrix cannot be inverted gets none and takes no part (valid[k] = false).
  struct Information {
    std::vector<Eigen::Matrix3d> info_w;
    std::vector<bool> valid;
  };
  Information information(TimeNs t_ns) const;
  // Weighted line fit o = a + b (t − t_ref) over `idx`; false if singular.
  bool fitLine(const Information& in, const std::vector<int>& idx, TimeNs t_ref, Eigen::Matrix<double, 6, 1>* ab,
               Eigen::Matrix<double, 6, 6>* cov) const;
  std::vector<int> inliersOf(const Information& in, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             TimeNs t_ref) const;

  ConsensusOptions options_;
  std::deque<Fix> fixes_;
};

}  // namespace rtfgo
