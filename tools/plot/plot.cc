#include "tools/plot/plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

extern char** environ;

namespace rtfgo::plot {
namespace {

namespace fs = std::filesystem;

// A gnuplot single-quoted string: no escapes are processed inside, a quote is doubled.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "''";
    else if (c == '\n' || c == '\r') out += ' ';
    else out += c;
  }
  return out + "'";
}

// gnuplot "with ..." clause of a style name; empty for an unknown style.
std::string withClause(const std::string& style) {
  if (style == "lines") return "with lines lw 2";
  if (style == "points") return "with points pt 7 ps 0.6";
  if (style == "linespoints") return "with linespoints lw 2 pt 7 ps 0.7";
  if (style == "steps") return "with steps lw 2";
  return "";
}

bool drawable(double v, bool log_axis) { return std::isfinite(v) && (!log_axis || v > 0.0); }

// Writes every series as one data-file index (blocks separated by two blank
// lines); a non-drawable point is a single blank line (a gap). Returns the
// number of drawable points per series.
std::vector<std::size_t> writeData(const Figure& fig, std::ostream& out) {
  std::vector<std::size_t> counts;
  char buf[64];
  for (const Series& s : fig.series) {
    std::size_t n = 0;
    bool gap = true;  // no blank line at a block start
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (drawable(s.x[k], fig.log_x) && drawable(s.y[k], fig.log_y)) {
        std::snprintf(buf, sizeof(buf), "%.12g %.12g\n", s.x[k], s.y[k]);
        out << buf;
        gap = false;
        ++n;
      } else if (!gap) {
        out << "\n";
        gap = true;
      }
    }
    if (n == 0) out << "NaN NaN\n";  // keeps the index numbering
    out << "\n\n";
    counts.push_back(n);
  }
  return counts;
}

std::string buildScript(const Figure& fig, const std::string& png_path, const std::string& data_path,
                        const std::vector<std::size_t>& counts) {
  std::ostringstream g;
  g << "set terminal pngcairo noenhanced size " << fig.width_px << "," << fig.height_px
    << " font 'sans,11'\n";
  g << "set output " << quoted(png_path) << "\n";
  g << "set title " << quoted(fig.title) << "\n";
  g << "set xlabel " << quoted(fig.x_label) << "\n";
  g << "set ylabel " << quoted(fig.y_label) << "\n";
  g << "set grid\nset key outside right top box opaque\n";
  if (fig.equal_axes) g << "set size ratio -1\n";
  if (fig.log_x) g << "set logscale x\n";
  if (fig.log_y) g << "set logscale y\n";
  if (fig.y_min < fig.y_max) g << "set yrange [" << fig.y_min << ":" << fig.y_max << "]\n";
  const char* band_color = "#d8d8d8";
  int obj = 1;
  for (const Band& b : fig.shaded) {
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "set object %d rect from %.12g, graph 0 to %.12g, graph 1 behind fc rgb '%s' "
                  "fs solid 0.6 noborder\n",
                  obj++, b.x0, b.x1, band_color);
    g << buf;
  }
  std::size_t total = 0;
  for (std::size_t n : counts) total += n;
  std::vector<std::string> items;
  if (total == 0) {
    g << "set label 1 'no data' at graph 0.5, graph 0.5 center\n";
    g << "set xrange [0:1]\nset yrange [0:1]\nunset logscale\n";
    items.push_back("NaN notitle");
  } else {
    for (std::size_t i = 0; i < fig.series.size(); ++i) {
      if (counts[i] == 0) continue;
      const Series& s = fig.series[i];
      items.push_back(quoted(data_path) + " index " + std::to_string(i) + " using 1:2 " +
                      withClause(s.style) + " lc " + std::to_string(i + 1) + " " +
                      (s.title.empty() ? "notitle" : "title " + quoted(s.title)));
    }
  }
  if (!fig.shaded.empty() && !fig.shaded_title.empty()) {
    items.push_back(std::string("keyentry with boxes fs solid 0.6 fc rgb '") + band_color +
                    "' title " + quoted(fig.shaded_title));
  }
  g << "plot ";
  for (std::size_t i = 0; i < items.size(); ++i) g << (i ? ", \\\n     " : "") << items[i];
  g << "\nunset output\n";
  return g.str();
}

// Runs `gnuplot script` with stderr into err_path; returns its exit status (-1: could not run).
int runGnuplot(const std::string& script_path, const std::string& err_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  std::string prog = "gnuplot";
  std::vector<char*> argv{prog.data(), const_cast<char*>(script_path.c_str()), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string firstErrorLine(const std::string& err_path) {
  std::ifstream in(err_path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t^") == std::string::npos) continue;
    last = line;
    if (line.find("rror") != std::string::npos || line.find("annot") != std::string::npos) return line;
  }
  return last;
}

Status validate(const Figure& fig) {
  if (fig.width_px < 16 || fig.height_px < 16 || fig.width_px > 10000 || fig.height_px > 10000) {
    return Status(StatusCode::kInvalidArgument, "figure size must be 16..10000 px");
  }
  for (const Series& s : fig.series) {
    if (s.x.size() != s.y.size()) {
      return Status(StatusCode::kInvalidArgument, "series '" + s.title + "': x and y differ in length");
    }
    if (withClause(s.style).empty()) {
      return Status(StatusCode::kInvalidArgument, "series '" + s.title + "': unknown style '" + s.style + "'");
    }
  }
  for (const Band& b : fig.shaded) {
    if (!std::isfinite(b.x0) || !std::isfinite(b.x1)) {
      return Status(StatusCode::kInvalidArgument, "shaded band with a non-finite bound");
    }
  }
  return Status::Ok();
}

}  // namespace

bool gnuplotAvailable() {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::stringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) dir = ".";
    const std::string exe = dir + "/gnuplot";
    if (::access(exe.c_str(), X_OK) == 0) return true;
  }
  return false;
}

Status renderPng(const Figure& fig, const std::string& png_path) {
  Status valid = validate(fig);
  if (!valid.ok()) return valid;
  if (png_path.empty()) return Status(StatusCode::kInvalidArgument, "empty PNG path");
  std::error_code ec;
  const fs::path out = fs::absolute(png_path, ec);
  if (ec) return Status(StatusCode::kIoError, "bad PNG path '" + png_path + "'");
  const fs::path parent = out.parent_path();
  if (!fs::is_directory(parent, ec)) {
    return Status(StatusCode::kIoError, "cannot write '" + png_path + "': no folder " + parent.string());
  }
  if (!gnuplotAvailable()) return Status(StatusCode::kFailedPrecondition, "gnuplot is not on PATH");

  std::string tmpl = (fs::temp_directory_path(ec) / "rtfgo-plot-XXXXXX").string();
  if (ec || ::mkdtemp(tmpl.data()) == nullptr) {
    return Status(StatusCode::kIoError, "cannot create a temporary folder for gnuplot");
  }
  const fs::path tmp = tmpl;
  const std::string data_path = (tmp / "data.dat").string();
  const std::string script_path = (tmp / "figure.gp").string();
  const std::string err_path = (tmp / "stderr.txt").string();
  Status result = Status::Ok();
  {
    std::ofstream data(data_path);
    const std::vector<std::size_t> counts = writeData(fig, data);
    std::ofstream script(script_path);
    script << buildScript(fig, out.string(), data_path, counts);
    if (!data.good() || !script.good()) result = Status(StatusCode::kIoError, "cannot write gnuplot input in " + tmp.string());
  }
  if (result.ok()) {
    fs::remove(out, ec);  // so a stale file never passes for a fresh one
    const int rc = runGnuplot(script_path, err_path);
    if (rc != 0) {
      result = Status(StatusCode::kInternal, "gnuplot failed (exit " + std::to_string(rc) + "): " +
                                                 firstErrorLine(err_path));
    } else if (!fs::is_regular_file(out, ec) || fs::file_size(out, ec) == 0) {
      result = Status(StatusCode::kIoError, "gnuplot wrote no file '" + png_path + "': " + firstErrorLine(err_path));
    }
  }
  fs::remove_all(tmp, ec);
  return result;
}

}  // namespace rtfgo::plot
