// Tests of the saliency stage: curvature, the multi-scale operator and its diffusion, per-face
// averaging, user saliency files and their combination.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/saliency.h"

#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

namespace rotomill {
namespace {

double mean_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

void expect_unit_range(const std::vector<double>& values) {
  for (double s : values) {
    ASSERT_TRUE(std::isfinite(s));
    ASSERT_GE(s, 0.0);
    ASSERT_LE(s, 1.0);
  }
}

// A unit sphere whose cap x > 0.8 carries a high-frequency radial bump pattern.
Mesh make_bumpy_sphere() {
  Mesh mesh = test::make_sphere(Vec3::Zero(), 1.0, 160, 80);
  const double k = 2.0 * 3.14159265358979 / 0.25;  // bump wavelength 0.25 (about 6 edges)
  for (Vec3& p : mesh.vertices) {
    if (p.x() <= 0.8) continue;
    const double fade = std::min(1.0, (p.x() - 0.8) / 0.05);  // no crease at the cap's rim
    p *= 1.0 + 0.02 * fade * std::sin(k * p.y()) * std::sin(k * p.z());
  }
  return mesh;
}

// A tetrahedron: 4 vertices and 4 faces, the case where per-face and per-vertex counts agree.
Mesh make_tetrahedron() {
  Mesh mesh;
  mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  mesh.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return mesh;
}

std::filesystem::path write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  return path;
}

std::string numbers(const std::vector<double>& values) {
  std::string text;
  for (double v : values) text += std::to_string(v) + "\n";
  return text;
}

template <typename T>
void put(std::string& out, T value, bool big_endian) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (big_endian) std::reverse(bytes, bytes + sizeof(T));
  out.append(reinterpret_cast<const char*>(bytes), sizeof(T));
}

// Binary PLY of `mesh` with a float `saliency` property on its vertices (between x y z and a
// `quality` property, so the reader has to skip fields) and an int `label` after the face lists.
std::string binary_ply(const Mesh& mesh, const std::vector<float>& vertex_saliency,
                       bool big_endian) {
  std::string out = "ply\nformat ";
  out += big_endian ? "binary_big_endian" : "binary_little_endian";
  out += " 1.0\ncomment made by saliency_test\nelement vertex " +
         std::to_string(mesh.num_vertices()) +
         "\nproperty float x\nproperty float y\nproperty float z\nproperty float saliency\n"
         "property uchar quality\nelement face " +
         std::to_string(mesh.num_faces()) +
         "\nproperty list uchar int vertex_indices\nproperty int label\nend_header\n";
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) put(out, static_cast<float>(mesh.vertices[v][c]), big_endian);
    put(out, vertex_saliency[v], big_endian);
    put(out, static_cast<std::uint8_t>(7), big_endian);
  }
  for (const Face& f : mesh.faces) {
    put(out, static_cast<std::uint8_t>(3), big_endian);
    for (int c : f) put(out, static_cast<std::int32_t>(c), big_endian);
    put(out, static_cast<std::int32_t>(1), big_endian);
  }
  return out;
}

// ASCII PLY of `mesh` with a `saliency` property on the element `on` ("vertex" or "face").
std::string ascii_ply(const Mesh& mesh, const std::vector<double>& values, const std::string& on) {
  std::string out = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(mesh.num_vertices()) +
                    "\nproperty double x\nproperty double y\nproperty double z\n";
  if (on == "vertex") out += "property double saliency\n";
  out += "element face " + std::to_string(mesh.num_faces()) +
         "\nproperty list uchar int vertex_indices\n";
  if (on == "face") out += "property float saliency\n";
  out += "end_header\n";
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const Vec3& p = mesh.vertices[v];
    out += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z());
    if (on == "vertex") out += " " + std::to_string(values[v]);
    out += "\n";
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Face& t = mesh.faces[f];
    out += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]);
    if (on == "face") out += " " + std::to_string(values[f]);
    out += "\n";
  }
  return out;
}

// Expects read_user_saliency to throw InputError with the file's name in the message.
void expect_rejected(const std::filesystem::path& path, int num_vertices, int num_faces,
                     const std::string& why) {
  try {
    (void)read_user_saliency(path, num_vertices, num_faces);
    ADD_FAILURE() << "accepted " << why;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.filename().string()), std::string::npos)
        << why << ": " << e.what();
  }
}

// ---- Curvature -------------------------------------------------------------------------------

TEST(MeanCurvature, SphereIsOneOverRadiusAndSignFollowsOrientation) {
  Mesh sphere = test::make_sphere(Vec3(1, 2, 3), 2.0, 64, 32);
  const std::vector<double> h = vertex_mean_curvature(sphere);
  ASSERT_EQ(h.size(), sphere.vertices.size());
  for (double value : h) EXPECT_NEAR(value, 0.5, 0.02);
  for (Face& f : sphere.faces) std::swap(f[1], f[2]);
  for (double value : vertex_mean_curvature(sphere)) EXPECT_NEAR(value, -0.5, 0.02);
}

TEST(MeanCurvature, FlatFacesOfABoxAreZero) {
  const Mesh box = test::make_subdivided_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 8);
  const std::vector<double> h = vertex_mean_curvature(box, 1);
  int flat = 0;
  for (int v = 0; v < box.num_vertices(); ++v) {
    // Vertices at least two grid steps (0.125) away from every box edge: their fit
    // neighbourhood (grown to a 2-ring) lies in one side's plane.
    const Vec3& p = box.vertices[v];
    if (((p.array() > 0.2) && (p.array() < 0.8)).count() != 2) continue;
    EXPECT_NEAR(h[v], 0.0, 1e-9);
    ++flat;
  }
  EXPECT_EQ(flat, 6 * 5 * 5);
}

// ---- Automatic saliency ------------------------------------------------------------------------

TEST(VertexSaliency, SphereValuesAreInUnitRangeAndNearUniform) {
  const Mesh sphere = test::make_sphere(Vec3::Zero(), 1.0, 64, 32);
  const std::vector<double> s = vertex_saliency(sphere);
  ASSERT_EQ(s.size(), sphere.vertices.size());
  expect_unit_range(s);
  const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
  EXPECT_LT(*hi - *lo, 0.05) << "a perfect sphere has no salient region";
}

TEST(VertexSaliency, BumpyPatchIsMoreSalientThanTheSmoothRest) {
  const Mesh mesh = make_bumpy_sphere();
  const std::vector<double> s = vertex_saliency(mesh);
  expect_unit_range(s);
  std::vector<double> patch, rest;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const double x = mesh.vertices[v].normalized().x();
    if (x > 0.85) patch.push_back(s[v]);
    else if (x < 0.5) rest.push_back(s[v]);
  }
  ASSERT_FALSE(patch.empty());
  ASSERT_FALSE(rest.empty());
  EXPECT_GT(mean_of(patch), 0.1);
  EXPECT_GT(mean_of(patch), 5.0 * mean_of(rest))
      << "patch " << mean_of(patch) << " rest " << mean_of(rest);
}

TEST(VertexSaliency, SameResultForAnyThreadCount) {
  const Mesh mesh = make_bumpy_sphere();
  const std::vector<double> parallel = vertex_saliency(mesh);
  std::vector<double> serial;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    serial = vertex_saliency(mesh);
  }
  EXPECT_EQ(parallel, serial);  // bitwise
}

TEST(VertexSaliency, NoDiffusionKeepsPeaksAndDiffusionKeepsTheRange) {
  const Mesh mesh = make_bumpy_sphere();
  SaliencyOptions raw_options;
  raw_options.propagation_steps = 0;
  raw_options.smoothing_steps = 0;
  const std::vector<double> raw = vertex_saliency(mesh, raw_options);
  const std::vector<double> diffused = vertex_saliency(mesh);
  expect_unit_range(raw);
  // Max-propagation then averaging never leaves [min, max] of the raw field.
  const auto [lo, hi] = std::minmax_element(raw.begin(), raw.end());
  for (double s : diffused) {
    EXPECT_GE(s, *lo - 1e-12);
    EXPECT_LE(s, *hi + 1e-12);
  }
  // Propagation spreads the peaks: the diffused field covers more area than the raw one.
  EXPECT_GT(mean_of(diffused), mean_of(raw));
}

TEST(VertexSaliency, DegenerateInputs) {
  EXPECT_TRUE(vertex_saliency(Mesh{}).empty());
  Mesh points_only;
  points_only.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  EXPECT_EQ(vertex_saliency(points_only), std::vector<double>(2, 0.0));
  const std::vector<double> box = vertex_saliency(test::make_box(Vec3(0, 0, 0), Vec3(1, 2, 3)));
  EXPECT_EQ(box.size(), 8u);
  expect_unit_range(box);
}

TEST(VertexSaliency, RejectsBadOptions) {
  const Mesh box = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  auto rejects = [&](auto change) {
    SaliencyOptions o;
    change(o);
    EXPECT_THROW((void)vertex_saliency(box, o), InputError);
  };
  rejects([](SaliencyOptions& o) { o.num_scales = 0; });
  rejects([](SaliencyOptions& o) { o.scale_fraction = 0.0; });
  rejects([](SaliencyOptions& o) { o.scale_fraction = std::numeric_limits<double>::quiet_NaN(); });
  rejects([](SaliencyOptions& o) { o.curvature_rings = 0; });
  rejects([](SaliencyOptions& o) { o.min_contrast = -1.0; });
  rejects([](SaliencyOptions& o) { o.propagation_steps = -1; });
  rejects([](SaliencyOptions& o) { o.smoothing_steps = -1; });
}

TEST(VertexSaliency, KittenIsInUnitRangeAndDeterministic) {
  const std::filesystem::path path = test::bundled_kitten();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "bundled kitten not found: " << path;
  const Mesh kitten = read_mesh(path);
  const std::vector<double> first = vertex_saliency(kitten);
  ASSERT_EQ(first.size(), kitten.vertices.size());
  expect_unit_range(first);
  const auto [lo, hi] = std::minmax_element(first.begin(), first.end());
  EXPECT_GT(*hi - *lo, 0.2) << "a detailed model has a contrasted saliency field";
  const std::vector<double> second = vertex_saliency(kitten);
  EXPECT_EQ(first, second);  // bitwise
  const std::vector<double> faces = face_saliency(kitten, first);
  ASSERT_EQ(faces.size(), kitten.faces.size());
  expect_unit_range(faces);
}

// ---- Per-face values and combination ---------------------------------------------------------

TEST(FaceSaliency, IsTheMeanOfTheThreeVertices) {
  Mesh quad;
  quad.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
  quad.faces = {{0, 1, 2}, {0, 2, 3}};
  const std::vector<double> faces = face_saliency(quad, {0.0, 0.3, 0.6, 0.9});
  ASSERT_EQ(faces.size(), 2u);
  EXPECT_DOUBLE_EQ(faces[0], 0.3);
  EXPECT_DOUBLE_EQ(faces[1], 0.5);
}

TEST(CombineSaliency, IsThePerFaceMaximum) {
  EXPECT_EQ(combine_saliency({0.1, 0.9, 0.5}, {0.4, 0.2, 0.5}),
            (std::vector<double>{0.4, 0.9, 0.5}));
}

TEST(UserSaliencyPerFace, AveragesPerVertexFieldsAndKeepsPerFaceOnes) {
  const Mesh tet = make_tetrahedron();
  const UserSaliency per_vertex{{0.0, 0.3, 0.6, 0.9}, false};
  EXPECT_EQ(user_saliency_per_face(tet, per_vertex), face_saliency(tet, per_vertex.values));
  const UserSaliency per_face{{0.1, 0.2, 0.3, 0.4}, true};
  EXPECT_EQ(user_saliency_per_face(tet, per_face), per_face.values);
}

// ---- User saliency files -----------------------------------------------------------------------

class UserSaliencyFile : public ::testing::Test {
 protected:
  std::filesystem::path dir_ = test::fresh_temp_dir("saliency");
  Mesh box_ = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));  // 8 vertices, 12 faces
  void TearDown() override { std::filesystem::remove_all(dir_); }
};

TEST_F(UserSaliencyFile, TextPerFaceAndPerVertex) {
  std::vector<double> face_values(12), vertex_values(8);
  for (int i = 0; i < 12; ++i) face_values[i] = i / 11.0;
  for (int i = 0; i < 8; ++i) vertex_values[i] = 1.0 - i / 7.0;

  const UserSaliency faces = read_user_saliency(
      write_text(dir_ / "faces.txt", "# painted\n" + numbers(face_values) + "\n\n"), 8, 12);
  EXPECT_TRUE(faces.per_face);
  ASSERT_EQ(faces.values.size(), 12u);
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(faces.values[i], face_values[i], 1e-6);

  const UserSaliency vertices =
      read_user_saliency(write_text(dir_ / "vertices.txt", numbers(vertex_values)), 8, 12);
  EXPECT_FALSE(vertices.per_face);
  ASSERT_EQ(vertices.values.size(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(vertices.values[i], vertex_values[i], 1e-6);

  // Windows line endings and integer values are fine.
  const UserSaliency crlf = read_user_saliency(
      write_text(dir_ / "crlf.txt", "0\r\n1\r\n0\r\n1\r\n0\r\n1\r\n0\r\n1\r\n"), 8, 12);
  EXPECT_FALSE(crlf.per_face);
  EXPECT_EQ(crlf.values, (std::vector<double>{0, 1, 0, 1, 0, 1, 0, 1}));
}

TEST_F(UserSaliencyFile, EqualCountsArePerFaceUnlessDeclaredPerVertex) {
  const std::string values = "0.1\n0.2\n0.3\n0.4\n";
  EXPECT_TRUE(read_user_saliency(write_text(dir_ / "a.txt", values), 4, 4).per_face);
  EXPECT_FALSE(
      read_user_saliency(write_text(dir_ / "b.txt", "# per-vertex\n" + values), 4, 4).per_face);
  const auto declared_per_face = write_text(dir_ / "c.txt", "# Per-Face values\n" + values);
  EXPECT_TRUE(read_user_saliency(declared_per_face, 4, 4).per_face);
  // A declaration must agree with the count.
  expect_rejected(write_text(dir_ / "d.txt", "# per-vertex\n" + values), 5, 4,
                  "per-vertex declaration with a per-face count");
}

TEST_F(UserSaliencyFile, AsciiPlyOnFacesAndOnVertices) {
  std::vector<double> face_values(12), vertex_values(8);
  for (int i = 0; i < 12; ++i) face_values[i] = (i % 4) / 4.0;
  for (int i = 0; i < 8; ++i) vertex_values[i] = i / 8.0;
  const UserSaliency faces = read_user_saliency(
      write_text(dir_ / "faces.ply", ascii_ply(box_, face_values, "face")), 8, 12);
  EXPECT_TRUE(faces.per_face);
  EXPECT_EQ(faces.values, face_values);
  const UserSaliency vertices = read_user_saliency(
      write_text(dir_ / "vertices.ply", ascii_ply(box_, vertex_values, "vertex")), 8, 12);
  EXPECT_FALSE(vertices.per_face);
  EXPECT_EQ(vertices.values, vertex_values);
}

TEST_F(UserSaliencyFile, BinaryPlyBothEndiannesses) {
  std::vector<float> values(8);
  for (int i = 0; i < 8; ++i) values[i] = static_cast<float>(i) / 8.0f;
  for (bool big : {false, true}) {
    const auto path =
        write_text(dir_ / (big ? "big.ply" : "little.ply"), binary_ply(box_, values, big));
    const UserSaliency read = read_user_saliency(path, 8, 12);
    EXPECT_FALSE(read.per_face);
    ASSERT_EQ(read.values.size(), 8u);
    for (int i = 0; i < 8; ++i) EXPECT_EQ(read.values[i], static_cast<double>(values[i]));
  }
}

TEST_F(UserSaliencyFile, RejectsFilesThatDoNotFitTheMesh) {
  expect_rejected(write_text(dir_ / "short.txt", "0.5\n0.5\n0.5\n"), 8, 12, "a wrong count");
  expect_rejected(write_text(dir_ / "empty.txt", ""), 8, 12, "an empty file");
  expect_rejected(write_text(dir_ / "nan.txt", "nan\n0\n0\n0\n0\n0\n0\n0\n"), 8, 12, "a NaN");
  expect_rejected(write_text(dir_ / "inf.txt", "0\n0\ninf\n0\n0\n0\n0\n0\n"), 8, 12, "an inf");
  expect_rejected(write_text(dir_ / "big.txt", "0\n0\n2\n0\n0\n0\n0\n0\n"), 8, 12, "a value > 1");
  expect_rejected(write_text(dir_ / "negative.txt", "0\n0\n-0.5\n0\n0\n0\n0\n0\n"), 8, 12,
                  "a negative value");
  expect_rejected(write_text(dir_ / "garbage.txt", "0\n0\nhello\n0\n0\n0\n0\n0\n"), 8, 12,
                  "a word");
  expect_rejected(write_text(dir_ / "two.txt", "0 0\n0\n0\n0\n0\n0\n0\n"), 8, 12,
                  "two numbers on a line");
  expect_rejected(write_text(dir_ / "binary.txt", std::string("\x01\x02\xff\x00\x7f", 5)), 8, 12,
                  "binary garbage");

  std::vector<double> vertex_values(8, 0.5);
  expect_rejected(write_text(dir_ / "count.ply", ascii_ply(box_, vertex_values, "vertex")), 9, 12,
                  "a PLY vertex count that differs from the mesh");
  std::string no_property = ascii_ply(box_, vertex_values, "vertex");
  no_property.replace(no_property.find("saliency"), 8, "quality");
  expect_rejected(write_text(dir_ / "none.ply", no_property), 8, 12, "a PLY without saliency");
  std::string nan_value = ascii_ply(box_, vertex_values, "vertex");
  nan_value.replace(nan_value.rfind("0.500000"), 8, "nan");
  expect_rejected(write_text(dir_ / "nanply.ply", nan_value), 8, 12, "a NaN in a PLY");
  std::string truncated = binary_ply(box_, std::vector<float>(8, 0.5f), false);
  truncated.resize(truncated.find("end_header") + 11 + 40);
  expect_rejected(write_text(dir_ / "truncated.ply", truncated), 8, 12, "a truncated PLY");
  expect_rejected(write_text(dir_ / "header.ply", "ply\nformat ascii 1.0\nelement vertex 8\n"), 8,
                  12, "a PLY header without end_header");

  EXPECT_THROW((void)read_user_saliency(dir_ / "missing.txt", 8, 12), IoError);
}

}  // namespace
}  // namespace rotomill
