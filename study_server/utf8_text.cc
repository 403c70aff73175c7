#include "study_server/utf8_text.h"

#include <algorithm>

namespace percal::study_server {

namespace {

// Length of the valid UTF-8 character at s[i], or 0 if the bytes there are not one.
size_t CharLength(const std::string& s, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  size_t n;
  unsigned cp;
  if (c >= 0xC2 && c <= 0xDF) n = 2, cp = c & 0x1Fu;
  else if (c >= 0xE0 && c <= 0xEF) n = 3, cp = c & 0x0Fu;
  else if (c >= 0xF0 && c <= 0xF4) n = 4, cp = c & 0x07u;
  else return 0;  // a continuation byte, an overlong 2-byte lead (C0, C1) or F5-FF
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0u) != 0x80u) return 0;
    cp = (cp << 6) | (byte(i + k) & 0x3Fu);
  }
  if ((n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000) || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

}  // namespace

std::string SafeUtf8(const std::string& text, size_t max_bytes) {
  static const std::string kReplacement = "\xEF\xBF\xBD";  // U+FFFD
  std::string out;
  out.reserve(std::min(text.size(), max_bytes));
  for (size_t i = 0; i < text.size();) {
    const size_t n = CharLength(text, i);
    const size_t add = n ? n : kReplacement.size();
    if (out.size() + add > max_bytes) break;
    if (n) out.append(text, i, n), i += n;
    else out += kReplacement, i += 1;
  }
  return out;
}

bool IsValidUtf8(const std::string& text) {
  for (size_t i = 0; i < text.size();) {
    const size_t n = CharLength(text, i);
    if (!n) return false;
    i += n;
  }
  return true;
}

}  // namespace percal::study_server
