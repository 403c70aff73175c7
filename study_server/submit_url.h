// MTurk's turkSubmitTo: the completion form posts there, so it must be an MTurk host and not
// whatever a crafted link says. The URL is parsed (scheme, userinfo, host, port, rest): it
// must have no userinfo ("https://www.mturk.com:@evil.example" has host evil.example), and its
// scheme, host and port must equal those of one allowed origin
// (recruitment.mturk_submit_origins, e.g. "https://www.mturk.com"). Allowed origins are https;
// plain http is accepted only for loopback hosts (tests run a fake MTurk on 127.0.0.1).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace percal::study_server {

struct UrlOrigin {
  std::string scheme;  // lower case
  std::string host;    // lower case
  int port = 0;        // explicit or the scheme's default
  bool operator==(const UrlOrigin& o) const { return scheme == o.scheme && host == o.host && port == o.port; }
};

// The origin of an absolute http(s) URL without userinfo whose rest (path, query) has no
// quote, angle bracket, backslash, space or control character; nullopt otherwise.
std::optional<UrlOrigin> ParseOrigin(const std::string& url);

// Empty when `origin` is usable as an allowed submit origin, otherwise why not.
std::string CheckSubmitOrigin(const std::string& origin);

bool AllowedSubmitUrl(const std::string& url, const std::vector<std::string>& allowed_origins);

}  // namespace percal::study_server
