// Structural limits of a request body, checked by one linear scan of the text
// before any JSON parser sees it. nlohmann's parser and dump recurse once per
// nesting level (a body nested 100,000 deep overflows the stack), and its
// ordered_json object inserts search the keys linearly (an object with 200,000
// keys costs ~20 s of CPU): both are refused here in O(body size).
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

#include "server/service_types.h"

namespace rtfgo::server::json_codec {

// Far above any valid body: a batch nests 4 deep, session options 3; the
// largest valid object (session options) has ~100 keys.
constexpr std::size_t kMaxJsonDepth = 64;
constexpr std::size_t kMaxJsonObjectKeys = 1024;

// 400 naming the limit if an array/object nests deeper than max_depth or an
// object has more than max_object_keys members; nullopt otherwise (the text
// may still be invalid JSON: that is the parser's to report).
std::optional<ServiceError> checkJsonLimits(std::string_view text, std::size_t max_depth = kMaxJsonDepth,
                                            std::size_t max_object_keys = kMaxJsonObjectKeys);

}  // namespace rtfgo::server::json_codec
