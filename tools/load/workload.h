// What rtfgo-load sends: a few base streams (simulated vehicles, or one
// dataset) and, per vehicle, where in its stream it starts and when in the
// batch period it sends (the phase model of load.h). Batches are cut on the
// fly (fixed IMU count per batch, each with the fixes up to its last IMU time)
// so N vehicles share the base streams' memory.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rtfgo/options.h"
#include "rtfgo/types.h"
#include "tools/load/load.h"

namespace rtfgo::load {

struct BaseStream {
  std::vector<ImuSample> imu;   // strictly increasing t_ns
  std::vector<GnssFix> gnss;    // strictly increasing t_ns
  EstimatorOptions options;     // session options for vehicles on this stream
};

struct VehiclePlan {
  std::string id;
  int stream = 0;
  std::size_t imu_begin = 0;          // first IMU sample sent
  std::int64_t send_phase_ns = 0;     // offset of its sends inside the batch period
};

struct Workload {
  std::vector<BaseStream> streams;
  std::vector<VehiclePlan> vehicles;
  std::size_t imu_per_batch = 10;
  std::size_t batches_per_vehicle = 0;
  std::int64_t batch_period_ns = 100000000;

  // Batch j (0-based) of vehicle v: its IMU samples and the fixes with
  // t in (previous batch's last IMU time, this batch's last IMU time].
  void batch(std::size_t v, std::size_t j, std::vector<ImuSample>* imu, std::vector<GnssFix>* gnss) const;
  // Scheduled send of batch j of vehicle v, ns after the run's start.
  std::int64_t dueNs(std::size_t v, std::size_t j) const {
    return vehicles[v].send_phase_ns + static_cast<std::int64_t>(j + 1) * batch_period_ns;
  }
};

Result<Workload> makeWorkload(const LoadConfig& config);

}  // namespace rtfgo::load
