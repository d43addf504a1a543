// Network sandbox of the test programs (the DDS tests through
// tests/support/netns.h, rtfgo-load): a private network namespace, so that no
// DDS packet of theirs can leave the host. Kept out of the shipped libraries:
// a client or server never changes its process's namespace.
#pragma once

namespace rtfgo::tools {

// Moves the calling process into a fresh network namespace holding only `lo`,
// brought up. Call it before any thread exists. False if not permitted (no
// CAP_SYS_ADMIN / user namespaces) or `lo` cannot be raised; the process is
// then unchanged or isolated without a usable loopback, as the caller reports.
bool enterPrivateNetworkNamespace();

}  // namespace rtfgo::tools
