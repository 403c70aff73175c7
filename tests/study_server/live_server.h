// LiveServerTest: a StudyServer over a StoreFixture's store and set, bound to 127.0.0.1 on a
// free port, running on its own thread, with a client; the HTTP tests' shared fixture.
#pragma once

#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "store_test_util.h"
#include "study_server/study_server.h"

namespace percal::study_server::testing {

class LiveServerTest : public ::testing::Test {
 protected:
  // Starts the server (a test may stop it with TearDown() and start it again).
  void Start(StudyConfig config, const std::string& admin_token) {
    fixture = std::make_unique<StoreFixture>(config, SyntheticSetOptions{30, 6});
    ServerOptions options;
    options.admin_token = admin_token;
    server = std::make_unique<StudyServer>(*fixture->store, fixture->set, options);
    port = server->Bind("127.0.0.1", 0);
    thread = std::thread([this] { server->Run(); });
    for (int i = 0; i < 500 && !server->IsRunning(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ASSERT_TRUE(server->IsRunning());
    client = std::make_unique<httplib::Client>("127.0.0.1", port);
  }
  void TearDown() override {
    if (server) server->Stop();
    if (thread.joinable()) thread.join();
  }

  std::unique_ptr<StoreFixture> fixture;
  std::unique_ptr<StudyServer> server;
  std::unique_ptr<httplib::Client> client;
  std::thread thread;
  int port = 0;
};

}  // namespace percal::study_server::testing
