// Reproduces the GNSS-only rows of ../shared/data/BASELINES.md to the printed
// precision: each GNSS input file is scored as if it were the estimate (every
// fix that rtfgo::io accepts is a valid sample) with the evaluator defaults,
// on the 1 Hz truth grid and on the full truth grid. Skipped when the shared
// data are absent (RTFGO_SHARED_DATA, default <source>/../shared/data).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "eval/metrics.h"
#include "eval/table.h"
#include "io/dataset.h"
#include "io/truth_csv.h"
#include "rtfgo/io/rtklib_pos.h"
#include "tests/support/test_files.h"

namespace rtfgo::eval {
namespace {

using test::sharedDataDir;

bool exists(const std::string& path) { return std::ifstream(path).good(); }

struct Dataset {
  std::vector<TruthPoint> truth;
  std::vector<SegmentSpec> segments;
};

Dataset loadDataset(const std::string& dir) {
  Dataset d;
  const Result<std::vector<io::TruthSample>> truth = io::readTruthCsv(dir + "/truth.csv");
  EXPECT_TRUE(truth.ok()) << truth.status().toString();
  if (truth.ok()) {
    for (const io::TruthSample& s : truth.value()) d.truth.push_back({s.t_ns, s.lat_deg, s.lon_deg, s.h_m});
  }
  const Result<io::DatasetInfo> info = io::readDatasetJson(dir);
  EXPECT_TRUE(info.ok()) << info.status().toString();
  if (info.ok()) {
    for (const io::Segment& seg : info->segments) {
      SegmentSpec spec{seg.name, {}};
      for (const auto& w : seg.windows) spec.windows.push_back({w.first, w.second});
      d.segments.push_back(spec);
    }
  }
  return d;
}

std::vector<EstimatePoint> loadPos(const std::string& path) {
  std::vector<EstimatePoint> out;
  const Result<std::vector<GnssFix>> fixes = io::readRtklibPos(path);
  EXPECT_TRUE(fixes.ok()) << path << ": " << fixes.status().toString();
  if (fixes.ok()) {
    for (const GnssFix& f : fixes.value()) out.push_back({f.t_ns, f.lat_deg, f.lon_deg, f.h_m});
  }
  return out;
}

// One BASELINES.md row: the cells after "| dataset | estimate | segment |".
struct Row {
  const char* estimate;
  const char* segment;
  const char* cells;
};

void checkRows(const std::string& dataset, bool truth_1hz, const std::vector<Row>& rows) {
  const std::string dir = sharedDataDir() + "/" + dataset;
  const Dataset d = loadDataset(dir);
  ASSERT_FALSE(d.truth.empty());
  MetricsOptions options;
  options.truth_1hz = truth_1hz;
  for (const Row& row : rows) {
    const std::vector<EstimatePoint> est = loadPos(dir + "/" + row.estimate);
    ASSERT_FALSE(est.empty()) << row.estimate;
    const SegmentSpec* spec = nullptr;
    for (const SegmentSpec& s : d.segments) {
      if (s.name == row.segment) spec = &s;
    }
    ASSERT_NE(spec, nullptr) << dataset << " has no segment " << row.segment;
    const SegmentMetrics m = evaluate(d.truth, est, {*spec}, options).at(0);
    EXPECT_EQ(formatMetricsCells(m), row.cells)
        << dataset << " | " << row.estimate << " | " << row.segment << (truth_1hz ? " (1 Hz)" : " (truth grid)");
  }
}

class EvalBaselines : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!exists(sharedDataDir() + "/BASELINES.md") || !exists(sharedDataDir() + "/drive-0708/truth.csv")) {
      GTEST_SKIP() << "shared data not found at " << sharedDataDir() << " (set RTFGO_SHARED_DATA)";
    }
  }
};

TEST_F(EvalBaselines, Drive0708OneHertz) {
  checkRows("drive-0708", true, {
      {"gnss.pos", "whole", "549 | 99.8 | 0.00 | 0.00 | 0.00 | 0.00 | 0.00 | 0.07 | 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8"},
      {"gnss.pos", "coast", "164 | 100.0 | 0.01 | 0.01 | 0.00 | 0.00 | 0.00 | 0.07 | 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0"},
      {"gnss_coast.pos", "whole", "549 | 69.9 | 0.00 | 0.00 | 0.00 | 0.00 | 0.00 | 0.00 | 69.9 / 69.9 / 69.9 / 69.9 / 69.9 / 69.9 / 69.9 / 69.9"},
      {"gnss_coast.pos", "coast", "164 | 0.0 | - | - | - | - | - | - | 0.0 / 0.0 / 0.0 / 0.0 / 0.0 / 0.0 / 0.0 / 0.0"},
      {"gnss_rtk.pos", "whole", "549 | 99.8 | 0.00 | 0.00 | 0.00 | 0.00 | 0.00 | 0.07 | 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8"},
      {"gnss_rtk.pos", "coast", "164 | 100.0 | 0.01 | 0.01 | 0.00 | 0.00 | 0.00 | 0.07 | 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0"},
      {"gnss_urban.pos", "whole", "549 | 42.6 | 14.74 | 13.00 | 6.95 | 5.94 | 20.81 | 76.87 | 0.0 / 0.5 / 16.6 / 37.7 / 40.4 / 40.4 / 40.4 / 41.2"},
      {"gnss_urban.pos", "coast", "164 | 41.5 | 15.96 | 14.01 | 7.64 | 6.56 | 26.42 | 75.85 | 0.0 / 0.6 / 12.8 / 34.8 / 39.0 / 39.0 / 39.0 / 39.6"},
  });
}

TEST_F(EvalBaselines, Drive0708TruthGrid4Hz) {
  checkRows("drive-0708", false, {
      {"gnss.pos", "whole", "2189 | 99.8 | 0.10 | 0.10 | 0.01 | 0.03 | 0.22 | 0.38 | 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8"},
      {"gnss.pos", "coast", "652 | 100.0 | 0.10 | 0.10 | 0.01 | 0.03 | 0.22 | 0.36 | 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0"},
      {"gnss_coast.pos", "whole", "2189 | 68.5 | 0.10 | 0.09 | 0.01 | 0.02 | 0.22 | 0.38 | 68.5 / 68.5 / 68.5 / 68.5 / 68.5 / 68.5 / 68.5 / 68.5"},
      {"gnss_coast.pos", "coast", "652 | 0.0 | - | - | - | - | - | - | 0.0 / 0.0 / 0.0 / 0.0 / 0.0 / 0.0 / 0.0 / 0.0"},
      {"gnss_rtk.pos", "whole", "2189 | 99.8 | 0.10 | 0.10 | 0.01 | 0.03 | 0.22 | 0.38 | 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8 / 99.8"},
      {"gnss_rtk.pos", "coast", "652 | 100.0 | 0.10 | 0.10 | 0.01 | 0.03 | 0.22 | 0.36 | 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0 / 100.0"},
      {"gnss_urban.pos", "whole", "2189 | 34.1 | 13.15 | 11.64 | 6.13 | 5.91 | 24.97 | 76.87 | 0.0 / 0.3 / 13.5 / 29.4 / 31.7 / 32.1 / 32.5 / 33.3"},
      {"gnss_urban.pos", "coast", "652 | 31.9 | 15.42 | 13.53 | 7.39 | 6.51 | 34.89 | 75.85 | 0.0 / 0.2 / 10.4 / 25.3 / 29.3 / 29.6 / 29.9 / 30.5"},
  });
}

TEST_F(EvalBaselines, UrbanNavHkMu1) {
  // 1 Hz truth: the 1 Hz grid keeps every row (both settings give these rows).
  const std::vector<Row> rows{
      {"gnss.pos", "whole", "787 | 83.5 | 6.43 | 2.89 | 5.75 | 5.55 | 10.45 | 11.62 | 0.0 / 3.2 / 36.8 / 77.4 / 83.5 / 83.5 / 83.5 / 83.5"},
      {"gnss.pos", "paper", "765 | 83.0 | 6.45 | 2.80 | 5.81 | 5.37 | 10.50 | 11.62 | 0.0 / 3.3 / 37.4 / 76.7 / 83.0 / 83.0 / 83.0 / 83.0"},
      {"gnss.pos", "loop1", "374 | 100.0 | 7.33 | 2.81 | 6.77 | 6.88 | 10.88 | 11.62 | 0.0 / 0.0 / 28.3 / 87.2 / 100.0 / 100.0 / 100.0 / 100.0"},
      {"gnss.pos", "loop2", "392 | 66.8 | 4.93 | 2.77 | 4.07 | 3.77 | 8.04 | 8.60 | 0.0 / 6.4 / 45.9 / 66.8 / 66.8 / 66.8 / 66.8 / 66.8"},
      {"gnss_f9p.pos", "loop1", "374 | 100.0 | 7.33 | 2.81 | 6.77 | 6.88 | 10.88 | 11.62 | 0.0 / 0.0 / 28.3 / 87.2 / 100.0 / 100.0 / 100.0 / 100.0"},
      {"gnss_m8t.pos", "whole", "787 | 93.8 | 147.54 | 126.05 | 76.67 | 67.25 | 359.76 | 566.80 | 0.0 / 1.9 / 5.5 / 11.7 / 16.9 / 20.8 / 29.0 / 40.8"},
      {"gnss_m8t.pos", "paper", "765 | 93.6 | 149.58 | 127.76 | 77.79 | 69.93 | 360.63 | 566.80 | 0.0 / 2.0 / 5.6 / 10.7 / 15.2 / 19.1 / 27.5 / 39.6"},
      {"gnss_m8t.pos", "loop1", "374 | 94.7 | 171.03 | 143.86 | 92.49 | 42.68 | 398.99 | 566.80 | 0.0 / 4.0 / 11.0 / 16.8 / 24.9 / 28.6 / 35.6 / 50.8"},
      {"gnss_m8t.pos", "loop2", "392 | 92.6 | 125.11 | 109.75 | 60.08 | 87.29 | 236.53 | 446.31 | 0.0 / 0.0 / 0.5 / 4.8 / 5.9 / 9.9 / 19.6 / 28.8"},
  };
  checkRows("urbannav-hk-mu1", true, rows);
  checkRows("urbannav-hk-mu1", false, {rows[2], rows[3]});
}

TEST_F(EvalBaselines, Walk0827SnapsTruthOneMillisecondBeforeTheFixes) {
  // Truth at .749/.999 s, fixes at .750/.000 s: every truth row takes the fix
  // 1 ms later (the snap rule); without it the first row has no solution.
  checkRows("walk-0827", false, {
      {"gnss.pos", "whole", "349 | 100.0 | 21.41 | 8.47 | 19.67 | 21.32 | 24.23 | 28.14 | 0.0 / 0.0 / 0.0 / 0.0 / 0.0 / 16.0 / 100.0 / 100.0"},
  });
  checkRows("walk-0827", true, {
      {"gnss.pos", "whole", "89 | 100.0 | 21.44 | 8.47 | 19.70 | 21.15 | 24.58 | 26.72 | 0.0 / 0.0 / 0.0 / 0.0 / 0.0 / 15.7 / 100.0 / 100.0"},
  });
}

}  // namespace
}  // namespace rtfgo::eval
