// Bearer-token check of the HTTP adapter. The comparison takes the same time
// whatever the header holds: an early exit at the first differing byte would
// let a client find the token byte by byte from response times.
#pragma once

#include <cstddef>
#include <string_view>

namespace rtfgo::server {

// a == b, reading every byte of `expected` whatever `given` holds (the
// length of the expected secret is not hidden, its content is).
inline bool constantTimeEquals(std::string_view given, std::string_view expected) {
  unsigned char diff = given.size() == expected.size() ? 0 : 1;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const unsigned char g = i < given.size() ? static_cast<unsigned char>(given[i]) : 0;
    diff = static_cast<unsigned char>(diff | (g ^ static_cast<unsigned char>(expected[i])));
  }
  return diff == 0;
}

// The header is exactly "Bearer <token>" (token non-empty).
inline bool bearerTokenMatches(std::string_view authorization, std::string_view token) {
  constexpr std::string_view kScheme = "Bearer ";
  if (token.empty() || authorization.substr(0, kScheme.size()) != kScheme) return false;
  return constantTimeEquals(authorization.substr(kScheme.size()), token);
}

}  // namespace rtfgo::server
