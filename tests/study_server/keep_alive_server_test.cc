// KeepAliveServer: httplib's routing over our keep-alive wait and socket I/O, checked with
// raw sockets where the byte boundaries matter (split, pipelined and large requests).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <future>
#include <string>
#include <thread>

#include "study_server/keep_alive_server.h"

namespace percal::study_server {
namespace {

using Clock = std::chrono::steady_clock;

class KeepAlive : public ::testing::Test {
 protected:
  void SetUp() override {
    server.Get("/port", [](const httplib::Request& req, httplib::Response& res) {
      res.set_content(std::to_string(req.remote_port), "text/plain");  // which connection asked
    });
    server.Post("/size", [](const httplib::Request& req, httplib::Response& res) {
      res.set_content(std::to_string(req.body.size()) + ":" + req.body.substr(0, 3), "text/plain");
    });
    server.Get("/big", [](const httplib::Request&, httplib::Response& res) {
      std::string body(4 << 20, 'b');  // larger than the socket buffer: the reply is sent in parts
      body.back() = 'e';
      res.set_content(body, "application/octet-stream");
    });
    server.set_keep_alive_max_count(100);
    server.set_keep_alive_timeout(30);  // far longer than any test: only Stop() or the peer ends a connection
    port = server.bind_to_any_port("127.0.0.1");
    ASSERT_GT(port, 0);
    thread = std::thread([this] { server.listen_after_bind(); });
    for (int i = 0; i < 500 && !server.is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ASSERT_TRUE(server.is_running());
  }
  void TearDown() override {
    server.Stop();
    if (thread.joinable()) thread.join();
    for (int fd : sockets) ::close(fd);
  }
  int Connect() {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    sockets.push_back(fd);
    return fd;
  }
  static void Send(int fd, const std::string& bytes) { ASSERT_EQ(::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL), static_cast<ssize_t>(bytes.size())); }
  // Reads until `count` complete responses (by their Content-Length) have arrived or 5 s passed.
  static std::vector<std::string> ReadBodies(int fd, size_t count) {
    std::string data;
    std::vector<std::string> bodies;
    const auto deadline = Clock::now() + std::chrono::seconds(5);
    while (bodies.size() < count && Clock::now() < deadline) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char buf[4096];
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      data.append(buf, static_cast<size_t>(n));
      for (;;) {  // peel off complete responses
        const auto head_end = data.find("\r\n\r\n");
        const auto cl = data.find("Content-Length: ");
        if (head_end == std::string::npos || cl == std::string::npos || cl > head_end) break;
        const size_t length = std::stoul(data.substr(cl + 16));
        if (data.size() < head_end + 4 + length) break;
        bodies.push_back(data.substr(head_end + 4, length));
        data.erase(0, head_end + 4 + length);
      }
    }
    return bodies;
  }

  KeepAliveServer server;
  std::thread thread;
  int port = 0;
  std::vector<int> sockets;
};

TEST_F(KeepAlive, RequestsOnOneConnectionAreServedByIt) {
  httplib::Client client("127.0.0.1", port);
  client.set_keep_alive(true);
  std::string first;
  for (int i = 0; i < 5; ++i) {
    auto r = client.Get("/port");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200);
    if (i == 0) first = r->body;
    EXPECT_EQ(r->body, first) << "request " << i << " came on another connection";
  }
  auto fresh = httplib::Client("127.0.0.1", port).Get("/port");
  ASSERT_TRUE(fresh);
  EXPECT_NE(fresh->body, first);
}

TEST_F(KeepAlive, ARequestSplitAcrossWritesIsParsed) {
  const int fd = Connect();
  const std::string request = "POST /size HTTP/1.1\r\nHost: x\r\nContent-Type: text/plain\r\nContent-Length: 5\r\n\r\nhello";
  for (size_t i = 0; i < request.size(); i += 7) {
    Send(fd, request.substr(i, 7));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const auto bodies = ReadBodies(fd, 1);
  ASSERT_EQ(bodies.size(), 1u);
  EXPECT_EQ(bodies[0], "5:hel");
}

TEST_F(KeepAlive, PipelinedRequestsInOneWriteAreAllAnswered) {
  const int fd = Connect();
  std::string requests;
  for (int i = 0; i < 3; ++i)
    requests += "POST /size HTTP/1.1\r\nHost: x\r\nContent-Type: text/plain\r\nContent-Length: " + std::to_string(i + 1) + "\r\n\r\n" +
                std::string(static_cast<size_t>(i + 1), 'a' + static_cast<char>(i));
  Send(fd, requests);  // the second and third wait in the read buffer, not in the socket
  const auto bodies = ReadBodies(fd, 3);
  ASSERT_EQ(bodies.size(), 3u);
  EXPECT_EQ(bodies[0], "1:a");
  EXPECT_EQ(bodies[1], "2:bb");
  EXPECT_EQ(bodies[2], "3:ccc");
}

TEST_F(KeepAlive, ABodyLargerThanTheReadBufferArrivesWhole) {
  httplib::Client client("127.0.0.1", port);
  const std::string body(200000, 'z');
  auto r = client.Post("/size", body, "text/plain");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->body, "200000:zzz");
}

TEST_F(KeepAlive, AReplyLargerThanTheSocketBufferArrivesWhole) {
  httplib::Client client("127.0.0.1", port);
  client.set_keep_alive(true);
  for (int i = 0; i < 2; ++i) {  // and the connection still serves the next request
    auto r = client.Get("/big");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->body.size(), size_t{4} << 20);
    EXPECT_EQ(r->body.back(), 'e');
  }
}

TEST_F(KeepAlive, StopEndsIdleConnectionsWithoutWaitingForTheirTimeout) {
  const int fd = Connect();
  Send(fd, "GET /port HTTP/1.1\r\nHost: x\r\n\r\n");
  ASSERT_EQ(ReadBodies(fd, 1).size(), 1u);  // the connection now waits for its next request (30 s timeout)
  const auto t0 = Clock::now();
  server.Stop();
  thread.join();  // the pool joins every connection's thread
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(10)) << "Stop() waited for the keep-alive timeout";
  char c;
  EXPECT_EQ(::recv(fd, &c, 1, 0), 0) << "the server closes the idle connection";
}

TEST(KeepAliveTimeout, AnIdleConnectionIsClosedAfterTheKeepAliveTimeout) {
  KeepAliveServer server;
  server.Get("/", [](const httplib::Request&, httplib::Response& res) { res.set_content("ok", "text/plain"); });
  server.set_keep_alive_timeout(1);
  const int port = server.bind_to_any_port("127.0.0.1");
  std::thread thread([&] { server.listen_after_bind(); });
  while (!server.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  httplib::Client client("127.0.0.1", port);
  client.set_keep_alive(true);
  ASSERT_TRUE(client.Get("/"));
  const int fd = client.socket();
  ASSERT_GE(fd, 0);
  pollfd p{fd, POLLIN, 0};
  const auto t0 = Clock::now();
  ASSERT_EQ(::poll(&p, 1, 5000), 1) << "still open 5 s after a 1 s keep-alive timeout";
  const auto waited = Clock::now() - t0;
  char c;
  EXPECT_EQ(::recv(fd, &c, 1, MSG_PEEK), 0);  // closed by the server, not data
  EXPECT_GE(waited, std::chrono::milliseconds(900));
  server.Stop();
  thread.join();
}

}  // namespace
}  // namespace percal::study_server
