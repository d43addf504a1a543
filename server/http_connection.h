// An httplib::Server whose connections run in our own keep-alive loop
// (httplib 0.11.4 lets a subclass replace process_and_close_socket and call
// its process_request), for what httplib alone cannot do (issue 15, findings
// 2 and 3):
//  * a deadline on each request's line + headers (http_header_timeout_s; a new
//    connection's from its accept): a client trickling one header byte per
//    second never hits the per-read timeout and held an HTTP thread for good,
//    so 70 of them starved a 64-thread pool, /healthz included;
//  * a byte budget on a request's body as httplib reads it: httplib checks
//    max_payload_bytes against Content-Length only and reads a chunked body
//    whole (200 MB buffered, parsed, then answered 400);
//  * closing the connection after an answer that left its body unread (the
//    rest of the body would be parsed as the next request), after the answer
//    is sent and what the client still sends is drained for a bounded time, so
//    it sees the answer instead of a reset.
// Handlers reach their connection through static functions: httplib gives
// them only the Request, and one connection is served by one pool thread from
// its accept to its close (the state is thread_local).
#pragma once

#include <cstddef>

// clang-format off
#include <httplib.h>
// clang-format on

namespace rtfgo::server {

struct ConnectionLimits {
  double header_timeout_s = 5.0;  // request line + headers, from the first byte (or the accept)
  double read_timeout_s = 5.0;    // each read
  double write_timeout_s = 5.0;   // each write
  double keep_alive_s = 10.0;     // idle between requests
};

class GuardedHttpServer : public httplib::Server {
 public:
  explicit GuardedHttpServer(const ConnectionLimits& limits) : limits_(limits) {}

  // --- for handlers, on the thread serving the request (no-ops elsewhere) ---
  // The request's headers are in: its header deadline no longer applies.
  static void headersDone();
  // The rest of this request (its body, chunk framing included) may take at
  // most `bytes` on the wire; a read past it fails and bodyOverLimit() holds.
  static void limitBody(std::size_t bytes);
  static bool bodyOverLimit();
  // The connection closes after this answer.
  static void closeAfterResponse();

 private:
  bool process_and_close_socket(socket_t sock) override;
  // Waits until `sock` is readable for at most `timeout_s`, watching for stop().
  bool waitReadable(socket_t sock, double timeout_s) const;

  ConnectionLimits limits_;
};

}  // namespace rtfgo::server
