// SPDX-License-Identifier: GPL-3.0-or-later
#include "interrupt.h"

#include "rotomill/io.h"

#include <csignal>
#include <cstring>
#include <string>

#include <unistd.h>

namespace rotomill::cli {
namespace {

// What the handler reads: plain storage filled before the signal may come (no allocation in it).
constexpr int kMaxDirectories = 32;
constexpr std::size_t kMaxPath = 4096;
char directories[kMaxDirectories][kMaxPath];
volatile std::sig_atomic_t directory_count = 0;
volatile std::sig_atomic_t signal_seen = 0;

void say(const char* text) {
  const ssize_t written = ::write(STDERR_FILENO, text, std::strlen(text));
  (void)written;
}

// Called when the last output batch is complete after an interrupt came during it.
void stop_after_outputs() {
  say("rotomill: interrupted; the outputs being written were completed first\n");
  ::_exit(128 + (signal_seen ? signal_seen : SIGINT));
}

extern "C" void on_signal(int sig) {
  signal_seen = sig;
  if (writing_outputs()) {
    defer_interrupt();
    return;
  }
  for (int k = directory_count - 1; k >= 0; --k) ::rmdir(directories[k]);  // innermost first; only empty ones go
  say("rotomill: interrupted; nothing was written\n");
  ::_exit(128 + sig);
}

}  // namespace

void install_interrupt_handlers() {
  on_deferred_interrupt(stop_after_outputs);
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  for (const int sig : {SIGINT, SIGTERM}) sigaction(sig, &action, nullptr);
}

void remove_on_interrupt(const std::vector<std::filesystem::path>& made) {
  directory_count = 0;  // the handler sees no half-copied entry
  int count = 0;
  for (const auto& dir : made) {
    const std::string path = std::filesystem::absolute(dir).string();
    if (count == kMaxDirectories || path.size() >= kMaxPath) break;
    std::memcpy(directories[count], path.c_str(), path.size() + 1);
    ++count;
  }
  directory_count = count;
}

}  // namespace rotomill::cli
