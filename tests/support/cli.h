// Running programs from tests the way a user does: the rotomill CLI or any shell command, with
// its exit code and stderr captured; reading a file back whole.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <string>

namespace rotomill::test {

struct CommandRun {
  int exit_code = -1;      // the program's exit status, -1 when it did not exit normally
  bool signalled = false;  // killed by a signal (or the shell reported one: status 128 and above)
  std::string err;         // everything it wrote to stderr
};

// Runs `command` through the shell, stderr into `err_file` (then read back), stdout into `out`.
[[nodiscard]] CommandRun run_command(const std::string& command, const std::filesystem::path& err_file,
                                     const std::filesystem::path& out = "/dev/null");

// Runs the rotomill CLI with `args`, stderr kept in dir/stderr.txt, stdout into `out`.
[[nodiscard]] CommandRun run_cli(const std::string& args, const std::filesystem::path& dir,
                                 const std::filesystem::path& out = "/dev/null");

// The whole file as bytes (empty when it cannot be read).
[[nodiscard]] std::string read_text(const std::filesystem::path& file);

}  // namespace rotomill::test
