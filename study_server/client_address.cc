#include "study_server/client_address.h"

#include <arpa/inet.h>

#include <algorithm>

namespace percal::study_server {

namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

bool Trusted(const std::string& address, const std::vector<std::string>& trusted) {
  return std::find(trusted.begin(), trusted.end(), address) != trusted.end();
}

}  // namespace

bool IsIpAddress(const std::string& text) {
  unsigned char buf[16];
  return inet_pton(AF_INET, text.c_str(), buf) == 1 || inet_pton(AF_INET6, text.c_str(), buf) == 1;
}

std::string ClientAddress(const std::string& peer, const std::string& forwarded_for, const std::vector<std::string>& trusted_proxies) {
  if (forwarded_for.empty() || !Trusted(peer, trusted_proxies)) return peer;
  size_t end = forwarded_for.size();
  for (;;) {
    const size_t comma = end == 0 ? std::string::npos : forwarded_for.rfind(',', end - 1);
    const size_t begin = comma == std::string::npos ? 0 : comma + 1;
    const std::string hop = Trim(forwarded_for.substr(begin, end - begin));
    if (!IsIpAddress(hop)) return peer;  // a malformed chain: trust only the proxy itself
    if (!Trusted(hop, trusted_proxies)) return hop;
    if (comma == std::string::npos) return peer;
    end = comma;
  }
}

}  // namespace percal::study_server
