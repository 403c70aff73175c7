// Comparing secrets (resume secrets, the admin token) in time that does not depend on where
// they differ, so a client cannot find a secret one character at a time.
#pragma once

#include <string>

namespace percal::study_server {

inline bool ConstantTimeEqual(const std::string& a, const std::string& b) {
  unsigned diff = a.size() != b.size();
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace percal::study_server
