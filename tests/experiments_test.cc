// rtfgo-experiments: the small grid on the shipped dataset (drive-0708, coast
// GNSS) produces every output file, finite numbers and figures that are valid
// PNGs, and the numbers are consistent: batch beats real time on the coast
// windows, availability grows with the propagation cap, A(theta) grows with theta.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "tests/support/test_files.h"
#include "tools/experiments/experiments.h"
#include "tools/experiments/integrity.h"
#include "tools/plot/error_vs_sigma.h"
#include "tools/plot/plot.h"
#include "tools/plot/png_header.h"

namespace rtfgo::experiments {
namespace {

namespace fs = std::filesystem;

const Table* findTable(const DatasetReport& d, const std::string& id) {
  for (const Section& s : d.sections) {
    for (const Table& t : s.tables) {
      if (t.id == id) return &t;
    }
  }
  return nullptr;
}

int column(const Table& t, const std::string& name) {
  for (std::size_t i = 0; i < t.columns.size(); ++i) {
    if (t.columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::size_t lineCount(const std::string& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

std::string readAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs the small grid once (CTest runs each TEST in its own process, so the
// checks share one TEST) and returns the report; figures only with gnuplot.
struct SmallRun {
  std::string out;
  Result<ExperimentReport> report = Status(StatusCode::kInternal, "not run");
  bool figures = false;
};

SmallRun runSmallGrid() {
  SmallRun run;
  run.out = ::testing::TempDir() + "/rtfgo_experiments_" + std::to_string(::getpid());
  fs::remove_all(run.out);
  ExperimentOptions o;
  const std::string drive = test::sourceDir() + "/tests/data/drive-0708";
  o.datasets = {
      DatasetSpec{"drive-coast", "drive-0708 coast", drive, drive + "/gnss_coast.pos", {"whole", "coast"}, "", {}}};
  o.config_path = test::sourceDir() + "/config/estimator.json";
  o.out_dir = run.out;
  o.grid = gridByName("small").value();
  o.figures = run.figures = plot::gnuplotAvailable();
  o.quiet = true;
  o.jobs = 2;
  run.report = runExperiments(o);
  return run;
}

void checkEveryOutputFileExists(const std::string& out, const ExperimentReport& r) {
  EXPECT_TRUE(fs::is_regular_file(out + "/summary.md"));
  EXPECT_TRUE(fs::is_regular_file(out + "/results.json"));
  EXPECT_TRUE(fs::is_regular_file(out + "/configs/gating_off.json"));
  EXPECT_TRUE(fs::is_regular_file(out + "/configs/nhc_off.json"));
  const std::string dir = out + "/drive-coast";
  for (const char* id : {"accuracy", "availability_curves", "tau_sweep", "tau_states", "lag_sweep",
                         "propagation_sweep", "ablations"}) {
    const Table* t = findTable(r.datasets[0], id);
    ASSERT_NE(t, nullptr) << id;
    EXPECT_FALSE(t->rows.empty()) << id;
    EXPECT_TRUE(fs::is_regular_file(dir + "/" + id + ".json")) << id;
    EXPECT_EQ(lineCount(dir + "/" + id + ".csv"), t->rows.size() + 1) << id;
  }
  EXPECT_GT(r.runs, 8u);
}

void checkFigures(const std::string& out, const ExperimentReport& r) {
  ASSERT_TRUE(r.figure_errors.empty()) << r.figure_errors.front();
  std::set<std::string> figures;
  for (const Section& s : r.datasets[0].sections) figures.insert(s.figures.begin(), s.figures.end());
  for (const char* name : {"error_vs_time.png", "availability_whole.png", "availability_coast.png", "tau_sweep.png",
                           "tau_states_error.png", "tau_states_cost.png", "lag_rmse.png", "lag_time.png",
                           "propagation_availability.png", "propagation_rmse.png", "integrity_gnss_only.png",
                           "integrity_batch.png", "integrity_realtime.png"}) {
    EXPECT_EQ(figures.count(name), 1u) << name;
  }
  const std::string summary = readAll(out + "/summary.md");
  for (const std::string& f : figures) {
    Result<plot::PngSize> size = plot::readPngSize(out + "/drive-coast/" + f);
    ASSERT_TRUE(size.ok()) << f << ": " << size.status().toString();
    EXPECT_GT(size->width_px, 100u);
    EXPECT_NE(summary.find("(drive-coast/" + f + ")"), std::string::npos) << f;
  }
}

void checkAccuracy(const DatasetReport& d) {
  const Table* t = findTable(d, "accuracy");
  ASSERT_NE(t, nullptr);
  const int rmse = column(*t, "3D RMSE [m]"), avail = column(*t, "availability [%]");
  ASSERT_GE(rmse, 0);
  ASSERT_GE(avail, 0);
  double batch_coast = NAN, rt_coast = NAN;
  const int misleading = column(*t, "misleading [%]"), hazardous = column(*t, "hazardous [%]"),
            ratio = column(*t, "median err/sd");
  ASSERT_GE(misleading, 0);
  ASSERT_GE(hazardous, 0);
  ASSERT_GE(ratio, 0);
  for (const auto& row : t->rows) {
    const std::string seg = row[0].text, method = row[1].text;
    // Every run states a sigma (GNSS-only: the .pos sd columns), except GNSS-only in the coast windows.
    if (!(seg == "coast" && method == "GNSS-only")) {
      EXPECT_TRUE(std::isfinite(row[misleading].number)) << seg << " " << method;
      EXPECT_TRUE(std::isfinite(row[hazardous].number)) << seg << " " << method;
      EXPECT_GE(row[ratio].number, 0.0) << seg << " " << method;  // GNSS-only: the truth is these RTK fixes
    }
    ASSERT_TRUE(std::isfinite(row[avail].number));
    EXPECT_GE(row[avail].number, 0.0);
    EXPECT_LE(row[avail].number, 100.0);
    if (method == "GNSS-only") continue;  // no fix at all in the coast windows
    EXPECT_TRUE(std::isfinite(row[rmse].number)) << seg << " " << method;
    EXPECT_GT(row[avail].number, 0.0) << seg << " " << method;
    if (seg == "coast" && method.rfind("batch", 0) == 0) batch_coast = row[rmse].number;
  }
  // The coast windows are where the GNSS is out: smoothing over both ends of an
  // outage must beat propagating forward from its start through the whole outage,
  // i.e. the real-time run with the 15 s cap (the accuracy table's real-time row has
  // the default 4 s cap and scores only the first seconds of each outage).
  const Table* sweep = findTable(d, "propagation_sweep");
  ASSERT_NE(sweep, nullptr);
  for (const char* id : {"tau_sweep", "lag_sweep", "propagation_sweep", "ablations"}) {
    const Table* w = findTable(d, id);
    ASSERT_NE(w, nullptr) << id;
    const int c = column(*w, "misleading whole [%]");
    ASSERT_GE(c, 0) << id;
    EXPECT_GE(column(*w, "misleading coast [%]"), 0) << id;
    EXPECT_GE(column(*w, "hazardous whole [%]"), 0) << id;
    EXPECT_GE(column(*w, "median err/sd whole"), 0) << id;
    for (const auto& row : w->rows) EXPECT_TRUE(std::isfinite(row[c].number)) << id << " " << row[0].text;
  }
  const int rt_rmse = column(*sweep, "3D RMSE coast [m]");
  ASSERT_GE(rt_rmse, 0);
  ASSERT_FALSE(sweep->rows.empty());
  rt_coast = sweep->rows.back()[rt_rmse].number;  // cap 15 s
  EXPECT_LE(batch_coast, rt_coast);
  EXPECT_LT(rt_coast, 5.0);  // and neither diverges
}

void checkPropagationSweep(const DatasetReport& d) {
  const Table* t = findTable(d, "propagation_sweep");
  ASSERT_NE(t, nullptr);
  ASSERT_EQ(t->rows.size(), 4u);  // caps 0, 1, 4, 15 s
  for (const char* seg : {"whole", "coast"}) {
    const int c = column(*t, std::string("avail ") + seg + " [%]");
    ASSERT_GE(c, 0) << seg;
    for (std::size_t k = 1; k < t->rows.size(); ++k) {
      EXPECT_GE(t->rows[k][c].number, t->rows[k - 1][c].number) << seg << " cap row " << k;
    }
    // A 15 s cap covers the 15 s outages almost entirely, a 1 ms cap none of them.
    EXPECT_GT(t->rows.back()[c].number, t->rows.front()[c].number + 10.0) << seg;
  }
}

void checkCurvesAndTimes(const DatasetReport& d) {
  const Table* curves = findTable(d, "availability_curves");
  ASSERT_NE(curves, nullptr);
  EXPECT_EQ(curves->rows.size(), 2u * 4u);  // 2 segments x (GNSS-only, real time, tau 1, batch)
  for (const auto& row : curves->rows) {
    for (std::size_t k = 3; k < row.size(); ++k) {
      EXPECT_GE(row[k].number, row[k - 1].number) << row[0].text << " " << row[1].text;
    }
    EXPECT_LE(row.back().number, 100.0);
  }
  const Table* lag = findTable(d, "lag_sweep");
  ASSERT_NE(lag, nullptr);
  const int mean = column(*lag, "mean update [ms]");
  ASSERT_GE(mean, 0);
  for (const auto& row : lag->rows) EXPECT_TRUE(std::isfinite(row[mean].number) && row[mean].number > 0.0);
}

TEST(Experiments, SmallGridOnTheShippedDatasetIsCompleteAndConsistent) {
  const SmallRun run = runSmallGrid();
  ASSERT_TRUE(run.report.ok()) << run.report.status().toString();
  const ExperimentReport& r = run.report.value();
  ASSERT_EQ(r.datasets.size(), 1u);
  ASSERT_TRUE(r.datasets[0].error.empty()) << r.datasets[0].error;
  {
    SCOPED_TRACE("files");
    checkEveryOutputFileExists(run.out, r);
  }
  if (run.figures) {
    SCOPED_TRACE("figures");
    checkFigures(run.out, r);
  }
  {
    SCOPED_TRACE("accuracy");
    checkAccuracy(r.datasets[0]);
  }
  {
    SCOPED_TRACE("propagation sweep");
    checkPropagationSweep(r.datasets[0]);
  }
  {
    SCOPED_TRACE("A(theta) and update times");
    checkCurvesAndTimes(r.datasets[0]);
  }
  std::error_code ec;
  fs::remove_all(run.out, ec);
}

// A hand-made track, stationary, every epoch claiming sd (1, 1, 1) m (3D sd √3 m)
// with a vertical error of 0.5 m (4 epochs), 2 m (2), 4 m (2) and 20 m (2):
// misleading (NEES = err² > 11.34) 4 of 10, hazardous (> 10 m under a 3D sd below
// 3.33 m) 2 of 10, median error / sd = 2 / √3 (between the 5th and 6th ratio).
TEST(Experiments, IntegrityColumnsAndErrorVsSigmaFigureOfAHandMadeTrack) {
  DatasetTruth truth;
  truth.segments = {{"whole", {}}};
  std::vector<eval::EstimatePoint> est;
  const double err_m[] = {0.5, 2.0, 0.5, 4.0, 20.0, 0.5, 2.0, 4.0, 0.5, 20.0};
  for (int k = 0; k < 10; ++k) {
    const TimeNs t = (1'400'000'000LL + k) * kNsPerS;
    truth.truth.push_back({t, 22.3, 114.2, 10.0});
    est.push_back({t, 22.3, 114.2, 10.0 + err_m[k], Eigen::Vector3d::Ones()});
  }
  const Scored s = score(truth, est);
  ASSERT_EQ(s.metrics.size(), 1u);
  std::vector<Cell> row;
  integrityCells(&s.metrics[0], &row);
  ASSERT_EQ(row.size(), integrityColumns().size());
  EXPECT_EQ(integrityColumns(" coast")[0], "misleading coast [%]");
  EXPECT_NEAR(row[0].number, 40.0, 1e-9);
  EXPECT_NEAR(row[1].number, 20.0, 1e-9);
  EXPECT_NEAR(row[2].number, 2.0 / std::sqrt(3.0), 1e-6);
  std::vector<Cell> none;
  integrityCells(nullptr, &none);  // a failed run: empty cells
  EXPECT_FALSE(std::isfinite(none[0].number));

  const plot::Figure f = plot::errorVsSigmaFigure("hand-made", s.errors);
  EXPECT_TRUE(f.log_x && f.log_y);
  ASSERT_EQ(f.series.size(), 3u);
  EXPECT_EQ(f.series[0].style, "points");
  ASSERT_EQ(f.series[0].x.size(), 10u);
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_NEAR(f.series[0].x[i], std::sqrt(3.0), 1e-9);
    EXPECT_NEAR(f.series[0].y[i], err_m[i], 1e-3);
  }
  // error = sd and error = 3 sd over a range around the one sigma.
  EXPECT_EQ(f.series[1].title, "error = sd");
  EXPECT_EQ(f.series[2].title, "error = 3 sd");
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_DOUBLE_EQ(f.series[1].y[i], f.series[1].x[i]);
    EXPECT_DOUBLE_EQ(f.series[2].y[i], 3.0 * f.series[2].x[i]);
  }
  EXPECT_LT(f.series[1].x[0], std::sqrt(3.0));
  EXPECT_GT(f.series[1].x[1], std::sqrt(3.0));
  // Without a claimed sigma there is nothing to draw (the PNG says "no data").
  for (auto& p : est) p.sd_enu_m.setConstant(NAN);
  EXPECT_TRUE(plot::errorVsSigmaFigure("none", score(truth, est).errors).series.empty());
  if (plot::gnuplotAvailable()) {
    const std::string png = test::tempPath("experiments", "integrity.png");
    ASSERT_TRUE(plot::renderPng(f, png).ok());
    EXPECT_TRUE(plot::readPngSize(png).ok());
  }
}

TEST(Experiments, BadOptionsAreErrors) {
  ExperimentOptions o;
  o.grid = gridByName("small").value();
  o.out_dir = test::tempPath("experiments", "none");
  EXPECT_FALSE(runExperiments(o).ok());  // no dataset
  EXPECT_FALSE(gridByName("huge").ok());
  o.datasets = {datasetFromPaths(test::sourceDir() + "/tests/data/drive-0708", "")};
  o.out_dir = "";
  EXPECT_FALSE(runExperiments(o).ok());  // no output folder
  o.out_dir = test::tempPath("experiments", "bad_config");
  o.config_path = test::tempPath("experiments", "missing_config.json");
  EXPECT_FALSE(runExperiments(o).ok());  // the ablation configs cannot be built
  std::error_code ec;
  fs::remove_all(o.out_dir, ec);
  const DatasetSpec d = datasetFromPaths("/x/drive-0708/", "/x/drive-0708/gnss_coast.pos");
  EXPECT_EQ(d.id, "drive-0708-gnss_coast");
}

}  // namespace
}  // namespace rtfgo::experiments
