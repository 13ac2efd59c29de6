// Safety stop logic: neutral at boot, on STOP, and when motion commands stop arriving.
#pragma once
#include <stdint.h>

namespace kiwi {

// Only motion commands (SET, SET_REPORT) feed it: a host stuck polling REPORT must not keep
// the robot driving on stale targets.
class CommandWatchdog {
 public:
  explicit CommandWatchdog(uint32_t timeout_us) : timeout_us_(timeout_us), last_us_(0), armed_(false), stops_(0) {}

  void feed(uint32_t now_us) {
    last_us_ = now_us;
    armed_ = true;
  }
  void stop() { armed_ = false; }

  // True exactly once when the timeout elapses; the caller then forces neutral. The elapsed
  // time is signed: a command dispatched later in a loop pass feeds a fresher micros() than the
  // now_us the pass sampled at its start, and that must not read as a 71-minute silence.
  bool expired(uint32_t now_us) {
    if (!armed_ || static_cast<int32_t>(now_us - last_us_) < static_cast<int32_t>(timeout_us_)) return false;
    armed_ = false;
    ++stops_;
    return true;
  }

  bool holding() const { return !armed_; }
  uint16_t timeout_stops() const { return stops_; }

 private:
  uint32_t timeout_us_;
  uint32_t last_us_;
  bool armed_;
  uint16_t stops_;
};

}  // namespace kiwi
