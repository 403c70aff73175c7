// Token buckets keyed by a string (client IP, participant): `rate` tokens per second up to
// `burst`. A rate of 0 disables the limit.
#pragma once

#include <algorithm>
#include <chrono>
#include <mutex>
#include <string>
#include <unordered_map>

namespace percal::study_server {

class RateLimiter {
 public:
  RateLimiter(double rate_per_second, double burst) : rate_(rate_per_second), burst_(burst) {}

  // True when `key` has a token left, without taking it.
  bool Available(const std::string& key) {
    if (rate_ <= 0) return true;
    std::lock_guard lock(mu_);
    const auto it = buckets_.find(key);
    if (it == buckets_.end()) return burst_ >= 1;
    return std::min(burst_, it->second.tokens + (Now() - it->second.last) * rate_) >= 1;
  }

  bool Allow(const std::string& key) {
    if (rate_ <= 0) return true;
    const double now = Now();
    std::lock_guard lock(mu_);
    if (buckets_.size() > 100000) buckets_.clear();  // bounded memory under an id-spraying client
    auto [it, fresh] = buckets_.try_emplace(key, Bucket{burst_, now});
    auto& b = it->second;
    if (!fresh) b.tokens = std::min(burst_, b.tokens + (now - b.last) * rate_), b.last = now;
    if (b.tokens < 1) return false;
    b.tokens -= 1;
    return true;
  }

 private:
  static double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
  struct Bucket {
    double tokens;
    double last;
  };
  double rate_, burst_;
  std::mutex mu_;
  std::unordered_map<std::string, Bucket> buckets_;
};

}  // namespace percal::study_server
