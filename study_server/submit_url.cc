#include "study_server/submit_url.h"

#include <algorithm>
#include <cctype>

namespace percal::study_server {

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool IsLoopback(const std::string& host) { return host == "127.0.0.1" || host == "localhost" || host == "[::1]"; }

}  // namespace

std::optional<UrlOrigin> ParseOrigin(const std::string& url) {
  for (unsigned char c : url)
    if (c <= 0x20 || c >= 0x7F || c == '"' || c == '\'' || c == '<' || c == '>' || c == '\\' || c == '`') return std::nullopt;
  const size_t colon = url.find("://");
  if (colon == std::string::npos) return std::nullopt;
  UrlOrigin o;
  o.scheme = Lower(url.substr(0, colon));
  if (o.scheme != "https" && o.scheme != "http") return std::nullopt;
  const size_t auth_begin = colon + 3;
  const size_t auth_end = std::min(url.size(), url.find_first_of("/?#", auth_begin));
  const std::string authority = url.substr(auth_begin, auth_end - auth_begin);
  if (authority.empty() || authority.find('@') != std::string::npos) return std::nullopt;  // userinfo: refused
  std::string host = authority, port;
  if (authority.front() == '[') {  // IPv6 literal
    const size_t close = authority.find(']');
    if (close == std::string::npos) return std::nullopt;
    host = authority.substr(0, close + 1);
    if (close + 1 < authority.size()) {
      if (authority[close + 1] != ':') return std::nullopt;
      port = authority.substr(close + 2);
    }
  } else if (const size_t c = authority.find(':'); c != std::string::npos) {
    host = authority.substr(0, c), port = authority.substr(c + 1);
  }
  if (host.empty() || host.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-[]:") != std::string::npos)
    return std::nullopt;
  o.host = Lower(host);
  if (port.empty()) {
    o.port = o.scheme == "https" ? 443 : 80;
  } else {
    if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
    o.port = std::stoi(port);
    if (o.port < 1 || o.port > 65535) return std::nullopt;
  }
  return o;
}

std::string CheckSubmitOrigin(const std::string& origin) {
  const auto o = ParseOrigin(origin);
  if (!o) return "'" + origin + "' is not an http(s) origin (scheme://host[:port])";
  const size_t rest = origin.find_first_of("/?#", origin.find("://") + 3);
  if (rest != std::string::npos && origin.substr(rest) != "/") return "'" + origin + "' must be an origin without a path";
  if (o->scheme != "https" && !IsLoopback(o->host)) return "'" + origin + "' must use https (http only for a loopback host)";
  return "";
}

bool AllowedSubmitUrl(const std::string& url, const std::vector<std::string>& allowed_origins) {
  const auto o = ParseOrigin(url);
  if (!o) return false;
  for (const auto& allowed : allowed_origins)
    if (const auto a = ParseOrigin(allowed); a && *a == *o && (a->scheme == "https" || IsLoopback(a->host))) return true;
  return false;
}

}  // namespace percal::study_server
