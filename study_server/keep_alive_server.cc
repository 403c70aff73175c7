#include "study_server/keep_alive_server.h"

#include <netdb.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace percal::study_server {

namespace {

int TimeoutMs(time_t sec, time_t usec) { return static_cast<int>(sec * 1000 + usec / 1000); }

// One connection's socket for httplib's request parser and response writer: reads are
// buffered (one recv for a whole small request), and a call sleeps in poll() only when the
// socket is not ready, up to the server's read or write timeout.
class BufferedSocketStream final : public httplib::Stream {
 public:
  BufferedSocketStream(socket_t sock, int read_timeout_ms, int write_timeout_ms)
      : sock_(sock), read_timeout_ms_(read_timeout_ms), write_timeout_ms_(write_timeout_ms) {}

  bool is_readable() const override { return begin_ < end_ || Poll(POLLIN, read_timeout_ms_); }
  bool is_writable() const override { return Poll(POLLOUT, write_timeout_ms_); }

  ssize_t read(char* ptr, size_t size) override {
    if (begin_ == end_) {
      const ssize_t n = Io([&] { return ::recv(sock_, buffer_, sizeof buffer_, MSG_DONTWAIT); }, POLLIN, read_timeout_ms_);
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

  // Waits for the next request: true when bytes are there, false on timeout or when
  // `stop_fd` becomes readable.
  bool WaitForRequest(int timeout_ms, int stop_fd) const {
    if (begin_ < end_) return true;
    pollfd fds[2] = {{sock_, POLLIN, 0}, {stop_fd, POLLIN, 0}};
    int r;
    do r = ::poll(fds, 2, timeout_ms);
    while (r < 0 && errno == EINTR);
    return r > 0 && fds[1].revents == 0 && fds[0].revents != 0;  // a closed peer reads as EOF: the parser ends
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

  socket_t sock_;
  int read_timeout_ms_, write_timeout_ms_;
  char buffer_[CPPHTTPLIB_RECV_BUFSIZ];
  size_t begin_ = 0, end_ = 0;
};

}  // namespace

KeepAliveServer::KeepAliveServer() : stop_fd_(::eventfd(0, EFD_CLOEXEC)) {
  if (stop_fd_ < 0) throw std::runtime_error(std::string("eventfd: ") + std::strerror(errno));
}

KeepAliveServer::~KeepAliveServer() { ::close(stop_fd_); }

void KeepAliveServer::Stop() {
  const uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(stop_fd_, &one, sizeof one);  // fails only if already full, i.e. readable
  if (is_running()) stop();
}

bool KeepAliveServer::process_and_close_socket(socket_t sock) {
  BufferedSocketStream strm(sock, TimeoutMs(read_timeout_sec_, read_timeout_usec_), TimeoutMs(write_timeout_sec_, write_timeout_usec_));
  const int keep_alive_ms = static_cast<int>(keep_alive_timeout_sec_ * 1000);
  bool ok = false;
  for (size_t left = keep_alive_max_count_; left > 0 && strm.WaitForRequest(keep_alive_ms, stop_fd_); --left) {
    bool connection_closed = false;
    ok = process_request(strm, left == 1, connection_closed, nullptr);  // the last one answers "Connection: close"
    if (!ok || connection_closed) break;
  }
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  return ok;
}

}  // namespace percal::study_server
