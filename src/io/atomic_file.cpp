// RotoMill stage "io": atomic file replacement and protection of input files.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/errors.h"
#include "rotomill/io.h"

#include <unistd.h>  // getpid: a per-process temporary name, so concurrent runs never collide

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

namespace rotomill {
namespace {

namespace fs = std::filesystem;

struct ProtectedInput {
  fs::path given;      // as registered (absolute), for equivalent() which also sees hard links
  fs::path canonical;  // weakly canonical, which also covers files that do not exist yet
};

std::mutex& protected_mutex() {
  static std::mutex mutex;
  return mutex;
}
std::vector<ProtectedInput>& protected_inputs() {
  static std::vector<ProtectedInput> inputs;
  return inputs;
}

fs::path canonical_or_absolute(const fs::path& path) {
  std::error_code ec;
  fs::path result = fs::weakly_canonical(path, ec);
  if (ec) result = fs::absolute(path, ec).lexically_normal();
  return result;
}

bool is_protected(const fs::path& path) {
  const fs::path canonical = canonical_or_absolute(path);
  std::lock_guard lock(protected_mutex());
  for (const ProtectedInput& input : protected_inputs()) {
    if (canonical == input.canonical) return true;
    std::error_code ec;
    if (fs::exists(path, ec) && fs::exists(input.given, ec) && fs::equivalent(path, input.given, ec) && !ec)
      return true;
  }
  return false;
}

[[noreturn]] void cannot_write(const fs::path& path, const std::string& why) {
  throw IoError(path.string() + ": cannot write: " + why);
}

// Removes the temporary file when the write does not complete, whatever the reason.
class TempFileGuard {
 public:
  explicit TempFileGuard(fs::path path) : path_(std::move(path)) {}
  TempFileGuard(const TempFileGuard&) = delete;
  TempFileGuard& operator=(const TempFileGuard&) = delete;
  ~TempFileGuard() {
    if (!path_.empty()) {
      std::error_code ec;
      fs::remove(path_, ec);
    }
  }
  void release() { path_.clear(); }

 private:
  fs::path path_;
};

}  // namespace

namespace {

// Lock-free atomics: read and written from a signal handler as well.
std::atomic<int> batches_open{0};
std::atomic<bool> interrupt_deferred{false};
std::atomic<void (*)()> deferred_stop{nullptr};
static_assert(std::atomic<int>::is_always_lock_free && std::atomic<bool>::is_always_lock_free);

}  // namespace

OutputBatch::OutputBatch() { batches_open.fetch_add(1); }

OutputBatch::~OutputBatch() {
  if (batches_open.fetch_sub(1) == 1 && interrupt_deferred.load())
    if (void (*stop)() = deferred_stop.load()) stop();
}

bool writing_outputs() noexcept { return batches_open.load() > 0; }
void defer_interrupt() noexcept { interrupt_deferred.store(true); }
void on_deferred_interrupt(void (*stop)()) { deferred_stop.store(stop); }

void protect_input_file(const fs::path& path) {
  std::error_code ec;
  ProtectedInput input{fs::absolute(path, ec), canonical_or_absolute(path)};
  if (ec) input.given = path;
  std::lock_guard lock(protected_mutex());
  protected_inputs().push_back(std::move(input));
}

void write_file_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  if (path.empty()) throw IoError("cannot write: empty output path");
  if (is_protected(path)) throw IoError(path.string() + ": refusing to overwrite input file");
  std::error_code ec;
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec)) cannot_write(path, "directory '" + dir.string() + "' does not exist");
  if (fs::is_directory(path, ec)) cannot_write(path, "it is a directory");

  // Same directory as the target so that the final rename stays on one file system (atomic).
  static std::atomic<unsigned long> counter{0};
  const fs::path temp =
      path.string() + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  TempFileGuard guard(temp);
  {
    std::ofstream os(temp, std::ios::binary | std::ios::trunc);
    if (!os.is_open()) cannot_write(path, "cannot create '" + temp.string() + "': " + std::strerror(errno));
    try {
      write(os);
    } catch (const std::exception& e) {
      cannot_write(path, e.what());
    } catch (...) {
      cannot_write(path, "unknown error while writing");
    }
    os.flush();
    if (!os) cannot_write(path, "write error (disk full?)");
    os.close();
    if (os.fail()) cannot_write(path, "error closing '" + temp.string() + "'");
  }
  fs::rename(temp, path, ec);
  if (ec) cannot_write(path, "cannot rename '" + temp.string() + "': " + ec.message());
  guard.release();
}

void write_directory_atomically(const fs::path& path, const std::function<void(const fs::path&)>& fill) {
  const fs::path temp = path.parent_path() / (path.filename().string() + ".tmp-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(temp, ec);
  fs::create_directories(temp, ec);
  if (ec) throw IoError(temp.string() + ": cannot create directory: " + ec.message());
  try {
    fill(temp);
  } catch (...) {
    fs::remove_all(temp, ec);
    throw;
  }
  fs::remove_all(path, ec);
  fs::rename(temp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove_all(temp, ec);
    throw IoError(path.string() + ": cannot move the new files into place: " + why);
  }
}

}  // namespace rotomill
