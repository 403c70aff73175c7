// Text from clients (User-Agent, stored strings) made safe to store and to serialize as JSON:
// nlohmann::json throws on invalid UTF-8 when dumping, so every string that reaches a reply
// or a row must be valid UTF-8.
#pragma once

#include <cstddef>
#include <string>

namespace percal::study_server {

// `text` with every invalid UTF-8 sequence (bad lead or continuation bytes, overlong forms,
// surrogates, code points above U+10FFFF, a truncated tail) replaced by U+FFFD, cut to at
// most `max_bytes` bytes on a character boundary.
std::string SafeUtf8(const std::string& text, size_t max_bytes = std::string::npos);

// True when `text` is valid UTF-8.
bool IsValidUtf8(const std::string& text);

}  // namespace percal::study_server
