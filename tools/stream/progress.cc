#include "tools/stream/progress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>

namespace rtfgo::stream {
namespace {

double fractionDone(const StreamProgress& p) {
  if (p.done) return 1.0;
  return p.total_s > 0.0 ? std::clamp(p.data_s / p.total_s, 0.0, 1.0) : 0.0;
}

}  // namespace

std::string formatProgressFigures(const StreamProgress& p) {
  char buf[256];
  std::string s;
  std::snprintf(buf, sizeof(buf), "%5.1f%%  t %.1f/%.1f s", 100.0 * fractionDone(p), p.data_s, p.total_s);
  s += buf;
  if (p.wall_s > 0.0) {
    std::snprintf(buf, sizeof(buf), "  x%.1f", p.data_s / p.wall_s);
    s += buf;
  }
  std::snprintf(buf, sizeof(buf), "  imu %zu  gnss %zu", p.imu_sent, p.gnss_sent);
  s += buf;
  if (std::isfinite(p.error_m)) {
    std::snprintf(buf, sizeof(buf), "  err %.2f m", p.error_m);
    s += buf;
  }
  std::snprintf(buf, sizeof(buf), "  ingest %.1f ms", p.ingest_ms);
  s += buf;
  if (p.status) {
    if (std::isfinite(p.behind_s)) {
      std::snprintf(buf, sizeof(buf), "  behind %.2f s", p.behind_s);
      s += buf;
    }
    s += "  ";
    s += toString(*p.status);
  }
  return s;
}

std::string formatProgressBar(double fraction, int width) {
  const int filled = static_cast<int>(std::lround(std::clamp(fraction, 0.0, 1.0) * width));
  return "[" + std::string(static_cast<std::size_t>(filled), '#') +
         std::string(static_cast<std::size_t>(std::max(0, width - filled)), '-') + "]";
}

void ProgressPrinter::operator()(const StreamProgress& p) {
  if (out_ == nullptr || mode_ == ProgressMode::kOff) return;
  if (mode_ == ProgressMode::kBar) {
    const auto now = std::chrono::steady_clock::now();
    if (!p.done && now - last_draw_ < std::chrono::milliseconds(200)) return;
    last_draw_ = now;
    // \r back to column 0, \033[K clears what a longer previous line left.
    std::string line = formatProgressBar(fractionDone(p), 20) + ' ' + formatProgressFigures(p);
    if (columns_ > 1 && line.size() >= static_cast<std::size_t>(columns_)) line.resize(static_cast<std::size_t>(columns_ - 1));
    *out_ << '\r' << line << "\033[K";
    if (p.done) *out_ << '\n';
    *out_ << std::flush;
    return;
  }
  const int decile = static_cast<int>(std::floor(10.0 * fractionDone(p)));
  if (decile == last_decile_) return;
  last_decile_ = decile;
  *out_ << "rtfgo-stream: " << formatProgressFigures(p) << '\n' << std::flush;
}

}  // namespace rtfgo::stream
