#include "tools/spp/spp_run.h"

#include <cmath>
#include <cstdio>
#include <memory>

#include "gnss/geodetic.h"
#include "gnss/rinex_nav.h"
#include "gnss/rinex_obs.h"
#include "io/gps_time.h"
#include "rtfgo/io/rtklib_pos.h"

namespace rtfgo::tools {

namespace {
struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};
}  // namespace

Status writeSppPos(const std::string& path, const std::vector<gnss::SppSolution>& solutions,
                   const std::vector<std::string>& header_lines) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "w"));
  if (!f) return Status(StatusCode::kIoError, "cannot write '" + path + "'");
  for (const std::string& l : header_lines) std::fprintf(f.get(), "%% %s\n", l.c_str());
  std::fprintf(f.get(), "%%\n%% (lat/lon/height=WGS84/ellipsoidal,Q=1:fix,2:float,3:sbas,4:dgps,5:single,6:ppp,ns=# of satellites)\n");
  std::fprintf(f.get(),
               "%%  GPST                  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   sdu(m)  "
               "sdne(m)  sdeu(m)  sdun(m) age(s)  ratio\n");
  for (const gnss::SppSolution& s : solutions) {
    const gnss::Geodetic g = gnss::ecefToGeodetic(s.p_e_m);
    const Eigen::Matrix3d r = gnss::enuFromEcef(g);
    const Eigen::Matrix3d cov_enu = r * s.cov_p_e_m2 * r.transpose();
    const Eigen::Matrix<double, 6, 1> sd = io::rtklibSdFromEnuCov(cov_enu);
    std::fprintf(f.get(), "%s %14.9f %14.9f %10.4f %3d %3d %8.4f %8.4f %8.4f %8.4f %8.4f %8.4f %6.2f %6.1f\n",
                 io::formatGpstCalendar(s.t_ns, 3).c_str(), g.lat_rad * 180.0 / M_PI, g.lon_rad * 180.0 / M_PI, g.h_m, 5,
                 static_cast<int>(s.used.size()), sd[0], sd[1], sd[2], sd[3], sd[4], sd[5], 0.0, 0.0);
  }
  const bool ok = std::ferror(f.get()) == 0;
  if (std::fclose(f.release()) != 0 || !ok) return Status(StatusCode::kIoError, "error writing '" + path + "'");
  return Status::Ok();
}

Result<SppRunResult> runSpp(const SppRunOptions& options) {
  if (Status s = options.spp.validate(); !s.ok()) return s;
  if (options.nav_paths.empty()) return Status(StatusCode::kInvalidArgument, "at least one navigation file is needed");
  SppRunResult result;
  gnss::NavData nav;
  for (const std::string& p : options.nav_paths) {
    Result<gnss::NavFile> n = gnss::readRinexNav(p);
    if (!n.ok()) return n.status();
    for (const std::string& w : n->warnings) result.warnings.push_back(p + ": " + w);
    if (n->warnings_suppressed > 0)
      result.warnings.push_back(p + ": " + std::to_string(n->warnings_suppressed) + " more warnings");
    nav.merge(n->data);
  }
  Result<gnss::ObservationFile> obs = gnss::readRinexObs(options.obs_path);
  if (!obs.ok()) return obs.status();
  for (const std::string& w : obs->warnings) result.warnings.push_back(options.obs_path + ": " + w);
  if (obs->warnings_suppressed > 0) {
    result.warnings.push_back(options.obs_path + ": " + std::to_string(obs->warnings_suppressed) + " more warnings");
  }

  Eigen::Vector3d p_start = Eigen::Vector3d::Zero();
  for (const gnss::ObservationEpoch& e : obs->epochs) {
    ++result.epochs;
    gnss::SppSolution s = gnss::solveSinglePoint(e, nav, options.spp, p_start);
    ++result.outcome_counts[static_cast<int>(s.outcome)];
    // The next epoch starts from the converged position even when the
    // validation rejected it (RTKLIB keeps sol.rr the same way).
    if (s.outcome == gnss::SppOutcome::kOk || s.outcome == gnss::SppOutcome::kChiSquareRejected ||
        s.outcome == gnss::SppOutcome::kGdopTooLarge) {
      p_start = s.p_e_m;
    }
    if (s.outcome == gnss::SppOutcome::kOk) result.solutions.push_back(std::move(s));
  }
  if (!options.out_path.empty()) {
    std::vector<std::string> header = {"program   : rtfgo-spp", "inp file  : " + options.obs_path};
    for (const std::string& p : options.nav_paths) header.push_back("inp file  : " + p);
    if (!obs->epochs.empty()) {
      header.push_back("obs start : " + io::formatGpstCalendar(obs->epochs.front().t_ns, 1) + " GPST");
      header.push_back("obs end   : " + io::formatGpstCalendar(obs->epochs.back().t_ns, 1) + " GPST");
    }
    if (Status s = writeSppPos(options.out_path, result.solutions, header); !s.ok()) return s;
  }
  return result;
}

}  // namespace rtfgo::tools
