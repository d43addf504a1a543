// Request checks of the HTTP adapter that need no httplib types: query times
// as plain decimal GPS seconds, the Content-Type a JSON route accepts, and the
// methods each route takes (the others answer 405 with an Allow header).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rtfgo/time.h"
#include "server/service_types.h"

namespace rtfgo::server::http_checks {

// "1400000000.25" or "1.4e9": digits, an optional fraction, an optional
// exponent - no sign, hex, inf/nan or spaces (strtod alone reads "0x10" as 16
// and "-1" as a time). 400 if it is not such a number, 422 beyond 9.2e9 s.
bool parseQueryTime(const std::string& text, const char* key, TimeNs* out, ServiceError* err);

// A declared media type of JSON (application/json or application/*+json,
// any parameters); an absent Content-Type ("") is taken as JSON.
bool isJsonContentType(const std::string& content_type);

struct RouteMethods {
  std::string pattern;               // httplib route regex
  std::vector<std::string> methods;  // GET, POST, DELETE as served (HEAD follows GET)
  std::string allow;                 // Allow header value: "GET, POST"
};
// Every route of the adapter with the methods it serves.
const std::vector<RouteMethods>& routeTable();
// Methods httplib routes; each not served by a route answers 405 there.
const std::vector<std::string>& routableMethods();

}  // namespace rtfgo::server::http_checks
