// libFuzzer target: the HTTP adapter's JSON codec, on a body as the server
// sees it: the structural limits first (checkJsonLimits), then the session spec
// and the three batch shapes. An accepted batch must round-trip through
// batchJson (the client side of the same contract).
#include <cstddef>
#include <cstdint>
#include <string>

#include "server/json_codec.h"
#include "server/json_limits.h"
#include "tests/fuzz/invariants.h"

namespace codec = rtfgo::server::json_codec;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using rtfgo::fuzz::check;
  const std::string body(reinterpret_cast<const char*>(data), size);
  if (codec::checkJsonLimits(body)) return 0;  // refused before any parser runs
  (void)codec::parseSessionSpec(body);
  for (codec::BatchShape shape : {codec::BatchShape::kImu, codec::BatchShape::kGnss, codec::BatchShape::kMixed}) {
    auto batch = codec::parseBatch(body, shape);
    if (!batch.ok()) continue;
    const std::string json = codec::batchJson(batch.value(), shape);
    auto again = codec::parseBatch(json, shape);
    check(again.ok(), "batchJson output does not parse");
    check(codec::batchJson(again.value(), shape) == json, "batch does not round-trip");
  }
  return 0;
}
