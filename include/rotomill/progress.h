// RotoMill: progress reporting on stderr (stage names, a bar for long stages). Thread-safe.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace rotomill {

class Progress {
 public:
  // quiet = true prints nothing at all.
  explicit Progress(bool quiet = false);

  // Starts a named stage (ends the previous one, printing its time).
  void stage(const std::string& name);
  // Ends the current stage; returns its duration in seconds.
  double finish_stage();
  // Starts a bar of `total` work units inside the current stage.
  void start_bar(long total);
  // Adds `units` done units (any thread). Redraws at most every 2%.
  void advance(long units = 1);
  // One informational line (warnings, results).
  void message(const std::string& line);
  [[nodiscard]] bool quiet() const { return quiet_; }

 private:
  void draw(long done);
  bool quiet_;
  bool tty_;
  std::mutex mutex_;
  std::string stage_;
  std::chrono::steady_clock::time_point stage_start_;
  bool in_stage_ = false;
  std::atomic<long> done_{0};
  long total_ = 0;
  int last_percent_ = -1;
};

}  // namespace rotomill
