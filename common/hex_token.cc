#include "common/hex_token.h"

#include <random>

namespace percal::common {

namespace {
const char kHexDigits[] = "0123456789abcdef";
}

std::string HexToken(int chars, const std::function<unsigned()>& random) {
  std::string token;
  for (int i = 0; i < chars; ++i) token += kHexDigits[random() & 15u];
  return token;
}

std::string RandomHexToken(int chars) {
  std::random_device device;
  return HexToken(chars, [&] { return static_cast<unsigned>(device()); });
}

bool IsHexToken(const std::string& s, size_t chars) {
  return s.size() == chars && s.find_first_not_of(kHexDigits) == std::string::npos;
}

}  // namespace percal::common
