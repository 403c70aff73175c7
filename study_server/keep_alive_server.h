// A cpp-httplib Server whose idle keep-alive connections sleep in one poll() until the next
// request, the keep-alive timeout or Stop(), instead of the library's loop (Debian's 0.11.4
// wakes every idle connection's thread every ~10 ms: 500 idle participants cost a whole core
// on a 2-core machine). Requests are still parsed, routed and answered by httplib
// (Server::process_request); only the wait between requests and the socket I/O are ours.
// Stop() is final: it wakes every waiting connection through an eventfd and stops listening.
#pragma once

#include <httplib.h>

namespace percal::study_server {

class KeepAliveServer : public httplib::Server {
 public:
  KeepAliveServer();
  ~KeepAliveServer() override;
  KeepAliveServer(const KeepAliveServer&) = delete;
  KeepAliveServer& operator=(const KeepAliveServer&) = delete;

  // Wakes the connections waiting for a request (they close) and stops the server.
  void Stop();

 private:
  bool process_and_close_socket(socket_t sock) override;
  // True when a request can be read; false on timeout, a closed peer or Stop().
  bool WaitForRequest(socket_t sock) const;

  int stop_fd_ = -1;  // eventfd, readable once Stop() has run
};

}  // namespace percal::study_server
