// summary.md of an experiment run: per dataset, each analysis' notes, tables
// and figures (links relative to the results folder).
#include <cstdio>
#include <sstream>

#include "tools/experiments/experiments.h"

namespace rtfgo::experiments {

std::string summaryMarkdown(const ExperimentOptions& o, const ExperimentReport& r) {
  std::ostringstream md;
  md << "# rtfgo experiments (" << o.grid.name << " grid)\n\n";
  if (!o.command_line.empty()) md << "Command: `" << o.command_line << "`\n\n";
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%zu distinct estimator runs, %.1f s wall in total (%d job%s).\n\n", r.runs,
                r.wall_time_s, o.jobs, o.jobs == 1 ? "" : "s");
  md << buf;
  md << "Config: `" << (o.config_path.empty() ? "built-in defaults" : o.config_path)
     << "`. Metrics: the BASELINES.md method on the 1 Hz truth grid; availability and A(theta) over all truth "
        "epochs of the segment (`initializing` counts as no solution).\n\n";
  for (const std::string& e : r.figure_errors) md << "- figure error: " << e << "\n";
  for (const DatasetReport& d : r.datasets) {
    md << "## " << d.spec.label << " (`" << d.spec.id << "`)\n\n";
    md << "Dataset `" << d.spec.dir << "`, GNSS `" << d.spec.gnss_path << "`.\n\n";
    if (!d.error.empty()) {
      md << "Not run: " << d.error << "\n\n";
      continue;
    }
    for (const Section& s : d.sections) {
      md << "### " << s.heading << "\n\n";
      for (const Table& t : s.tables) {
        if (t.id == "availability_curves" || t.id == "tau_states") {
          md << "Table `" << d.spec.id << "/" << t.id << ".csv` (" << t.rows.size() << " rows).\n\n";
          continue;
        }
        md << toMarkdown(t) << "\n";
      }
      for (const std::string& f : s.figures) md << "![" << f << "](" << d.spec.id << "/" << f << ")\n";
      if (!s.figures.empty()) md << "\n";
      for (const std::string& n : s.notes) md << n << "\n\n";
    }
  }
  return md.str();
}

}  // namespace rtfgo::experiments
