// SPDX-License-Identifier: GPL-3.0-or-later
// Running LinuxCNC's rs274 on a program and reading its canonical moves back.
#include "support/rs274.h"

#include "support/cli.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace rotomill::test {
namespace fs = std::filesystem;
namespace {

// Single-quoted for sh, quotes inside escaped.
std::string quoted(const std::string& s) {
  std::string q = "'";
  for (const char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

}  // namespace

fs::path find_rs274() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const fs::path candidate = fs::path(dir) / "rs274";
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

std::vector<CanonMove> parse_canon_moves(const std::string& output) {
  std::vector<CanonMove> moves;
  std::istringstream in(output);
  std::string line;
  while (std::getline(in, line)) {
    const bool rapid = line.find("STRAIGHT_TRAVERSE(") != std::string::npos;
    if (!rapid && line.find("STRAIGHT_FEED(") == std::string::npos) continue;
    CanonMove m;
    m.rapid = rapid;
    m.call = std::atoi(line.c_str());
    std::string args = line.substr(line.find('(') + 1);
    args = args.substr(0, args.find(')'));
    std::vector<double> v;
    std::stringstream items(args);
    std::string item;
    while (std::getline(items, item, ',')) v.push_back(std::strtod(item.c_str(), nullptr));
    if (v.size() < 6) continue;
    m.xyz = Vec3(v[0], v[1], v[2]);
    m.a = v[3];
    m.b = v[4];
    m.c = v[5];
    moves.push_back(m);
  }
  return moves;
}

Rs274Run run_rs274(const fs::path& program, const std::vector<int>& tools) {
  static std::atomic<int> counter{0};
  const fs::path dir = fs::temp_directory_path() /
                       ("rotomill_rs274_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    // LinuxCNC tool table: T<n> P<pocket> Z<length> D<diameter> ;comment
    std::ofstream table(dir / "tools.tbl");
    for (const int t : tools) table << 'T' << t << " P" << t << " Z0 D0 ;rotomill test tool\n";
  }
  Rs274Run run;
  const fs::path rs274 = find_rs274();
  if (rs274.empty()) {
    run.errors = "rs274 not found on PATH";
    return run;
  }
  // LinuxCNC keeps the tool table it loads in $HOME/.tool.mmap: two interpreters run at once (the
  // regression's models in parallel) would read each other's. Each run gets a home of its own.
  const std::string command = "cd " + quoted(dir.string()) + " && HOME=" + quoted(dir.string()) + " timeout 120 " +
                              quoted(rs274.string()) +
                              " -t tools.tbl -g " + quoted(fs::absolute(program).string()) +
                              " < /dev/null > out.txt 2> err.txt";
  const int status = std::system(command.c_str());
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.output = read_text(dir / "out.txt");
  std::istringstream err(read_text(dir / "err.txt"));
  std::string line;
  while (std::getline(err, line)) {
    if (line == "executing") continue;
    run.errors += line + "\n";
  }
  run.moves = parse_canon_moves(run.output);
  const auto mm = run.output.rfind("USE_LENGTH_UNITS(CANON_UNITS_MM)");
  const auto inch = run.output.rfind("USE_LENGTH_UNITS(CANON_UNITS_INCHES)");
  run.inch = inch != std::string::npos && (mm == std::string::npos || inch > mm);
  fs::remove_all(dir);
  return run;
}

}  // namespace rotomill::test
