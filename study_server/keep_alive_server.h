// A cpp-httplib Server whose idle keep-alive connections sleep in one poll() until the next
// request, the keep-alive timeout or Stop(), instead of the library's loop (Debian's 0.11.4
// wakes every idle connection's thread every ~10 ms: 500 idle participants cost a whole core
// on a 2-core machine). Requests are still parsed, routed and answered by httplib
// (Server::process_request); only the wait between requests and the socket I/O are ours.
// Stop() is final: it wakes every waiting connection through an eventfd and stops listening.
//
// LIMITS (each connection holds one worker thread while it is open)
//   - per address: at most `max_per_address` open connections from one peer address (0: no
//     limit; `exempt_addresses`, i.e. trusted proxies, are not limited); a connection over the
//     limit gets a 503 and is closed;
//   - per request: from its first byte, a request (line, headers and body) must have arrived
//     within `request_timeout_ms` (0: no deadline), so one byte every few seconds cannot hold
//     a thread;
//   - idle keep-alive: a connection waits at most the keep-alive timeout for its next request,
//     serves at most keep_alive_max_count requests, and closes at once while a new connection
//     is waiting for a worker thread (the browser reconnects when it has something to send).
//   - CloseAfterReply(), from a handler: the connection closes after this reply (an early
//     reply that did not read the request body must not leave it to be parsed as a request).
#pragma once

#include <httplib.h>

#include <atomic>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace percal::study_server {

struct ConnectionLimits {
  int max_per_address = 0;
  int request_timeout_ms = 0;
  std::vector<std::string> exempt_addresses;
};

class KeepAliveServer : public httplib::Server {
 public:
  KeepAliveServer();
  ~KeepAliveServer() override;
  KeepAliveServer(const KeepAliveServer&) = delete;
  KeepAliveServer& operator=(const KeepAliveServer&) = delete;

  // Wakes the connections waiting for a request (they close) and stops the server.
  void Stop();
  // Worker threads (one per open connection); call before listening.
  void set_thread_count(size_t threads);
  void set_connection_limits(ConnectionLimits limits) { limits_ = std::move(limits); }
  // From a handler: close this connection once `res` is written (and say so in its headers).
  static void CloseAfterReply(httplib::Response& res);
  // Connections accepted but not yet given a worker thread (tests, diagnostics).
  int waiting_connections() const { return waiting_.load(); }

 private:
  class CountingPool;
  bool process_and_close_socket(socket_t sock) override;
  // Counts a connection from `address`; false when that address is over its limit.
  bool Admit(const std::string& address);
  void Release(const std::string& address);

  int stop_fd_ = -1;      // eventfd, readable once Stop() has run
  int pressure_fd_ = -1;  // eventfd, readable while connections wait for a worker thread
  std::atomic<int> waiting_{0};
  ConnectionLimits limits_;
  std::mutex mu_;
  std::map<std::string, int> open_per_address_;
};

}  // namespace percal::study_server
