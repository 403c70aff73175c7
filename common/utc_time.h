// UTC timestamps as percal writes them into records and reports (ISO 8601, "Z" suffix).
#pragma once

#include <cstdint>
#include <ctime>
#include <string>

namespace percal::common {

// "2026-12-16T17:38:40.123Z" for milliseconds since the Unix epoch.
std::string IsoUtcMillis(int64_t ms_since_epoch);
// "2026-12-16T17:38:40Z" for seconds since the Unix epoch.
std::string IsoUtcSeconds(std::time_t seconds);
// "2026-12-16".
std::string UtcDate(std::time_t seconds);

// The same for now.
std::string UtcNowIso8601();  // seconds
std::string UtcToday();

}  // namespace percal::common
