#include "study_server/keep_alive_server.h"

#include <netdb.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace percal::study_server {

namespace {

int TimeoutMs(time_t sec, time_t usec) { return static_cast<int>(sec * 1000 + usec / 1000); }

int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

thread_local bool t_close_after_reply = false;

// One connection's socket for httplib's request parser and response writer: reads are
// buffered (one recv for a whole small request), and a call sleeps in poll() only when the
// socket is not ready, up to the server's read or write timeout.
class BufferedSocketStream final : public httplib::Stream {
 public:
  BufferedSocketStream(socket_t sock, int read_timeout_ms, int write_timeout_ms)
      : sock_(sock), read_timeout_ms_(read_timeout_ms), write_timeout_ms_(write_timeout_ms) {}

  bool is_readable() const override { return begin_ < end_ || (ReadTimeoutMs() > 0 && Poll(POLLIN, ReadTimeoutMs())); }
  bool is_writable() const override { return Poll(POLLOUT, write_timeout_ms_); }

  ssize_t read(char* ptr, size_t size) override {
    if (begin_ == end_) {
      const int timeout_ms = ReadTimeoutMs();
      if (timeout_ms <= 0) return -1;  // the request's deadline has passed
      const ssize_t n = Io([&] { return ::recv(sock_, buffer_, sizeof buffer_, MSG_DONTWAIT); }, POLLIN, timeout_ms);
      if (n <= 0) return n;
      begin_ = 0, end_ = static_cast<size_t>(n);
    }
    const size_t n = std::min(size, end_ - begin_);
    std::memcpy(ptr, buffer_ + begin_, n);
    begin_ += n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, size_t size) override {
    return Io([&] { return ::send(sock_, ptr, size, MSG_DONTWAIT | MSG_NOSIGNAL); }, POLLOUT, write_timeout_ms_);
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override { Address(::getpeername, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { Address(::getsockname, ip, port); }
  socket_t socket() const override { return sock_; }

  // The next request must have arrived completely within `ms` from now (0: no deadline).
  void SetRequestDeadline(int ms) { deadline_ms_ = ms > 0 ? NowMs() + ms : 0; }

  // Waits for the next request: true when bytes are there, false on timeout, when `stop_fd`
  // becomes readable, or when `pressure_fd` does and `give_way()` says another connection
  // needs this thread.
  template <class GiveWay>
  bool WaitForRequest(int timeout_ms, int stop_fd, int pressure_fd, GiveWay give_way) const {
    if (begin_ < end_) return true;
    const int64_t until = NowMs() + timeout_ms;
    for (;;) {
      pollfd fds[3] = {{sock_, POLLIN, 0}, {stop_fd, POLLIN, 0}, {pressure_fd, POLLIN, 0}};
      const int left = static_cast<int>(std::max<int64_t>(0, until - NowMs()));
      const int r = ::poll(fds, 3, left);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0 || fds[1].revents != 0) return false;
      if (fds[0].revents != 0) return true;  // a closed peer reads as EOF: the parser ends
      if (give_way()) return false;
      if (left == 0) return false;
      uint64_t count;  // no connection waits any more: clear the stale signal instead of spinning on it
      [[maybe_unused]] const ssize_t n = ::read(pressure_fd, &count, sizeof count);
    }
  }

 private:
  bool Poll(short events, int timeout_ms) const {
    pollfd fd{sock_, events, 0};
    int r;
    do r = ::poll(&fd, 1, timeout_ms);
    while (r < 0 && errno == EINTR);
    return r > 0;
  }

  // Runs a non-blocking recv/send; when the socket is not ready, waits for it once.
  template <class Op>
  ssize_t Io(Op op, short events, int timeout_ms) const {
    for (bool waited = false;;) {
      const ssize_t n = op();
      if (n >= 0) return n;
      if (errno == EINTR) continue;
      if ((errno != EAGAIN && errno != EWOULDBLOCK) || waited || !Poll(events, timeout_ms)) return -1;
      waited = true;
    }
  }

  template <class Fn>
  void Address(Fn get_name, std::string& ip, int& port) const {
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    char host[NI_MAXHOST] = "", serv[NI_MAXSERV] = "";
    if (get_name(sock_, reinterpret_cast<sockaddr*>(&addr), &len) != 0 ||
        ::getnameinfo(reinterpret_cast<sockaddr*>(&addr), len, host, sizeof host, serv, sizeof serv, NI_NUMERICHOST | NI_NUMERICSERV) != 0)
      return;
    ip = host, port = std::atoi(serv);
  }

  int ReadTimeoutMs() const {
    if (deadline_ms_ == 0) return read_timeout_ms_;
    return static_cast<int>(std::min<int64_t>(read_timeout_ms_, deadline_ms_ - NowMs()));
  }

  socket_t sock_;
  int read_timeout_ms_, write_timeout_ms_;
  int64_t deadline_ms_ = 0;
  char buffer_[CPPHTTPLIB_RECV_BUFSIZ];
  size_t begin_ = 0, end_ = 0;
};

// Closes after a reply that may have left request bytes unread: shutting down our side first
// and reading what the peer still sends (bounded) lets the reply reach it instead of being
// destroyed by the reset a close with unread data sends.
void LingeringClose(socket_t sock) {
  ::shutdown(sock, SHUT_WR);
  char sink[4096];
  const int64_t until = NowMs() + 200;
  for (size_t total = 0; total < (64u << 10);) {
    pollfd p{sock, POLLIN, 0};
    const int left = static_cast<int>(until - NowMs());
    if (left <= 0 || ::poll(&p, 1, left) <= 0) break;
    const ssize_t n = ::recv(sock, sink, sizeof sink, MSG_DONTWAIT);
    if (n <= 0) break;
    total += static_cast<size_t>(n);
  }
  ::close(sock);
}

void SendAndClose(socket_t sock, const std::string& reply) {
  [[maybe_unused]] const ssize_t n = ::send(sock, reply.data(), reply.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
}

std::string PeerAddress(socket_t sock) {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  char host[NI_MAXHOST] = "";
  if (::getpeername(sock, reinterpret_cast<sockaddr*>(&addr), &len) != 0 ||
      ::getnameinfo(reinterpret_cast<sockaddr*>(&addr), len, host, sizeof host, nullptr, 0, NI_NUMERICHOST) != 0)
    return "";
  return host;
}

}  // namespace

// httplib's thread pool, counting the connections that wait for a thread: while any does
// (all threads busy), pressure_fd is readable and idle keep-alive connections give way.
class KeepAliveServer::CountingPool final : public httplib::TaskQueue {
 public:
  CountingPool(size_t threads, KeepAliveServer& server) : pool_(threads), threads_(static_cast<int>(threads)), server_(server) {}
  void enqueue(std::function<void()> fn) override {
    const int waiting = ++server_.waiting_;
    if (busy_.load() + waiting > threads_) {
      const uint64_t one = 1;
      [[maybe_unused]] const ssize_t n = ::write(server_.pressure_fd_, &one, sizeof one);
    }
    pool_.enqueue([this, fn = std::move(fn)] {
      ++busy_;
      if (--server_.waiting_ == 0) {
        uint64_t count;
        [[maybe_unused]] const ssize_t n = ::read(server_.pressure_fd_, &count, sizeof count);  // non-blocking: clears it
      }
      fn();
      --busy_;
    });
  }
  void shutdown() override { pool_.shutdown(); }

 private:
  httplib::ThreadPool pool_;
  int threads_;
  std::atomic<int> busy_{0};
  KeepAliveServer& server_;
};

KeepAliveServer::KeepAliveServer()
    : stop_fd_(::eventfd(0, EFD_CLOEXEC)), pressure_fd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {
  if (stop_fd_ < 0 || pressure_fd_ < 0) throw std::runtime_error(std::string("eventfd: ") + std::strerror(errno));
  set_thread_count(CPPHTTPLIB_THREAD_POOL_COUNT);
}

KeepAliveServer::~KeepAliveServer() {
  ::close(stop_fd_);
  ::close(pressure_fd_);
}

void KeepAliveServer::set_thread_count(size_t threads) {
  new_task_queue = [this, threads] { return new CountingPool(threads, *this); };
}

void KeepAliveServer::CloseAfterReply(httplib::Response& res) {
  t_close_after_reply = true;
  res.set_header("Connection", "close");
}

bool KeepAliveServer::Admit(const std::string& address) {
  if (limits_.max_per_address <= 0) return true;
  if (std::find(limits_.exempt_addresses.begin(), limits_.exempt_addresses.end(), address) != limits_.exempt_addresses.end()) return true;
  std::lock_guard lock(mu_);
  int& open = open_per_address_[address];
  if (open >= limits_.max_per_address) {
    if (open == 0) open_per_address_.erase(address);
    return false;
  }
  ++open;
  return true;
}

void KeepAliveServer::Release(const std::string& address) {
  if (limits_.max_per_address <= 0) return;
  std::lock_guard lock(mu_);
  const auto it = open_per_address_.find(address);
  if (it != open_per_address_.end() && --it->second <= 0) open_per_address_.erase(it);
}

void KeepAliveServer::Stop() {
  const uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(stop_fd_, &one, sizeof one);  // fails only if already full, i.e. readable
  if (is_running()) stop();
}

bool KeepAliveServer::process_and_close_socket(socket_t sock) {
  const std::string address = limits_.max_per_address > 0 ? PeerAddress(sock) : "";
  if (!Admit(address)) {
    static const std::string kBody = R"({"error": "too many connections from this address; retry later"})";
    SendAndClose(sock, "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nRetry-After: 1\r\nContent-Length: " +
                           std::to_string(kBody.size()) + "\r\nConnection: close\r\n\r\n" + kBody);
    return false;
  }
  BufferedSocketStream strm(sock, TimeoutMs(read_timeout_sec_, read_timeout_usec_), TimeoutMs(write_timeout_sec_, write_timeout_usec_));
  const int keep_alive_ms = static_cast<int>(keep_alive_timeout_sec_ * 1000);
  const auto give_way = [this] { return waiting_.load() > 0; };
  bool ok = false, linger = false;
  for (size_t left = keep_alive_max_count_; left > 0 && strm.WaitForRequest(keep_alive_ms, stop_fd_, pressure_fd_, give_way); --left) {
    bool connection_closed = false;
    strm.SetRequestDeadline(limits_.request_timeout_ms);
    t_close_after_reply = false;
    ok = process_request(strm, left == 1, connection_closed, nullptr);  // the last one answers "Connection: close"
    strm.SetRequestDeadline(0);
    if (t_close_after_reply) {
      linger = true;
      break;
    }
    if (!ok || connection_closed) break;
  }
  t_close_after_reply = false;
  Release(address);
  if (linger) {
    LingeringClose(sock);
  } else {
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
  }
  return ok;
}

}  // namespace percal::study_server
