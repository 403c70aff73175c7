#include "study_server/response_clock.h"

#include <algorithm>
#include <cmath>

namespace percal::study_server {

namespace {
constexpr size_t kPurgeAbove = 20000;  // HITs remembered before old ones are dropped
constexpr int kMaxPositions = 100001;   // the answer route's position bound
}  // namespace

ResponseClock::Hit& ResponseClock::Touch(const std::string& hit_id, int64_t now) {
  if (hits_.size() > kPurgeAbove && !hits_.count(hit_id)) {
    for (auto it = hits_.begin(); it != hits_.end();) it = now - it->second.touched > forget_after_ms_ ? hits_.erase(it) : std::next(it);
    if (hits_.size() > 5 * kPurgeAbove) hits_.clear();  // bounded memory whatever the clients do
  }
  auto& h = hits_[hit_id];
  h.touched = now;
  return h;
}

void ResponseClock::HitDelivered(const std::string& hit_id, int64_t now) {
  std::lock_guard lock(mu_);
  Touch(hit_id, now).delivered = now;  // a reload shows the pair anew: time from the latest delivery
}

void ResponseClock::ImageServed(const std::string& hit_id, int position, bool left, int64_t now) {
  if (position < 0 || position >= kMaxPositions) return;
  std::lock_guard lock(mu_);
  auto& h = Touch(hit_id, now);
  auto& served = left ? h.left : h.right;
  if (served.size() <= static_cast<size_t>(position)) served.resize(static_cast<size_t>(position) + 1, 0);
  if (served[static_cast<size_t>(position)] == 0) served[static_cast<size_t>(position)] = now;
}

void ResponseClock::Answered(const std::string& hit_id, int position, int64_t arrived) {
  std::lock_guard lock(mu_);
  auto& h = Touch(hit_id, arrived);
  h.last_answer_position = position, h.last_answer_at = arrived;
}

double ResponseClock::Elapsed(const std::string& hit_id, int position, int64_t arrived) {
  std::lock_guard lock(mu_);
  const auto it = hits_.find(hit_id);
  if (it == hits_.end()) return std::nan("");
  const auto& h = it->second;
  int64_t since = h.delivered;
  const auto p = static_cast<size_t>(position);
  if (p < h.left.size() && p < h.right.size() && h.left[p] && h.right[p]) since = std::max({since, h.left[p], h.right[p]});
  if (h.last_answer_position == position - 1 && h.last_answer_at) since = std::max(since, h.last_answer_at);
  if (since == 0) return std::nan("");
  return static_cast<double>(std::max<int64_t>(0, arrived - since));
}

}  // namespace percal::study_server
