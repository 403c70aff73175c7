#include "common/utc_time.h"

#include <cstdio>

namespace percal::common {

namespace {
std::tm Utc(std::time_t seconds) {
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  return tm;
}
}  // namespace

std::string IsoUtcMillis(int64_t ms) {
  const std::tm tm = Utc(static_cast<std::time_t>(ms / 1000));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour,
                tm.tm_min, tm.tm_sec, static_cast<int>(ms % 1000));
  return buf;
}

std::string IsoUtcSeconds(std::time_t seconds) {
  const std::tm tm = Utc(seconds);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string UtcDate(std::time_t seconds) {
  const std::tm tm = Utc(seconds);
  char buf[16];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", &tm);
  return buf;
}

std::string UtcNowIso8601() { return IsoUtcSeconds(std::time(nullptr)); }
std::string UtcToday() { return UtcDate(std::time(nullptr)); }

}  // namespace percal::common
