// RotoMill stage "io": mesh writers (binary STL, OBJ, binary PLY), all atomic.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/errors.h"
#include "rotomill/io.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstdint>
#include <limits>
#include <ostream>
#include <set>
#include <string>
#include <type_traits>

namespace rotomill {
namespace {

namespace fs = std::filesystem;

// A face pointing outside the vertex array is a bug in the caller, not bad user input: it
// would make the writers read out of bounds, so it is reported as an internal Error.
void check_faces(const fs::path& path, const Mesh& mesh, const char* writer) {
  const int nv = mesh.num_vertices();
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int idx : mesh.faces[f])
      if (idx < 0 || idx >= nv)
        throw Error(std::string(writer) + ": " + path.string() + ": face " + std::to_string(f) +
                    " refers to vertex " + std::to_string(idx) + " of " + std::to_string(nv));
}

// Little-endian byte emission independent of the host byte order. On little-endian hosts the
// loop folds into one store; the STL writer fills whole 50-byte records this way, since the
// step files are large (150 MB of STL on david).
template <typename T>
char* put_le_at(char* dst, T value) {
  using U = std::conditional_t<
      sizeof(T) == 1, std::uint8_t,
      std::conditional_t<sizeof(T) == 2, std::uint16_t,
                         std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;
  auto bits = std::bit_cast<U>(value);
  for (std::size_t k = 0; k < sizeof(T); ++k) dst[k] = static_cast<char>((bits >> (8 * k)) & 0xff);
  return dst + sizeof(T);
}

template <typename T>
void put_le(std::string& out, T value) {
  char bytes[sizeof(T)];
  put_le_at(bytes, value);
  out.append(bytes, sizeof(T));
}

// Shortest decimal that reads back to exactly the same double.
void put_number(std::string& out, double value) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, ec == std::errc() ? end : buf);
}

void write_buffer(const fs::path& path, const std::string& bytes) {
  write_file_atomically(
      path, [&](std::ostream& os) { os.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

// A PLY header token must be one word, and two properties of one element may not share a name.
void check_property_name(const fs::path& path, const std::string& name, std::set<std::string>& used) {
  bool word = !name.empty() &&
              std::none_of(name.begin(), name.end(), [](unsigned char c) { return c <= ' ' || c >= 0x7f; });
  if (!word) throw Error("write_ply: " + path.string() + ": invalid face property name '" + name + "'");
  if (!used.insert(name).second)
    throw Error("write_ply: " + path.string() + ": duplicate face property '" + name + "'");
}

}  // namespace

void write_stl(const fs::path& path, const Mesh& mesh) {
  check_faces(path, mesh, "write_stl");
  if (mesh.faces.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error("write_stl: " + path.string() + ": too many faces for STL");
  std::string out;
  out.reserve(84 + 50 * mesh.faces.size());
  // Must not start with "solid": readers would take the file for ASCII STL.
  std::string header = "Binary STL written by RotoMill";
  header.resize(80, ' ');
  out += header;
  put_le(out, static_cast<std::uint32_t>(mesh.faces.size()));
  for (const Face& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    const Vec3 cross = (b - a).cross(c - a);
    const double len = cross.norm();
    const Vec3 n = len > 0.0 ? Vec3(cross / len) : Vec3::Zero();  // zero for degenerate faces
    char record[50];
    char* at = record;
    for (const Vec3* p : {&n, &a, &b, &c})
      for (int k = 0; k < 3; ++k) at = put_le_at(at, static_cast<float>((*p)[k]));
    put_le_at(at, std::uint16_t{0});  // attribute byte count
    out.append(record, sizeof record);
  }
  write_buffer(path, out);
}

void write_obj(const fs::path& path, const Mesh& mesh) {
  check_faces(path, mesh, "write_obj");
  std::string out = "# written by RotoMill\n";
  out.reserve(out.size() + 60 * mesh.vertices.size() + 24 * mesh.faces.size());
  for (const Vec3& v : mesh.vertices) {
    out += "v";
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      put_number(out, v[k]);
    }
    out += '\n';
  }
  for (const Face& f : mesh.faces) {
    out += "f";
    for (int idx : f) {
      out += ' ';
      out += std::to_string(idx + 1);
    }
    out += '\n';
  }
  write_buffer(path, out);
}

void write_ply(const fs::path& path, const Mesh& mesh, const std::vector<FaceIntProperty>& face_properties,
               const std::vector<Rgb>& face_colors) {
  check_faces(path, mesh, "write_ply");
  const std::size_t nf = mesh.faces.size();
  std::set<std::string> used{"vertex_indices"};
  if (!face_colors.empty()) used.insert({"red", "green", "blue"});
  for (const FaceIntProperty& prop : face_properties) {
    check_property_name(path, prop.name, used);
    if (prop.values.size() != nf)
      throw Error("write_ply: " + path.string() + ": face property '" + prop.name + "' has " +
                  std::to_string(prop.values.size()) + " values for " + std::to_string(nf) + " faces");
  }
  if (!face_colors.empty() && face_colors.size() != nf)
    throw Error("write_ply: " + path.string() + ": " + std::to_string(face_colors.size()) +
                " face colours for " + std::to_string(nf) + " faces");

  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by RotoMill\n";
  out += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
  out += "property double x\nproperty double y\nproperty double z\n";
  out += "element face " + std::to_string(nf) + "\nproperty list uchar int vertex_indices\n";
  for (const FaceIntProperty& prop : face_properties) out += "property int " + prop.name + "\n";
  if (!face_colors.empty()) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "end_header\n";

  out.reserve(out.size() + 24 * mesh.vertices.size() + (13 + 4 * face_properties.size() + 3) * nf);
  for (const Vec3& v : mesh.vertices)
    for (int k = 0; k < 3; ++k) put_le(out, v[k]);
  for (std::size_t f = 0; f < nf; ++f) {
    put_le(out, std::uint8_t{3});
    for (int idx : mesh.faces[f]) put_le(out, static_cast<std::int32_t>(idx));
    for (const FaceIntProperty& prop : face_properties)
      put_le(out, static_cast<std::int32_t>(prop.values[f]));
    if (!face_colors.empty())
      for (std::uint8_t channel : face_colors[f]) put_le(out, channel);
  }
  write_buffer(path, out);
}

}  // namespace rotomill
