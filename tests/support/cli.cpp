// SPDX-License-Identifier: GPL-3.0-or-later
#include "support/cli.h"

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace rotomill::test {

CommandRun run_command(const std::string& command, const std::filesystem::path& err_file,
                       const std::filesystem::path& out) {
  const std::string full = command + " > '" + out.string() + "' 2> '" + err_file.string() + "'";
  const int status = std::system(full.c_str());
  CommandRun run;
  run.signalled = WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) >= 128);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.err = read_text(err_file);
  return run;
}

CommandRun run_cli(const std::string& args, const std::filesystem::path& dir, const std::filesystem::path& out) {
  return run_command(std::string(ROTOMILL_CLI_PATH) + " " + args, dir / "stderr.txt", out);
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace rotomill::test
