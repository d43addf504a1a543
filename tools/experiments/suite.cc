#include "tools/experiments/suite.h"

#include <filesystem>

namespace rtfgo::experiments {
namespace {

namespace fs = std::filesystem;

std::vector<Ablation> allAblations() {
  return {
      {"robust_loss_off", "GNSS position factor without robust loss (Huber -> none)", R"({"gnss_loss": "none"})"},
      {"gating_off", "no chi^2 gate of fixes against the IMU prediction", R"({"gnss_chi2_gate": 0.0})"},
      {"zupt_off", "no zero-velocity update when stationary", R"({"zupt": false})"},
      {"nhc_off", "no non-holonomic constraint", R"({"nhc": false})"},
      {"gnss_velocity_on", "receiver velocity factors (where the input has velocity)", R"({"gnss_velocity": true})"},
      {"mount_calibration_off", "no online NHC mount (pitch/yaw) calibration", R"({"nhc_mount_calibration": false})"},
      {"nhc_point_on", "online non-holonomic point (rear axle) estimate from turns", R"({"nhc_point_calibration": true})"},
      {"time_offset_off", "no online IMU-to-GNSS time offset estimate", R"({"estimate_time_offset": false})"},
      {"noise_scale_off", "no online estimate of the receiver's covariance understatement", R"({"gnss_noise_scale_time_s": 0.0})"},
      {"step_test_on", "fix-to-fix step test of the GNSS (gnss_step_gate 16.27)", R"({"gnss_step_gate": 16.27})"},
      {"reanchor_check_off", "runs of gate failures re-anchor without the step check", R"({"gnss_reanchor_step_gate": 0.0})"},
  };
}

}  // namespace

Result<Grid> gridByName(const std::string& name) {
  Grid g;
  g.name = name;
  if (name == "small") {
    g.curve_taus = {1};
    g.sweep_taus = {0};
    g.lags_s = {2.0, 10.0};
    g.caps_s = {0.0, 1.0, 4.0, 15.0};
    for (const Ablation& a : allAblations()) {
      if (a.name == "gating_off" || a.name == "nhc_off") g.ablations.push_back(a);
    }
  } else if (name == "full") {
    g.curve_taus = {1, 3, 5};
    g.sweep_taus = {0, 1, 2, 3, 5, 10, 20, 30};
    g.lags_s = {1, 2, 5, 10, 20, 30, 50, 100};
    g.caps_s = {0, 1, 2, 4, 8, 15};
    g.ablations = allAblations();
  } else {
    return Status(StatusCode::kInvalidArgument, "unknown grid '" + name + "' (small | full)");
  }
  return g;
}

std::vector<DatasetSpec> defaultSuite(const std::string& source_dir, const std::string& shared_data_dir,
                                      std::vector<std::string>* missing) {
  const std::string drive = source_dir + "/tests/data/drive-0708";
  const std::string urban = shared_data_dir + "/urbannav-hk-mu1";
  const std::string walk = shared_data_dir + "/walk-0827";
  const std::vector<DatasetSpec> all = {
      {"drive-0708-coast", "drive-0708 coast (RTK, 11 x 15 s outages)", drive, drive + "/gnss_coast.pos", {"whole", "coast"}, "", {}},
      {"drive-0708-urban", "drive-0708 urban (synthetic degradation)", drive, drive + "/gnss_urban.pos", {"whole", "coast"}, "", {}},
      {"urbannav-f9p", "UrbanNav-HK-MU1 F9P", urban, urban + "/gnss_f9p.pos", {"whole", "loop1", "loop2"}, "", {}},
      {"urbannav-m8t", "UrbanNav-HK-MU1 M8T", urban, urban + "/gnss_m8t.pos", {"whole", "loop1", "loop2"}, "", {}},
      {"walk-0827", "walk-0827 (handheld, SPP)", walk, walk + "/gnss.pos", {"whole"}, "", {}},
      {"urbannav-m8t-spp", "UrbanNav-HK-MU1 M8T, loosely coupled on RTKLIB SPP", urban, urban + "/gnss_m8t_spp.pos",
       {"whole", "loop1", "loop2"}, "", {}},
      {"urbannav-m8t-raw", "UrbanNav-HK-MU1 M8T, tightly coupled on the raw observations", urban,
       urban + "/gnss_m8t_spp.pos", {"whole", "loop1", "loop2"},
       urban + "/rinex/UrbanNav-HK-Medium-Urban-1.ublox.m8t.GC.obs",
       {urban + "/rinex/hksc137c.21n", urban + "/rinex/hksc137c.21f"}},
      {"urbannav-f9p-spp", "UrbanNav-HK-MU1 F9P, loosely coupled on RTKLIB SPP", urban, urban + "/gnss_f9p_spp.pos",
       {"whole", "loop1", "loop2"}, "", {}},
      {"urbannav-f9p-raw", "UrbanNav-HK-MU1 F9P, tightly coupled on the raw observations (GPS + BeiDou)", urban,
       urban + "/gnss_f9p_spp.pos", {"whole", "loop1", "loop2"},
       urban + "/rinex/UrbanNav-HK-Medium-Urban-1.ublox.f9p.obs",
       {urban + "/rinex/hksc137c.21n", urban + "/rinex/hksc137c.21f"}},
      {"walk-0827-raw", "walk-0827, tightly coupled on the raw observations (4 GPS satellites)", walk,
       walk + "/gnss.pos", {"whole"}, walk + "/rinex/gnss_1730.obs", {walk + "/rinex/gnss_1730.nav"}},
  };
  std::vector<DatasetSpec> out;
  for (const DatasetSpec& d : all) {
    std::error_code ec;
    const bool raw_ok = d.rinex_obs_path.empty() || fs::is_regular_file(d.rinex_obs_path, ec);
    if (raw_ok && fs::is_regular_file(d.gnss_path, ec) && fs::is_regular_file(d.dir + "/imu.csv", ec)) {
      out.push_back(d);
    } else if (missing) {
      missing->push_back(d.id + " (" + d.gnss_path + ")");
    }
  }
  return out;
}

DatasetSpec datasetFromPaths(const std::string& dir, const std::string& gnss_path) {
  DatasetSpec d;
  d.dir = dir;
  d.gnss_path = gnss_path.empty() ? dir + "/gnss.pos" : gnss_path;
  const std::string folder = fs::path(dir).lexically_normal().filename().string().empty()
                                 ? fs::path(dir).lexically_normal().parent_path().filename().string()
                                 : fs::path(dir).lexically_normal().filename().string();
  d.id = folder + "-" + fs::path(d.gnss_path).stem().string();
  d.label = folder + " " + fs::path(d.gnss_path).filename().string();
  return d;
}

}  // namespace rtfgo::experiments
