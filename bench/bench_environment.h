// What every benchmark prints beside its table: when it ran and how loaded the machine was, so
// that a reader can tell a slow machine, or a busy one, from a slow change.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

namespace percal::bench {

// The 1-minute load average; -1 when the system does not say.
inline double LoadAverage1() {
  double load[1];
  return getloadavg(load, 1) == 1 ? load[0] : -1;
}

// The 1-, 5- and 15-minute load averages as "a b c", or "unknown".
inline std::string LoadAverages() {
  double l[3];
  if (getloadavg(l, 3) != 3) return "unknown";
  char text[64];
  std::snprintf(text, sizeof text, "%.2f %.2f %.2f", l[0], l[1], l[2]);
  return text;
}

// The current time as "YYYY-MM-DD HH:MM:SS UTC".
inline std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&now));
  return text;
}

}  // namespace percal::bench
