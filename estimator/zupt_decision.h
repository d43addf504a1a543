// The zero-velocity (ZUPT) decision for a new smoother node.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "estimator/imu_buffer.h"
#include "estimator/preintegration.h"
#include "estimator/smoother.h"
#include "rtfgo/options.h"

namespace rtfgo {

// Whether a new node at t_ns is standing still (`pre`: newest node -> t_ns, the
// IMU prediction tested): a slow newest state, a quiet IMU, a slow prediction and no
// horizontal acceleration (the tests and their thresholds: zupt_decision.cc).
bool stationaryAt(const FixedLagSmoother& smoother, const ImuBuffer& imu, const EstimatorOptions& options,
                  const Eigen::Vector3d& g_w, TimeNs t_ns, const std::shared_ptr<Preintegration>& pre);

}  // namespace rtfgo
