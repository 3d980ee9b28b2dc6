// RotoMill: the one error policy. Expected failures are typed exceptions; the CLI maps each type
// to an exit code. Internal invariants use assert().
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <stdexcept>
#include <string>

namespace rotomill {

// Exit codes of the rotomill program.
enum class ExitCode : int { ok = 0, internal = 1, usage = 2, bad_input = 3, infeasible = 4 };

// Base of every RotoMill error; what() is a complete one-line message.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  [[nodiscard]] virtual ExitCode exit_code() const { return ExitCode::internal; }
};

// The input (a mesh, a saliency file, an option value) cannot be used. Message names the file.
class InputError : public Error {
 public:
  using Error::Error;
  [[nodiscard]] ExitCode exit_code() const override { return ExitCode::bad_input; }
};

// Reading or writing a file failed at the operating-system level.
class IoError : public Error {
 public:
  using Error::Error;
  [[nodiscard]] ExitCode exit_code() const override { return ExitCode::bad_input; }
};

// The input is valid but no plan exists under the given options (e.g. the model cannot fit).
class InfeasibleError : public Error {
 public:
  using Error::Error;
  [[nodiscard]] ExitCode exit_code() const override { return ExitCode::infeasible; }
};

// Bad command-line usage.
class UsageError : public Error {
 public:
  using Error::Error;
  [[nodiscard]] ExitCode exit_code() const override { return ExitCode::usage; }
};

}  // namespace rotomill
