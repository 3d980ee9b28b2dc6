// Ctrl-C (SIGINT) and SIGTERM for the rotomill program: before any output is written the program
// stops at once, taking away the output directories it made for this run (still empty then);
// while outputs are being written (rotomill::OutputBatch) it waits until they are all in place,
// then stops. Either way it exits with 128 + the signal's number and leaves no partial output.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <filesystem>
#include <vector>

namespace rotomill::cli {

void install_interrupt_handlers();
// The directories made for this run, outermost first (removed on an interrupt while empty).
void remove_on_interrupt(const std::vector<std::filesystem::path>& made);

}  // namespace rotomill::cli
