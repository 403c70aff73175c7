// Random lowercase hex tokens (HIT ids, admin tokens): 4 bits of randomness per character.
#pragma once

#include <functional>
#include <string>

namespace percal::common {

// `chars` hex digits, each from the low 4 bits of one call of `random`.
std::string HexToken(int chars, const std::function<unsigned()>& random);
// The same from std::random_device (the OS's secure source).
std::string RandomHexToken(int chars);
// True if `s` is exactly `chars` lowercase hex digits.
bool IsHexToken(const std::string& s, size_t chars);

}  // namespace percal::common
