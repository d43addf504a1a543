#include "rtfgo/io/imu_csv.h"

#include <array>
#include <cmath>

#include "io/csv_util.h"

namespace rtfgo::io {

namespace {
constexpr std::array<const char*, 7> kColumns = {"t_gps_s",  "ax_mps2",  "ay_mps2", "az_mps2",
                                                 "gx_radps", "gy_radps", "gz_radps"};
}  // namespace

Result<std::vector<ImuSample>> readImuCsv(const std::string& path, ReadReport* report) {
  ReadReport local;
  ReadReport& rep = report != nullptr ? *report : local;
  rep = ReadReport{};
  LineReader reader(path);
  if (!reader.isOpen()) return Status(StatusCode::kIoError, "cannot open IMU file '" + path + "'");

  std::string line;
  Status header_status = readCsvHeader(&reader, "IMU", path, &line);
  if (!header_status.ok()) return header_status;

  const std::vector<std::string_view> header = splitChar(line, ',');
  std::array<int, 7> col{};
  for (std::size_t k = 0; k < kColumns.size(); ++k) {
    col[k] = findColumn(header, kColumns[k]);
    if (col[k] < 0) {
      return Status(StatusCode::kParseError, "IMU file '" + path + "' line " +
                                                 std::to_string(reader.lineNumber()) + ": header lacks column '" +
                                                 kColumns[k] + "'");
    }
  }

  std::vector<ImuSample> samples;
  while (reader.next(&line)) {
    if (isIgnorableCsvLine(line)) continue;
    ++rep.lines;
    const std::size_t n = reader.lineNumber();
    auto skip = [&](const std::string& why) {
      ++rep.skipped;
      addWarning(&rep, n, why);
    };
    const std::vector<std::string_view> cells = splitChar(line, ',');
    if (cells.size() != header.size()) {
      skip("expected " + std::to_string(header.size()) + " cells, got " + std::to_string(cells.size()));
      continue;
    }
    ImuSample s;
    if (!parseSecondsToNs(cells[col[0]], &s.t_ns) || s.t_ns < 0) {
      skip("bad time '" + std::string(cells[col[0]].substr(0, 40)) + "'");
      continue;
    }
    double v[6];
    bool ok = true;
    for (int k = 0; k < 6 && ok; ++k) {
      if (!parseFiniteDouble(cells[col[k + 1]], &v[k])) {
        skip(std::string("malformed or non-finite ") + kColumns[k + 1]);
        ok = false;
      }
    }
    if (!ok) continue;
    s.f_b = Eigen::Vector3d(v[0], v[1], v[2]);
    s.w_b = Eigen::Vector3d(v[3], v[4], v[5]);
    if (s.f_b.cwiseAbs().maxCoeff() > kMaxAbsSpecificForceMps2 ||
        s.w_b.cwiseAbs().maxCoeff() > kMaxAbsAngularRateRadps) {
      skip("implausible specific force or angular rate");
      continue;
    }
    if (!samples.empty() && s.t_ns <= samples.back().t_ns) {
      skip(s.t_ns == samples.back().t_ns ? "duplicate time stamp" : "time goes backwards");
      continue;
    }
    samples.push_back(s);
    ++rep.accepted;
  }
  if (samples.empty()) {
    return Status(StatusCode::kParseError, "IMU file '" + path + "' has no valid sample (" +
                                               std::to_string(rep.lines) + " data lines)");
  }
  return samples;
}

}  // namespace rtfgo::io
