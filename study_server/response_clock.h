// The server's own response times. A pair can be on the participant's screen only once
// (a) the session reply listing it was sent, (b) both its images were served and (c) the
// previous answer of the HIT arrived (the page shows the next pair when the participant
// answers). The server's response time of an answer is the time from the latest of those
// moments to the answer's arrival; it does not trust the client's clock, so a script that
// reports long times while answering in a burst is still seen as fast.
// In memory only: after a restart, or for a HIT not seen since, times are unknown (NaN) and
// the store falls back to the client's figure. Answers that a page had queued while offline
// arrive close together and get short server times (a limit of any server-side timing).
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace percal::study_server {

class ResponseClock {
 public:
  // Entries untouched for `forget_after_ms` (the HIT timeout) may be dropped.
  explicit ResponseClock(int64_t forget_after_ms) : forget_after_ms_(forget_after_ms) {}

  void HitDelivered(const std::string& hit_id, int64_t now);
  void ImageServed(const std::string& hit_id, int position, bool left, int64_t now);
  // The answer at `position` was stored; it arrived at `arrived`.
  void Answered(const std::string& hit_id, int position, int64_t arrived);
  // Milliseconds from when the pair at `position` could first be seen to `arrived`; NaN when unknown.
  double Elapsed(const std::string& hit_id, int position, int64_t arrived);

 private:
  struct Hit {
    int64_t delivered = 0, last_answer_at = 0, touched = 0;
    int last_answer_position = -1;
    std::vector<int64_t> left, right;  // first serve time per position, 0 if not served
  };
  Hit& Touch(const std::string& hit_id, int64_t now);

  int64_t forget_after_ms_;
  std::mutex mu_;
  std::unordered_map<std::string, Hit> hits_;
};

}  // namespace percal::study_server
