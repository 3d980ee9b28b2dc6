// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/progress.h"

#include <unistd.h>

#include <cstdio>

namespace rotomill {

Progress::Progress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}

void Progress::stage(const std::string& name) {
  if (in_stage_) finish_stage();
  std::lock_guard lock(mutex_);
  stage_ = name;
  stage_start_ = std::chrono::steady_clock::now();
  in_stage_ = true;
  total_ = 0;
  if (!quiet_) std::fprintf(stderr, "[rotomill] %s ...\n", name.c_str());
}

double Progress::finish_stage() {
  std::lock_guard lock(mutex_);
  if (!in_stage_) return 0.0;
  in_stage_ = false;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_start_).count();
  if (!quiet_) {
    if (total_ > 0 && tty_) std::fputc('\n', stderr);
    std::fprintf(stderr, "[rotomill] %s done in %.3f s\n", stage_.c_str(), seconds);
  }
  total_ = 0;
  return seconds;
}

void Progress::start_bar(long total) {
  std::lock_guard lock(mutex_);
  total_ = total;
  done_ = 0;
  last_percent_ = -1;
}

void Progress::advance(long units) {
  const long done = done_.fetch_add(units) + units;
  if (quiet_ || total_ <= 0) return;
  draw(done);
}

void Progress::draw(long done) {
  const int percent = static_cast<int>(100 * std::min(done, total_) / total_);
  std::lock_guard lock(mutex_);
  // Redraw on every 2% on a terminal; on a log (not a tty) only at quarters, to keep logs short.
  const int step = tty_ ? 2 : 25;
  if (percent / step == last_percent_ / step && last_percent_ >= 0) return;
  last_percent_ = percent;
  constexpr int kWidth = 40;
  const int filled = percent * kWidth / 100;
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  if (tty_) std::fprintf(stderr, "\r  [%s] %3d%%", bar.c_str(), percent);
  else std::fprintf(stderr, "  [%s] %3d%%\n", bar.c_str(), percent);
}

void Progress::message(const std::string& line) {
  std::lock_guard lock(mutex_);
  if (!quiet_) std::fprintf(stderr, "[rotomill] %s\n", line.c_str());
}

}  // namespace rotomill
