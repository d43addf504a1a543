// libFuzzer target: io::parseEstimatorOptions on arbitrary bytes. Whatever it
// accepts must validate and must round-trip through estimatorOptionsToJson.
#include <cstddef>
#include <cstdint>
#include <string>

#include "rtfgo/io/config_json.h"
#include "tests/fuzz/invariants.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using rtfgo::fuzz::check;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto options = rtfgo::io::parseEstimatorOptions(text);
  if (!options.ok()) return 0;
  check(options->validate().ok(), "accepted options do not validate");
  const std::string json = rtfgo::io::estimatorOptionsToJson(options.value());
  auto again = rtfgo::io::parseEstimatorOptions(json);
  check(again.ok(), "estimatorOptionsToJson output does not parse");
  check(rtfgo::io::estimatorOptionsToJson(again.value()) == json, "options do not round-trip");
  return 0;
}
