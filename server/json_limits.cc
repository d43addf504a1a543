#include "server/json_limits.h"

#include <string>
#include <vector>

namespace rtfgo::server::json_codec {

std::optional<ServiceError> checkJsonLimits(std::string_view text, std::size_t max_depth,
                                            std::size_t max_object_keys) {
  // One entry per open container: its member count (objects) or npos (arrays).
  constexpr std::size_t kArray = static_cast<std::size_t>(-1);
  std::vector<std::size_t> open;
  open.reserve(max_depth + 1);
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
      continue;
    }
    switch (c) {
      case '"': in_string = true; break;
      case '{':
      case '[':
        if (open.size() >= max_depth) {
          return makeError(ErrorKind::kBadRequest,
                           "JSON nested deeper than the limit of " + std::to_string(max_depth) + " levels", "");
        }
        open.push_back(c == '{' ? 0 : kArray);
        break;
      case '}':
      case ']':
        if (!open.empty()) open.pop_back();  // unbalanced text: the parser reports it
        break;
      case ':':  // one per member of the innermost object
        if (!open.empty() && open.back() != kArray && ++open.back() > max_object_keys) {
          return makeError(ErrorKind::kBadRequest,
                           "JSON object with more than the limit of " + std::to_string(max_object_keys) + " keys",
                           "");
        }
        break;
      default: break;
    }
  }
  return std::nullopt;
}

}  // namespace rtfgo::server::json_codec
