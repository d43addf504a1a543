// The API contract served by rtfgo-server: GET /openapi.json (proto/openapi.json,
// compiled in at build time) and GET /docs, a page that renders it with Redoc's
// standalone bundle (npm package "redoc", installed at build time with
// -DRTFGO_API_DOCS=ON and compiled in; served from /docs/redoc.standalone.js, so
// the page loads nothing from another host). Without that option /docs is a 404
// saying how to build it.
#pragma once

#include <string_view>

namespace rtfgo::server::api_docs {

std::string_view openapiJson();

// The /docs HTML page: relative links to docs/redoc.standalone.js and openapi.json.
std::string_view docsPage();

// The Redoc standalone bundle; empty when built without RTFGO_API_DOCS.
std::string_view redocBundle();

}  // namespace rtfgo::server::api_docs
