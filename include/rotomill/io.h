// RotoMill stage "io": reading and writing triangle meshes.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace rotomill {

// Reads OBJ, STL (ASCII or binary), PLY (ASCII or binary little/big endian), OFF or 3MF (the
// build: every build item's meshes through their transforms, in the file's units), chosen by the
// file's contents (the extension only decides between what the bytes leave open, and may be
// missing). Polygons are fan-triangulated; STL triangle soups and any exactly coincident vertices
// are welded. No validation beyond parsing (see mesh.h). When the contents are of another format
// than the extension says, a one-line note goes to `warnings` (when given).
// Throws IoError when the file cannot be opened, InputError (naming the file) when it is empty,
// truncated, unparsable, has out-of-range indices or non-finite coordinates.
[[nodiscard]] Mesh read_mesh(const std::filesystem::path& path, std::vector<std::string>* warnings = nullptr);
// The same on bytes already in memory; `name` is the file they stand for (its extension plays the
// part the path's plays above, and messages name it). Throws InputError.
[[nodiscard]] Mesh parse_mesh(std::string_view bytes, const std::filesystem::path& name,
                              std::vector<std::string>* warnings = nullptr);

// A named per-face integer property written into PLY files (one value per face).
struct FaceIntProperty {
  std::string name;
  std::vector<int> values;
};

// Writes a binary little-endian STL. Atomic: written to a temporary name, then renamed.
// Throws IoError.
void write_stl(const std::filesystem::path& path, const Mesh& mesh);

// Writes a Wavefront OBJ (positions and faces). Atomic. Throws IoError.
void write_obj(const std::filesystem::path& path, const Mesh& mesh);

// Writes a binary little-endian PLY with optional per-face int properties and per-face colours
// (`face_colors` empty or one per face). Atomic. Throws IoError.
void write_ply(const std::filesystem::path& path, const Mesh& mesh,
               const std::vector<FaceIntProperty>& face_properties = {},
               const std::vector<Rgb>& face_colors = {});

// Reads one named per-face int property back from a PLY written by write_ply (for tests and
// tools). Throws InputError when absent.
[[nodiscard]] std::vector<int> read_ply_face_int_property(const std::filesystem::path& path,
                                                          const std::string& name);
// Reads one named per-vertex numeric property back from a PLY (the deviation of verify's
// verify_deviation.ply, say), one value per vertex. InputError naming the file when it is missing.
[[nodiscard]] std::vector<double> read_ply_vertex_property(const std::filesystem::path& path, const std::string& name);

// Writes a file atomically: `write` fills a stream opened on a temporary sibling of `path`,
// which is then renamed onto `path`. Refuses to write onto any path in `protected_inputs`.
// Throws IoError; on failure no file is left at `path` or at the temporary name.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write);

// Writes a directory atomically: `fill` writes into a temporary sibling of `path`, which then
// replaces `path` (an older directory there is removed). Throws IoError; on failure neither a
// partial directory nor the temporary is left.
void write_directory_atomically(const std::filesystem::path& path,
                                const std::function<void(const std::filesystem::path&)>& fill);

// Outputs that belong together (a plan's files, verify's, a report): an OutputBatch lives while
// they are written. A program that stops on an interrupt (the CLI on Ctrl-C or SIGTERM) asks
// writing_outputs() from its signal handler: when a batch is being written it calls
// defer_interrupt() instead, and the last batch to end calls the function given to
// on_deferred_interrupt(), so that the outputs are all in place, old or new, never half.
class OutputBatch {
 public:
  OutputBatch();
  ~OutputBatch();
  OutputBatch(const OutputBatch&) = delete;
  OutputBatch& operator=(const OutputBatch&) = delete;
};
[[nodiscard]] bool writing_outputs() noexcept;  // async-signal-safe
void defer_interrupt() noexcept;                // async-signal-safe
void on_deferred_interrupt(void (*stop)());

// Registers an input file that no writer may overwrite (the CLI registers its inputs).
void protect_input_file(const std::filesystem::path& path);

}  // namespace rotomill
