#include "server/http_request_checks.h"

#include <cctype>
#include <cmath>
#include <cstdlib>

namespace rtfgo::server::http_checks {
namespace {

bool digits(const std::string& s, std::size_t* i) {
  const std::size_t start = *i;
  while (*i < s.size() && std::isdigit(static_cast<unsigned char>(s[*i])) != 0) ++*i;
  return *i > start;
}

// digits [. digits] [(e|E) [+|-] digits], the whole text.
bool plainDecimal(const std::string& s) {
  std::size_t i = 0;
  if (!digits(s, &i)) return false;
  if (i < s.size() && s[i] == '.') {
    ++i;
    if (!digits(s, &i)) return false;
  }
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    if (!digits(s, &i)) return false;
  }
  return i == s.size();
}

std::string lowerTrimmed(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b])) != 0) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1])) != 0) --e;
  std::string out = s.substr(b, e - b);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

bool parseQueryTime(const std::string& text, const char* key, TimeNs* out, ServiceError* err) {
  if (!plainDecimal(text)) {
    *err = makeError(ErrorKind::kBadRequest, "must be GPS seconds as a plain decimal number (e.g. 1400000000.25)", key);
    return false;
  }
  const double t_s = std::strtod(text.c_str(), nullptr);
  if (!std::isfinite(t_s) || t_s > 9.2e9) {
    *err = makeError(ErrorKind::kInvalidValue, "out of range", key);
    return false;
  }
  *out = secondsToNs(t_s);
  return true;
}

bool isJsonContentType(const std::string& content_type) {
  const std::string type = lowerTrimmed(content_type.substr(0, content_type.find(';')));
  if (type.empty() && lowerTrimmed(content_type).empty()) return true;
  if (type == "application/json") return true;
  const std::string kApp = "application/", kSuffix = "+json";
  return type.size() > kApp.size() + kSuffix.size() && type.compare(0, kApp.size(), kApp) == 0 &&
         type.compare(type.size() - kSuffix.size(), kSuffix.size(), kSuffix) == 0;
}

const std::vector<RouteMethods>& routeTable() {
  static const std::vector<RouteMethods> kRoutes = {
      {"/healthz", {"GET"}, "GET"},
      {"/readyz", {"GET"}, "GET"},
      {"/metrics", {"GET"}, "GET"},
      {"/openapi.json", {"GET"}, "GET"},
      {"/docs", {"GET"}, "GET"},
      {"/docs/redoc.standalone.js", {"GET"}, "GET"},
      {"/v1/sessions", {"GET", "POST"}, "GET, POST"},
      {R"(/v1/sessions/([^/]+))", {"GET", "DELETE"}, "GET, DELETE"},
      {R"(/v1/sessions/([^/]+)/imu)", {"POST"}, "POST"},
      {R"(/v1/sessions/([^/]+)/gnss)", {"POST"}, "POST"},
      {R"(/v1/sessions/([^/]+)/measurements)", {"POST"}, "POST"},
      {R"(/v1/sessions/([^/]+)/estimate)", {"GET"}, "GET"},
      {R"(/v1/sessions/([^/]+)/trajectory)", {"GET"}, "GET"},
  };
  return kRoutes;
}

const std::vector<std::string>& routableMethods() {
  static const std::vector<std::string> kMethods = {"GET", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"};
  return kMethods;
}

}  // namespace rtfgo::server::http_checks
