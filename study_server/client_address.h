// The address a request comes from, for rate limits and per-address limits. Behind a reverse
// proxy every connection comes from the proxy; its X-Forwarded-For header says who the client
// is, and is believed only when the connection comes from one of `trusted_proxies`
// (server.trusted_proxies). The chain is read from the right: the first address that is not
// a trusted proxy is the client (entries further left were written by the client itself and
// can be forged).
#pragma once

#include <string>
#include <vector>

namespace percal::study_server {

// True when `text` is a numeric IPv4 or IPv6 address.
bool IsIpAddress(const std::string& text);

// The client's address: `peer` (the TCP peer), or, when `peer` is a trusted proxy, the
// rightmost untrusted valid address of `forwarded_for` (falling back to `peer`).
std::string ClientAddress(const std::string& peer, const std::string& forwarded_for, const std::vector<std::string>& trusted_proxies);

}  // namespace percal::study_server
