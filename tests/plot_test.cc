// rtfgo::plot: renders figures through gnuplot and checks the PNG files
// (signature and IHDR size), and that bad input comes back as an error Status.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "tests/support/test_files.h"
#include "tools/plot/plot.h"
#include "tools/plot/png_header.h"

namespace rtfgo::plot {
namespace {

Figure sampleFigure() {
  Figure f;
  f.title = "plot_test: sine and cosine";
  f.x_label = "time [s]";
  f.y_label = "value [m]";
  Series a{"sin", {}, {}, "lines"}, b{"cos_'quoted'", {}, {}, "points"};
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.1 * k;
    a.x.push_back(t);
    a.y.push_back(k == 50 ? std::numeric_limits<double>::quiet_NaN() : std::sin(t));  // a gap
    b.x.push_back(t);
    b.y.push_back(std::cos(t));
  }
  f.series = {a, b};
  f.shaded = {{2.0, 3.0}, {6.0, 7.5}};
  f.shaded_title = "GNSS outage";
  f.width_px = 640;
  f.height_px = 480;
  return f;
}

TEST(Plot, RendersPngOfTheRequestedSize) {
  if (!gnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH";
  const std::string png = test::tempPath("plot", "sine.png");
  Status s = renderPng(sampleFigure(), png);
  ASSERT_TRUE(s.ok()) << s.toString();
  Result<PngSize> size = readPngSize(png);
  ASSERT_TRUE(size.ok()) << size.status().toString();
  EXPECT_EQ(size->width_px, 640u);
  EXPECT_EQ(size->height_px, 480u);
}

TEST(Plot, EveryStyleLogAxesEqualAxesAndAnEmptyFigureRender) {
  if (!gnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH";
  for (const char* style : {"lines", "points", "linespoints", "steps"}) {
    Figure f = sampleFigure();
    f.series[0].style = style;
    f.log_y = true;   // non-positive values become gaps
    f.equal_axes = std::string(style) == "points";
    if (std::string(style) == "steps") {  // a fixed y range (gnuplot accepts the script)
      f.log_y = false;
      f.y_min = -2.0;
      f.y_max = 2.0;
    }
    const std::string png = test::tempPath("plot", std::string("style_") + style + ".png");
    Status s = renderPng(f, png);
    ASSERT_TRUE(s.ok()) << style << ": " << s.toString();
    EXPECT_TRUE(readPngSize(png).ok()) << style;
  }
  Figure empty;
  empty.title = "nothing to draw";
  empty.series.push_back({"all NaN", {1.0, 2.0}, {NAN, NAN}, "lines"});
  const std::string png = test::tempPath("plot", "empty.png");
  Status s = renderPng(empty, png);
  ASSERT_TRUE(s.ok()) << s.toString();
  Result<PngSize> size = readPngSize(png);
  ASSERT_TRUE(size.ok());
  EXPECT_EQ(size->width_px, 1000u);  // the default size
  EXPECT_EQ(size->height_px, 700u);
}

TEST(Plot, BadInputIsAnErrorStatus) {
  if (!gnuplotAvailable()) GTEST_SKIP() << "gnuplot not on PATH";
  Status no_dir = renderPng(sampleFigure(), "/nonexistent-rtfgo-dir/x/figure.png");
  EXPECT_FALSE(no_dir.ok());
  EXPECT_EQ(no_dir.code(), StatusCode::kIoError);
  EXPECT_FALSE(renderPng(sampleFigure(), "").ok());

  Figure f = sampleFigure();
  f.series[0].style = "bars";
  EXPECT_EQ(renderPng(f, test::tempPath("plot", "bad_style.png")).code(), StatusCode::kInvalidArgument);
  f = sampleFigure();
  f.series[1].y.pop_back();
  EXPECT_EQ(renderPng(f, test::tempPath("plot", "bad_len.png")).code(), StatusCode::kInvalidArgument);
  f = sampleFigure();
  f.width_px = 0;
  EXPECT_EQ(renderPng(f, test::tempPath("plot", "bad_size.png")).code(), StatusCode::kInvalidArgument);
}

TEST(Plot, PngCheckerRejectsANonPng) {
  const std::string path = test::writeTemp("plot", "not_a_png.png", "GIF89a this is not a png file at all");
  EXPECT_FALSE(readPngSize(path).ok());
  EXPECT_FALSE(readPngSize(test::tempPath("plot", "missing.png")).ok());
}

}  // namespace
}  // namespace rtfgo::plot
