// EstimatorOptions::validate() and toString(): every field is range-checked
// with a message naming it, and printed on its own line with its unit.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "rtfgo/options.h"

namespace rtfgo {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

struct Case {
  const char* field;                              // name as printed / reported
  std::function<void(EstimatorOptions&)> valid;   // a different valid value
  std::function<void(EstimatorOptions&)> invalid; // an out-of-range value (null: none)
};

// One entry per EstimatorOptions field, in header order.
std::vector<Case> cases() {
  using O = EstimatorOptions&;
  return {
      {"imu.gyro_white_radps_sqrthz", [](O o) { o.imu.gyro_white_radps_sqrthz = 2e-3; },
       [](O o) { o.imu.gyro_white_radps_sqrthz = -1e-3; }},
      {"imu.accel_white_mps2_sqrthz", [](O o) { o.imu.accel_white_mps2_sqrthz = 2e-2; },
       [](O o) { o.imu.accel_white_mps2_sqrthz = 0.0; }},
      {"imu.gyro_bias_rw_radps2_sqrthz", [](O o) { o.imu.gyro_bias_rw_radps2_sqrthz = 2e-5; },
       [](O o) { o.imu.gyro_bias_rw_radps2_sqrthz = kNan; }},
      {"imu.accel_bias_rw_mps3_sqrthz", [](O o) { o.imu.accel_bias_rw_mps3_sqrthz = 2e-4; },
       [](O o) { o.imu.accel_bias_rw_mps3_sqrthz = kInf; }},
      {"imu.gyro_bias_prior_radps", [](O o) { o.imu.gyro_bias_prior_radps = 1e-2; },
       [](O o) { o.imu.gyro_bias_prior_radps = -1.0; }},
      {"imu.accel_bias_prior_mps2", [](O o) { o.imu.accel_bias_prior_mps2 = 0.2; },
       [](O o) { o.imu.accel_bias_prior_mps2 = 0.0; }},
      {"imu.bias_tau_s", [](O o) { o.imu.bias_tau_s = 300.0; }, [](O o) { o.imu.bias_tau_s = -1.0; }},
      {"l_b_ant_m", [](O o) { o.l_b_ant_m = Eigen::Vector3d(0.0, 0.86, -0.31); },
       [](O o) { o.l_b_ant_m = Eigen::Vector3d(kNan, 0, 0); }},
      {"l_b_out_m", [](O o) { o.l_b_out_m = Eigen::Vector3d(0.0, 0.0, 0.14); },
       [](O o) { o.l_b_out_m = Eigen::Vector3d(1000.0, 0, 0); }},
      {"R_v_b", [](O o) { o.R_v_b << 0, 1, 0, 1, 0, 0, 0, 0, -1; },
       [](O o) { o.R_v_b = Eigen::Vector3d(1, 1, -1).asDiagonal(); }},
      {"earth_rotation", [](O o) { o.earth_rotation = true; }, nullptr},
      {"estimate_lever_arm", [](O o) { o.estimate_lever_arm = true; }, nullptr},
      {"lever_arm_sigma_m", [](O o) { o.lever_arm_sigma_m = 1.0; }, [](O o) { o.lever_arm_sigma_m = 0.0; }},
      {"time_offset_s", [](O o) { o.time_offset_s = -0.125; }, [](O o) { o.time_offset_s = 1.5; }},
      {"estimate_time_offset", [](O o) { o.estimate_time_offset = !o.estimate_time_offset; }, nullptr},
      {"time_offset_sigma_s", [](O o) { o.time_offset_sigma_s = 0.02; }, [](O o) { o.time_offset_sigma_s = 0.0; }},
      {"time_offset_rw_s_sqrts", [](O o) { o.time_offset_rw_s_sqrts = 0.0; },
       [](O o) { o.time_offset_rw_s_sqrts = -0.01; }},
      {"gnss_cov_scale", [](O o) { o.gnss_cov_scale = 1.0; }, [](O o) { o.gnss_cov_scale = 0.0; }},
      {"gnss_min_sigma_m", [](O o) { o.gnss_min_sigma_m = 0.0; }, [](O o) { o.gnss_min_sigma_m = -0.1; }},
      {"gnss_loss", [](O o) { o.gnss_loss = RobustLoss::kCauchy; },
       [](O o) { o.gnss_loss = static_cast<RobustLoss>(7); }},
      {"gnss_loss_scale", [](O o) { o.gnss_loss_scale = 2.5; }, [](O o) { o.gnss_loss_scale = -1.0; }},
      {"batch_refine_cauchy_scale", [](O o) { o.batch_refine_cauchy_scale = 0.0; },
       [](O o) { o.batch_refine_cauchy_scale = kInf; }},
      {"batch_refine_min_scale_m", [](O o) { o.batch_refine_min_scale_m = 0.0; },
       [](O o) { o.batch_refine_min_scale_m = -1.0; }},
      {"robust_window_s", [](O o) { o.robust_window_s = 200.0; }, [](O o) { o.robust_window_s = kInf; }},
      {"robust_window_trigger", [](O o) { o.robust_window_trigger = 9.0; }, [](O o) { o.robust_window_trigger = 0.0; }},
      {"robust_window_hold_s", [](O o) { o.robust_window_hold_s = 0.0; }, [](O o) { o.robust_window_hold_s = -1.0; }},
      {"robust_window_min_scale_m", [](O o) { o.robust_window_min_scale_m = 0.0; },
       [](O o) { o.robust_window_min_scale_m = -1.0; }},
      {"gnss_chi2_gate", [](O o) { o.gnss_chi2_gate = -1.0; }, [](O o) { o.gnss_chi2_gate = kNan; }},
      {"gnss_gate_max_consecutive", [](O o) { o.gnss_gate_max_consecutive = 0; },
       [](O o) { o.gnss_gate_max_consecutive = -1; }},
      {"gnss_step_gate", [](O o) { o.gnss_step_gate = -1.0; }, [](O o) { o.gnss_step_gate = kNan; }},
      {"gnss_reanchor_step_gate", [](O o) { o.gnss_reanchor_step_gate = 0.0; },
       [](O o) { o.gnss_reanchor_step_gate = kNan; }},
      {"gnss_step_sigma_h_m", [](O o) { o.gnss_step_sigma_h_m = 0.3; }, [](O o) { o.gnss_step_sigma_h_m = 0.0; }},
      {"gnss_step_sigma_u_m", [](O o) { o.gnss_step_sigma_u_m = 0.6; }, [](O o) { o.gnss_step_sigma_u_m = -1.0; }},
      {"gnss_noise_scale_time_s", [](O o) { o.gnss_noise_scale_time_s = 0.0; },
       [](O o) { o.gnss_noise_scale_time_s = kInf; }},
      {"gnss_noise_scale_max", [](O o) { o.gnss_noise_scale_max = 1.0; }, [](O o) { o.gnss_noise_scale_max = 0.5; }},
      {"gnss_noise_scale_correlation", [](O o) { o.gnss_noise_scale_correlation = false; }, nullptr},
      {"gnss_velocity", [](O o) { o.gnss_velocity = true; }, nullptr},
      {"gnss_velocity_cov_scale", [](O o) { o.gnss_velocity_cov_scale = 4.0; },
       [](O o) { o.gnss_velocity_cov_scale = 0.0; }},
      {"zupt", [](O o) { o.zupt = false; }, nullptr},
      {"zupt_sigma_mps", [](O o) { o.zupt_sigma_mps = 0.01; }, [](O o) { o.zupt_sigma_mps = 0.0; }},
      {"stationary_gyro_radps", [](O o) { o.stationary_gyro_radps = 0.01; },
       [](O o) { o.stationary_gyro_radps = -0.01; }},
      {"stationary_accel_mps2", [](O o) { o.stationary_accel_mps2 = 0.1; },
       [](O o) { o.stationary_accel_mps2 = kInf; }},
      {"nhc", [](O o) { o.nhc = false; }, nullptr},
      {"nhc_sigma_mps", [](O o) { o.nhc_sigma_mps = 0.2; }, [](O o) { o.nhc_sigma_mps = 0.0; }},
      {"nhc_mount_calibration", [](O o) { o.nhc_mount_calibration = false; }, nullptr},
      {"nhc_mount_time_constant_s", [](O o) { o.nhc_mount_time_constant_s = 30.0; },
       [](O o) { o.nhc_mount_time_constant_s = 0.0; }},
      {"l_b_nhc_m", [](O o) { o.l_b_nhc_m = Eigen::Vector3d(0.0, -0.5, 0.0); },
       [](O o) { o.l_b_nhc_m = Eigen::Vector3d(0, 1000.0, 0); }},
      {"nhc_point_calibration", [](O o) { o.nhc_point_calibration = !o.nhc_point_calibration; }, nullptr},
      {"lag_s", [](O o) { o.lag_s = kInf; }, [](O o) { o.lag_s = 0.0; }},
      {"smoothing_latency", [](O o) { o.smoothing_latency = 3; }, [](O o) { o.smoothing_latency = -1; }},
      {"max_node_interval_s", [](O o) { o.max_node_interval_s = 0.5; }, [](O o) { o.max_node_interval_s = 0.0; }},
      {"max_iterations", [](O o) { o.max_iterations = 4; }, [](O o) { o.max_iterations = 0; }},
      {"chain_solver", [](O o) { o.chain_solver = false; }, nullptr},
      {"solver_function_tolerance", [](O o) { o.solver_function_tolerance = 1e-8; },
       [](O o) { o.solver_function_tolerance = -1e-6; }},
      {"max_solve_time_s", [](O o) { o.max_solve_time_s = 0.02; }, [](O o) { o.max_solve_time_s = kInf; }},
      {"reintegrate_bias_threshold", [](O o) { o.reintegrate_bias_threshold = 0.0; },
       [](O o) { o.reintegrate_bias_threshold = -0.1; }},
      {"max_propagation_s", [](O o) { o.max_propagation_s = 10.0; }, [](O o) { o.max_propagation_s = 0.0; }},
      {"max_imu_gap_s", [](O o) { o.max_imu_gap_s = 0.2; }, [](O o) { o.max_imu_gap_s = -0.5; }},
      {"init_min_speed_mps", [](O o) { o.init_min_speed_mps = 0.0; }, [](O o) { o.init_min_speed_mps = -1.0; }},
      {"init_min_fixes", [](O o) { o.init_min_fixes = 5; }, [](O o) { o.init_min_fixes = 1; }},
      {"init_yaw_sigma_rad", [](O o) { o.init_yaw_sigma_rad = 0.5; }, [](O o) { o.init_yaw_sigma_rad = 0.0; }},
      {"init_static_s", [](O o) { o.init_static_s = 0.0; }, [](O o) { o.init_static_s = kNan; }},
      {"nis_reset_threshold", [](O o) { o.nis_reset_threshold = kInf; }, [](O o) { o.nis_reset_threshold = 0.0; }},
      {"nis_reset_epochs", [](O o) { o.nis_reset_epochs = 1; }, [](O o) { o.nis_reset_epochs = 0; }},
      {"reanchor_outage_s", [](O o) { o.reanchor_outage_s = 10.0; }, [](O o) { o.reanchor_outage_s = 0.0; }},
      {"output_consider_gnss_error", [](O o) { o.output_consider_gnss_error = false; }, nullptr},
      {"gnss_consensus_window_s", [](O o) { o.gnss_consensus_window_s = 30.0; },
       [](O o) { o.gnss_consensus_window_s = -1.0; }},
      {"gnss_consensus_min_fixes", [](O o) { o.gnss_consensus_min_fixes = 6; },
       [](O o) { o.gnss_consensus_min_fixes = 1; }},
      {"gnss_consensus_min_span_s", [](O o) { o.gnss_consensus_min_span_s = 0.0; },
       [](O o) { o.gnss_consensus_min_span_s = kNan; }},
  };
}

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(EstimatorOptions, DefaultsAreValid) { EXPECT_TRUE(EstimatorOptions{}.validate().ok()); }

TEST(EstimatorOptions, EveryOutOfRangeValueIsNamed) {
  for (const Case& c : cases()) {
    if (!c.invalid) continue;
    EstimatorOptions o;
    c.invalid(o);
    const Status st = o.validate();
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument) << c.field;
    EXPECT_NE(st.message().find(std::string(c.field) + " "), std::string::npos) << c.field << ": " << st.message();
  }
}

TEST(EstimatorOptions, EveryValidAlternativeValidates) {
  for (const Case& c : cases()) {
    EstimatorOptions o;
    c.valid(o);
    EXPECT_TRUE(o.validate().ok()) << c.field << ": " << o.validate().message();
  }
}

TEST(EstimatorOptions, AllErrorsReportedAtOnce) {
  EstimatorOptions o;
  o.zupt_sigma_mps = -1.0;
  o.max_iterations = 0;
  o.lag_s = kNan;
  const Status st = o.validate();
  ASSERT_FALSE(st.ok());
  for (const char* f : {"zupt_sigma_mps", "max_iterations", "lag_s"}) {
    EXPECT_NE(st.message().find(f), std::string::npos) << f;
  }
}

TEST(EstimatorOptions, RotationChecks) {
  EstimatorOptions o;
  o.R_v_b = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_TRUE(o.validate().ok());
  o.R_v_b(0, 0) += 1e-3;  // not orthonormal
  EXPECT_FALSE(o.validate().ok());
  o.R_v_b = -Eigen::Matrix3d::Identity();  // det -1
  EXPECT_FALSE(o.validate().ok());
  o.R_v_b = Eigen::Matrix3d::Identity();
  o.R_v_b(1, 2) = kNan;
  EXPECT_FALSE(o.validate().ok());
  o.R_v_b = Eigen::Matrix3d::Identity();
  o.lag_s = -kInf;
  EXPECT_FALSE(o.validate().ok());
}

TEST(EstimatorOptions, ToStringHasEveryFieldOnItsOwnLine) {
  const std::vector<Case> cs = cases();
  const std::vector<std::string> base = lines(EstimatorOptions{}.toString());
  ASSERT_EQ(base.size(), cs.size() + 1);  // title + one line per field
  for (std::size_t i = 0; i < cs.size(); ++i) {
    EXPECT_EQ(base[i + 1].rfind("  " + std::string(cs[i].field) + " = ", 0), 0u) << base[i + 1];
  }
  // Changing a field changes exactly its own line.
  for (std::size_t i = 0; i < cs.size(); ++i) {
    EstimatorOptions o;
    cs[i].valid(o);
    const std::vector<std::string> changed = lines(o.toString());
    ASSERT_EQ(changed.size(), base.size());
    for (std::size_t k = 0; k < base.size(); ++k) {
      if (k == i + 1) {
        EXPECT_NE(changed[k], base[k]) << cs[i].field;
      } else {
        EXPECT_EQ(changed[k], base[k]) << cs[i].field << " also changed line " << k;
      }
    }
  }
  // Units are shown.
  const std::string s = EstimatorOptions{}.toString();
  EXPECT_NE(s.find("lag_s = 10  [s"), std::string::npos) << s;
  EXPECT_NE(s.find("imu.gyro_white_radps_sqrthz = 0.003  [rad/s/sqrt(Hz)]"), std::string::npos) << s;
  EstimatorOptions batch;
  batch.lag_s = kInf;
  EXPECT_NE(batch.toString().find("lag_s = inf"), std::string::npos);
}

}  // namespace
}  // namespace rtfgo
