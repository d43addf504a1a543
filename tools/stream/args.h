// rtfgo-stream's command line: flags -> StreamConfig + what main prints.
#pragma once

#include <string>
#include <vector>

#include "rtfgo/status.h"
#include "tools/stream/stream.h"

namespace rtfgo::stream {

struct CliOptions {
  StreamConfig stream;
  std::string plot_dir;  // --plot DIR, "" = no figures
  bool json = false;     // one JSON object on stdout instead of the tables
  bool quiet = false;    // no progress display
  bool help = false;     // --help: print usageText() and exit 0
};

// The --help text.
const char* usageText();

// Parses argv[1..] (without the program name). A bad flag or value comes back
// as kInvalidArgument naming it.
Result<CliOptions> parseArgs(const std::vector<std::string>& args);

}  // namespace rtfgo::stream
