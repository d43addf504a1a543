#include "server/api_docs.h"

namespace rtfgo::server::api_docs {

std::string_view docsPage() {
  // Redoc.init(spec URL, options, element) is the standalone bundle's entry point
  // (Redoc docs, "Deployment: HTML element"); the URLs are relative to /docs.
  static constexpr std::string_view kPage = R"(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>rtfgo-server HTTP API</title>
<link rel="icon" href="data:,">
</head>
<body>
<div id="redoc-container"></div>
<script src="docs/redoc.standalone.js"></script>
<script>
Redoc.init("openapi.json", {disableSearch: false, hideDownloadButton: false}, document.getElementById("redoc-container"));
</script>
</body>
</html>
)";
  return kPage;
}

}  // namespace rtfgo::server::api_docs
