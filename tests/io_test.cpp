// Tests of the io stage: every writer and reader, format variants, bad inputs and atomic writes.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"

#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>
#include <Model/COM/NMR_DLLInterfaces.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <set>
#include <tuple>

namespace rotomill {
namespace {

namespace fs = std::filesystem;
using test::fresh_temp_dir;

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream os(path, std::ios::binary);
  os << bytes;
  ASSERT_TRUE(os.good()) << path;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream is(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>()};
}

// Reads `path` expecting an InputError; checks the message is one line starting with the path.
std::string expect_input_error(const fs::path& path) {
  try {
    Mesh mesh = read_mesh(path);
    ADD_FAILURE() << path << " was read without error (" << mesh.num_faces() << " faces)";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path.string(), 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    return msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": wrong exception type: " << e.what();
  }
  return {};
}

int count_distinct(const std::vector<Vec3>& points) {
  std::set<std::tuple<double, double, double>> distinct;
  for (const Vec3& p : points) distinct.emplace(p.x(), p.y(), p.z());
  return static_cast<int>(distinct.size());
}

Vec3 to_float_precision(const Vec3& p) { return p.cast<float>().cast<double>(); }

std::vector<Mesh> sample_meshes() {
  return {test::make_box(Vec3(-1.5, 0.25, 2.0), Vec3(3.1, 4.7, 9.3)),
          test::make_sphere(Vec3(0.1, 0.2, 0.3), 1.7, 24, 12)};
}

// Compares a read-back mesh with the original corner by corner, so it also holds when welding
// renumbers vertices; `precision` maps an original position to what the format can store.
void expect_same_geometry(const Mesh& original, const Mesh& read, Vec3 (*precision)(const Vec3&)) {
  ASSERT_EQ(read.num_faces(), original.num_faces());
  std::vector<Vec3> stored;
  for (const Vec3& p : original.vertices) stored.push_back(precision(p));
  EXPECT_EQ(read.num_vertices(), count_distinct(stored));
  for (int f = 0; f < original.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(read.faces[f][k], 0);
      ASSERT_LT(read.faces[f][k], read.num_vertices());
      ASSERT_EQ(read.vertices[read.faces[f][k]], stored[original.faces[f][k]]) << "face " << f;
    }
}

Vec3 exact(const Vec3& p) { return p; }

TEST(IoRoundTrip, ObjIsExact) {
  const fs::path dir = fresh_temp_dir("io_obj_round_trip");
  for (const Mesh& mesh : sample_meshes()) {
    write_obj(dir / "m.obj", mesh);
    Mesh read = read_mesh(dir / "m.obj");
    expect_same_geometry(mesh, read, exact);
    if (count_distinct(mesh.vertices) == mesh.num_vertices()) {
      EXPECT_EQ(read.vertices, mesh.vertices);  // no renumbering when nothing needs welding
      EXPECT_EQ(read.faces, mesh.faces);
    }
  }
}

TEST(IoRoundTrip, PlyIsExact) {
  const fs::path dir = fresh_temp_dir("io_ply_round_trip");
  for (const Mesh& mesh : sample_meshes()) {
    write_ply(dir / "m.ply", mesh);
    Mesh read = read_mesh(dir / "m.ply");
    expect_same_geometry(mesh, read, exact);
    if (count_distinct(mesh.vertices) == mesh.num_vertices()) {
      EXPECT_EQ(read.vertices, mesh.vertices);
      EXPECT_EQ(read.faces, mesh.faces);
    }
  }
}

TEST(IoRoundTrip, StlWeldsBackToTheIndexedMeshAtFloatPrecision) {
  const fs::path dir = fresh_temp_dir("io_stl_round_trip");
  for (const Mesh& mesh : sample_meshes()) {
    write_stl(dir / "m.stl", mesh);
    expect_same_geometry(mesh, read_mesh(dir / "m.stl"), to_float_precision);
  }
  Mesh box = test::make_box(Vec3(0, 0, 0), Vec3(1, 2, 3));
  write_stl(dir / "box.stl", box);
  Mesh read = read_mesh(dir / "box.stl");
  EXPECT_EQ(read.num_vertices(), 8);  // 36 soup corners welded
  EXPECT_EQ(read.num_faces(), 12);
}

TEST(IoWriteStl, BinaryLayoutHeaderAndOutwardNormals) {
  const fs::path path = fresh_temp_dir("io_stl_layout") / "box.stl";
  const Vec3 lo(0, 0, 0), hi(2, 3, 4);
  Mesh box = test::make_box(lo, hi);
  write_stl(path, box);
  const std::string bytes = read_bytes(path);
  ASSERT_EQ(bytes.size(), 84u + 50u * 12u);
  EXPECT_NE(bytes.substr(0, 80).find("RotoMill"), std::string::npos);
  EXPECT_NE(bytes.substr(0, 5), "solid");  // would make readers take it for ASCII
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);  // this test assumes a little-endian host
  EXPECT_EQ(count, 12u);
  for (int t = 0; t < 12; ++t) {
    float v[12];
    std::memcpy(v, bytes.data() + 84 + 50 * t, sizeof v);
    Vec3 n(v[0], v[1], v[2]), a(v[3], v[4], v[5]), b(v[6], v[7], v[8]), c(v[9], v[10], v[11]);
    EXPECT_NEAR(n.norm(), 1.0, 1e-6);
    EXPECT_NEAR(n.dot((b - a).cross(c - a).normalized()), 1.0, 1e-6);
    EXPECT_GT(n.dot((a + b + c) / 3.0 - 0.5 * (lo + hi)), 0.0) << "normal of face " << t << " points inward";
  }
}

TEST(IoWritePly, FacePropertiesAndColoursReadBack) {
  const fs::path path = fresh_temp_dir("io_ply_props") / "labels.ply";
  Mesh box = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  std::vector<int> chart, region;
  std::vector<Rgb> colours;
  for (int f = 0; f < 12; ++f) {
    chart.push_back(f / 2);
    region.push_back(-1000000 * f + 7);
    colours.push_back({static_cast<std::uint8_t>(20 * f), 255, static_cast<std::uint8_t>(f)});
  }
  write_ply(path, box, {{"chart", chart}, {"region", region}}, colours);
  EXPECT_EQ(read_ply_face_int_property(path, "chart"), chart);
  EXPECT_EQ(read_ply_face_int_property(path, "region"), region);
  EXPECT_EQ(read_ply_face_int_property(path, "green"), std::vector<int>(12, 255));
  const std::string header = read_bytes(path).substr(0, 400);
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("property list uchar int vertex_indices\nproperty int chart\nproperty int region\n"
                        "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"),
            std::string::npos);
  Mesh read = read_mesh(path);
  EXPECT_EQ(read.vertices, box.vertices);
  EXPECT_EQ(read.faces, box.faces);
  try {
    (void)read_ply_face_int_property(path, "saliency");
    ADD_FAILURE() << "missing property not reported";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("labels.ply"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("saliency"), std::string::npos);
  }
}

TEST(IoWritePly, RejectsMismatchedSizesAndBadNamesWithoutWriting) {
  const fs::path path = fresh_temp_dir("io_ply_bad") / "bad.ply";
  Mesh box = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_THROW(write_ply(path, box, {{"chart", std::vector<int>(11, 0)}}), Error);
  EXPECT_THROW(write_ply(path, box, {}, std::vector<Rgb>(13)), Error);
  EXPECT_THROW(write_ply(path, box, {{"two words", std::vector<int>(12, 0)}}), Error);
  EXPECT_THROW(write_ply(path, box, {{"a", std::vector<int>(12)}, {"a", std::vector<int>(12)}}), Error);
  EXPECT_FALSE(fs::exists(path));
}

TEST(IoWriters, RejectFaceIndicesOutsideTheMesh) {
  const fs::path dir = fresh_temp_dir("io_bad_faces");
  Mesh mesh = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  mesh.faces[3][1] = 8;
  EXPECT_THROW(write_stl(dir / "a.stl", mesh), Error);
  EXPECT_THROW(write_obj(dir / "a.obj", mesh), Error);
  EXPECT_THROW(write_ply(dir / "a.ply", mesh), Error);
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(IoReadObj, PolygonsNegativeIndicesAndSlashForms) {
  const fs::path path = fresh_temp_dir("io_obj_forms") / "forms.obj";
  write_bytes(path,
              "\xEF\xBB\xBFv 0 0 0\r\n# comment\r\no thing\r\n"
              "v +1.0 0 0\r\nv 1 1e0 0 1.0\r\nv\t0 1 0\r\n"
              "vt 0 0\r\nvn 0 0 1\r\ng group\r\nusemtl m\r\ns off\r\n"
              "f 1/1/1 2/1/1 3/1/1 4/1/1\r\n"  // quad: fan-triangulated
              "v 0 0 1\r\nv 1 0 1\r\n"
              "f -2//1 -1//1 3//1\r\n"  // relative to the 6 vertices defined so far
              "f 5/1 6/1 4/1 # trailing comment\r\n"
              "f -6 -5 -2\r\n"
              "l 1 2\r\n");
  Mesh mesh = read_mesh(path);
  const std::vector<Face> expected{{0, 1, 2}, {0, 2, 3}, {4, 5, 2}, {4, 5, 3}, {0, 1, 4}};
  EXPECT_EQ(mesh.faces, expected);
  ASSERT_EQ(mesh.num_vertices(), 6);
  EXPECT_EQ(mesh.vertices[1], Vec3(1, 0, 0));
  EXPECT_EQ(mesh.vertices[2], Vec3(1, 1, 0));
  EXPECT_EQ(mesh.vertices[5], Vec3(1, 0, 1));
}

TEST(IoReadObj, WeldsExactlyCoincidentVerticesOnly) {
  const fs::path path = fresh_temp_dir("io_obj_weld") / "weld.obj";
  write_bytes(path,
              "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
              "v 1 0 0\nv 0.0 1 -0.0\nv 1 1 0\nv 1 1 1e-300\n"
              "f 1 2 3\nf 4 6 5\nf 4 7 5\n");
  Mesh mesh = read_mesh(path);
  ASSERT_EQ(mesh.num_vertices(), 5);  // vertices 4 and 5 duplicate 2 and 3; 1e-300 is not 0
  const std::vector<Face> expected{{0, 1, 2}, {1, 3, 2}, {1, 4, 2}};
  EXPECT_EQ(mesh.faces, expected);
  EXPECT_EQ(mesh.vertices[3], Vec3(1, 1, 0));
  EXPECT_EQ(mesh.vertices[4], Vec3(1, 1, 1e-300));
}

TEST(IoReadStl, AsciiIsWelded) {
  const fs::path path = fresh_temp_dir("io_ascii_stl") / "quad.stl";
  write_bytes(path,
              "solid quad made by hand\n"
              "  facet normal 0 0 1\n    outer loop\n"
              "      vertex 0 0 0\n      vertex 1 0 0\n      vertex 1 1 0.5\n"
              "    endloop\n  endfacet\n"
              "  facet normal 0 0 1\n    outer loop\n"
              "      vertex 0 0 0\n      vertex 1 1 0.5\n      vertex -0.25 1 0\n"
              "    endloop\n  endfacet\n"
              "endsolid quad\n");
  Mesh mesh = read_mesh(path);
  const std::vector<Vec3> vertices{{0, 0, 0}, {1, 0, 0}, {1, 1, 0.5}, {-0.25, 1, 0}};
  const std::vector<Face> faces{{0, 1, 2}, {0, 2, 3}};
  EXPECT_EQ(mesh.vertices, vertices);
  EXPECT_EQ(mesh.faces, faces);
}

TEST(IoReadStl, BinaryWhoseHeaderStartsWithSolid) {
  const fs::path path = fresh_temp_dir("io_solid_binary") / "solid.stl";
  Mesh box = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  write_stl(path, box);
  std::string bytes = read_bytes(path);
  bytes.replace(0, 11, "solid box  ");
  write_bytes(path, bytes);
  Mesh mesh = read_mesh(path);
  EXPECT_EQ(mesh.num_faces(), 12);
  EXPECT_EQ(mesh.num_vertices(), 8);
}

TEST(IoReadPly, AsciiSkipsUnknownPropertiesAndElements) {
  const fs::path path = fresh_temp_dir("io_ascii_ply") / "hand.ply";
  write_bytes(path,
              "ply\nformat ascii 1.0\ncomment made by hand\nobj_info nothing\n"
              "element vertex 4\nproperty float x\nproperty float y\nproperty uchar red\n"
              "property double z\nproperty list uchar float texcoord\n"
              "element material 2\nproperty int id\n"
              "element face 2\nproperty uchar flags\nproperty list uchar int vertex_index\n"
              "property int label\nproperty list int float texcoord\n"
              "end_header\n"
              "0 0 255 0.5 2 0.1 0.2\n1 0 7 0.5 0\n1 1 7 0.5 1 0.3\n0 1 7 0.5 0\n"
              "1\n2\n"
              "9 3 0 1 2 42 0\n"
              "8 4 0 1 2 3 -7 2 0.5 0.5\n");
  Mesh mesh = read_mesh(path);
  const std::vector<Vec3> vertices{{0, 0, 0.5}, {1, 0, 0.5}, {1, 1, 0.5}, {0, 1, 0.5}};
  const std::vector<Face> faces{{0, 1, 2}, {0, 1, 2}, {0, 2, 3}};
  EXPECT_EQ(mesh.vertices, vertices);
  EXPECT_EQ(mesh.faces, faces);
  EXPECT_EQ(read_ply_face_int_property(path, "label"), (std::vector<int>{42, -7}));
  EXPECT_EQ(read_ply_face_int_property(path, "flags"), (std::vector<int>{9, 8}));
  EXPECT_EQ(read_ply_vertex_property(path, "red"), (std::vector<double>{255, 7, 7, 7}));
  EXPECT_THROW((void)read_ply_vertex_property(path, "deviation"), InputError);
  EXPECT_THROW((void)read_ply_vertex_property(path, "texcoord"), InputError);  // a list
}

// Big-endian encoding of one value, whatever the host.
template <typename T>
std::string be(T value) {
  std::string out(sizeof(T), '\0');
  std::memcpy(out.data(), &value, sizeof(T));
  if (std::endian::native == std::endian::little) std::reverse(out.begin(), out.end());
  return out;
}

TEST(IoReadPly, TriangleStripsBecomeTrianglesTurnedLikeTheFirst) {
  // A tetrahedron as one strip, closed and consistently turned; then two strips in one list
  // (-1 between) with a stitch (a repeated index) that makes no triangle.
  const fs::path dir = fresh_temp_dir("io_strips_ply");
  write_bytes(dir / "tetra.ply",
              "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
              "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
              "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
              "6 0 1 2 3 0 1\n");
  const Mesh tetra = read_mesh(dir / "tetra.ply");
  EXPECT_EQ(tetra.faces, (std::vector<Face>{{0, 1, 2}, {2, 1, 3}, {2, 3, 0}, {0, 3, 1}}));
  const MeshReport report = inspect_mesh(tetra);
  EXPECT_TRUE(report.closed() && report.oriented());
  write_bytes(dir / "two.ply",
              "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
              "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
              "0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 0 0\n"
              "9 0 1 2 2 3 -1 1 4 3\n");
  EXPECT_EQ(read_mesh(dir / "two.ply").faces, (std::vector<Face>{{0, 1, 2}, {1, 4, 3}}));
  write_bytes(dir / "bad.ply",
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
              "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
              "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  try {
    (void)read_mesh(dir / "bad.ply");
    ADD_FAILURE() << "an index out of range was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
}

TEST(IoReadPly, BinaryBigEndianWithMixedTypes) {
  const fs::path path = fresh_temp_dir("io_be_ply") / "be.ply";
  std::string data =
      "ply\nformat binary_big_endian 1.0\n"
      "element vertex 4\nproperty double x\nproperty float y\nproperty short temperature\n"
      "property int z\n"
      "element face 2\nproperty list uint short vertex_indices\nproperty uchar quality\n"
      "property int label\nend_header\n";
  const double xs[] = {0.1, 1.5, -2.0, 1e10};
  const float ys[] = {-2.25f, 3.0f, 0.5f, 0.0f};
  const int zs[] = {7, -8, 0, 100000};
  for (int i = 0; i < 4; ++i) data += be(xs[i]) + be(ys[i]) + be(std::int16_t(-300 * i)) + be(zs[i]);
  data += be(std::uint32_t{3}) + be(std::int16_t{0}) + be(std::int16_t{1}) + be(std::int16_t{2});
  data += be(std::uint8_t{5}) + be(std::int32_t{123456});
  data += be(std::uint32_t{4}) + be(std::int16_t{3}) + be(std::int16_t{2}) + be(std::int16_t{1}) +
          be(std::int16_t{0});
  data += be(std::uint8_t{6}) + be(std::int32_t{-2});
  write_bytes(path, data);
  Mesh mesh = read_mesh(path);
  ASSERT_EQ(mesh.num_vertices(), 4);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(mesh.vertices[i], Vec3(xs[i], ys[i], zs[i]));
  const std::vector<Face> faces{{0, 1, 2}, {3, 2, 1}, {3, 1, 0}};
  EXPECT_EQ(mesh.faces, faces);
  EXPECT_EQ(read_ply_face_int_property(path, "label"), (std::vector<int>{123456, -2}));
  EXPECT_EQ(read_ply_face_int_property(path, "quality"), (std::vector<int>{5, 6}));
}

TEST(IoReadOff, PlainAndColouredVariants) {
  const fs::path dir = fresh_temp_dir("io_off");
  write_bytes(dir / "plain.off",
              "OFF\n# a comment\n4 2 0\n\n0 0 0\n1 0 0\n1 1 0\n0 1 2.5\n3 0 1 2\n3 0 2 3\n");
  Mesh plain = read_mesh(dir / "plain.off");
  const std::vector<Face> faces{{0, 1, 2}, {0, 2, 3}};
  EXPECT_EQ(plain.faces, faces);
  ASSERT_EQ(plain.num_vertices(), 4);
  EXPECT_EQ(plain.vertices[3], Vec3(0, 1, 2.5));
  // Colours after coordinates and indices, counts on the magic line, a quad, no extension.
  write_bytes(dir / "coloured",
              "COFF 4 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n"
              "0 1 2.5 9 9 9 9\n4 0 1 2 3 1.0 0.0 0.0\n");
  Mesh coloured = read_mesh(dir / "coloured");
  EXPECT_EQ(coloured.faces, faces);
  EXPECT_EQ(coloured.vertices, plain.vertices);
}

// A 3MF package made with lib3mf's own writer (the library slicers and CAD programs use): a box
// as a mesh object, a components object holding it twice (as it is, and turned a quarter about
// Z and moved +20 along X), built once moved +5 along Z.
void write_3mf_of_two_boxes(const fs::path& path, const Mesh& box) {
  using namespace NMR;
  const auto ok = [](LIB3MFRESULT r) { ASSERT_EQ(r, 0); };
  PLib3MFModel* model = nullptr;
  ok(lib3mf_createmodel(&model));
  PLib3MFModelMeshObject* mesh = nullptr;
  ok(lib3mf_model_addmeshobject(model, &mesh));
  std::vector<MODELMESHVERTEX> vertices(box.vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v)
    for (int k = 0; k < 3; ++k) vertices[v].m_fPosition[k] = static_cast<float>(box.vertices[v][k]);
  std::vector<MODELMESHTRIANGLE> triangles(box.faces.size());
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) triangles[f].m_nIndices[k] = static_cast<DWORD>(box.faces[f][k]);
  ok(lib3mf_meshobject_setgeometry(mesh, vertices.data(), static_cast<DWORD>(vertices.size()), triangles.data(),
                                   static_cast<DWORD>(triangles.size())));
  PLib3MFModelComponentsObject* both = nullptr;
  ok(lib3mf_model_addcomponentsobject(model, &both));
  PLib3MFModelComponent* first = nullptr;
  PLib3MFModelComponent* second = nullptr;
  ok(lib3mf_componentsobject_addcomponent(both, mesh, nullptr, &first));
  MODELTRANSFORM turn{};  // rows of (rotation | translation): x' = -y + 20, y' = x, z' = z
  turn.m_fFields[0][1] = -1.0f;
  turn.m_fFields[0][3] = 20.0f;
  turn.m_fFields[1][0] = 1.0f;
  turn.m_fFields[2][2] = 1.0f;
  ok(lib3mf_componentsobject_addcomponent(both, mesh, &turn, &second));
  MODELTRANSFORM up{};
  for (int k = 0; k < 3; ++k) up.m_fFields[k][k] = 1.0f;
  up.m_fFields[2][3] = 5.0f;
  PLib3MFModelBuildItem* item = nullptr;
  ok(lib3mf_model_addbuilditem(model, both, &up, &item));
  PLib3MFModelWriter* writer = nullptr;
  ok(lib3mf_model_querywriter(model, "3mf", &writer));
  ok(lib3mf_writer_writetofileutf8(writer, path.string().c_str()));
  for (PLib3MFBase* p : {writer, item, first, second, both, mesh, model}) lib3mf_release(p);
}

TEST(IoRead3mf, TheBuildThroughComponentAndItemTransforms) {
  const fs::path dir = fresh_temp_dir("io_3mf");
  const Mesh box = test::make_box(Vec3(0, 0, 0), Vec3(4, 2, 1));
  write_3mf_of_two_boxes(dir / "two.3mf", box);
  std::vector<std::string> warnings;
  const Mesh read = read_mesh(dir / "two.3mf", &warnings);
  EXPECT_TRUE(warnings.empty());
  ASSERT_EQ(read.num_vertices(), 2 * box.num_vertices());
  ASSERT_EQ(read.num_faces(), 2 * box.num_faces());
  // The first box only moved up; the second turned (x, y) -> (20 - y, x), then moved up.
  for (int v = 0; v < box.num_vertices(); ++v) {
    const Vec3& p = box.vertices[v];
    EXPECT_TRUE(read.vertices[v].isApprox(p + Vec3(0, 0, 5), 1e-12)) << v;
    EXPECT_TRUE(read.vertices[box.num_vertices() + v].isApprox(Vec3(20 - p.y(), p.x(), p.z() + 5), 1e-12)) << v;
  }
  // Two closed, outward shells of the box's volume each (a turn keeps the orientation).
  EXPECT_NEAR(signed_volume(read), 2 * 8.0, 1e-9);
  // Named for what it is not: read by its contents, with a note.
  fs::copy_file(dir / "two.3mf", dir / "two.stl");
  const Mesh again = read_mesh(dir / "two.stl", &warnings);
  EXPECT_EQ(again.num_faces(), read.num_faces());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("read as 3MF"), std::string::npos) << warnings[0];
}

TEST(IoRead3mf, BrokenPackagesAreInputErrorsNamingTheFile) {
  const fs::path dir = fresh_temp_dir("io_3mf_bad");
  const auto message = [](const fs::path& path) {
    try {
      (void)read_mesh(path);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  write_3mf_of_two_boxes(dir / "good.3mf", test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1)));
  const std::string good = read_bytes(dir / "good.3mf");
  write_bytes(dir / "half.3mf", good.substr(0, good.size() / 2));
  std::string flipped = good;
  for (std::size_t k = 40; k < flipped.size(); k += 7) flipped[k] = static_cast<char>(flipped[k] ^ 0x5A);
  write_bytes(dir / "flipped.3mf", flipped);
  write_bytes(dir / "text.3mf", "solid nothing\nendsolid\n");
  for (const char* name : {"half.3mf", "flipped.3mf"}) {
    const std::string m = message(dir / name);
    EXPECT_NE(m.find((dir / name).string()), std::string::npos) << m;
    EXPECT_NE(m.find("3MF"), std::string::npos) << m;
  }
  EXPECT_NE(message(dir / "text.3mf").find("not a 3MF file"), std::string::npos);
}

TEST(IoReadErrors, MissingFileIsIoError) {
  const fs::path path = fresh_temp_dir("io_missing") / "missing.obj";
  try {
    (void)read_mesh(path);
    ADD_FAILURE() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": cannot open file: ", 0), 0u) << e.what();
  }
}

TEST(IoReadErrors, EmptyFiles) {
  const fs::path dir = fresh_temp_dir("io_empty");
  for (const char* name : {"empty.obj", "empty.stl", "empty.ply", "empty.off"}) {
    write_bytes(dir / name, "");
    EXPECT_NE(expect_input_error(dir / name).find("empty file"), std::string::npos);
  }
  write_bytes(dir / "vertices_only.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  EXPECT_NE(expect_input_error(dir / "vertices_only.obj").find("no faces"), std::string::npos);
}

TEST(IoReadErrors, TruncatedBinaryStl) {
  const fs::path dir = fresh_temp_dir("io_trunc_stl");
  write_stl(dir / "box.stl", test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1)));
  const std::string bytes = read_bytes(dir / "box.stl");
  write_bytes(dir / "cut.stl", bytes.substr(0, bytes.size() - 20));
  EXPECT_NE(expect_input_error(dir / "cut.stl").find("truncated"), std::string::npos);
  write_bytes(dir / "header_only.stl", bytes.substr(0, 60));
  EXPECT_NE(expect_input_error(dir / "header_only.stl").find("truncated"), std::string::npos);
}

TEST(IoReadErrors, TruncatedBinaryPly) {
  const fs::path dir = fresh_temp_dir("io_trunc_ply");
  write_ply(dir / "box.ply", test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1)),
            {{"chart", std::vector<int>(12, 1)}});
  const std::string bytes = read_bytes(dir / "box.ply");
  write_bytes(dir / "cut.ply", bytes.substr(0, bytes.size() - 5));
  EXPECT_NE(expect_input_error(dir / "cut.ply").find("truncated"), std::string::npos);
  write_bytes(dir / "cut_header.ply", bytes.substr(0, 60));
  EXPECT_NE(expect_input_error(dir / "cut_header.ply").find("truncated"), std::string::npos);
  EXPECT_THROW((void)read_ply_face_int_property(dir / "cut.ply", "chart"), InputError);
}

TEST(IoReadErrors, HeadersClaimingHugeCounts) {
  const fs::path dir = fresh_temp_dir("io_huge");
  std::string stl(1024, '\0');
  stl.replace(80, 4, "\xff\xff\xff\xff");  // 4294967295 triangles in 1 KB
  write_bytes(dir / "huge.stl", stl);
  EXPECT_NE(expect_input_error(dir / "huge.stl").find("4294967295"), std::string::npos);
  write_bytes(dir / "huge_ascii.ply",
              "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
              "property float z\nelement face 4000000000\nproperty list uchar int vertex_indices\n"
              "end_header\n0 0 0\n");
  expect_input_error(dir / "huge_ascii.ply");
  write_bytes(dir / "huge_binary.ply",
              "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
              "property float y\nproperty float z\nelement face 4000000000\n"
              "property list uchar int vertex_indices\nend_header\n" +
                  std::string(100, '\0'));
  expect_input_error(dir / "huge_binary.ply");
  // A single face whose list length claims four billion indices.
  write_bytes(dir / "huge_list.ply",
              "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty uchar x\n"
              "property uchar y\nproperty uchar z\nelement face 1\n"
              "property list uint int vertex_indices\nend_header\n" +
                  std::string(3, '\0') + std::string("\x00\x28\x6b\xee", 4) + std::string(16, '\0'));
  expect_input_error(dir / "huge_list.ply");
  write_bytes(dir / "huge.off", "OFF\n2000000000 2000000000 0\n0 0 0\n");
  expect_input_error(dir / "huge.off");
  write_bytes(dir / "negative.off", "OFF\n-3 1 0\n0 0 0\n");
  expect_input_error(dir / "negative.off");
}

TEST(IoReadErrors, GarbageBytesInEveryDisguise) {
  const fs::path dir = fresh_temp_dir("io_garbage");
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 20; ++trial) {
    std::string bytes(1 + rng() % 5000, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    for (const char* ext : {".bin", ".obj", ".stl", ".ply", ".off", ""}) {
      const fs::path path = dir / ("garbage" + std::to_string(trial) + ext);
      write_bytes(path, bytes);
      expect_input_error(path);
    }
  }
  write_bytes(dir / "notes.txt", "hello world\n");
  EXPECT_NE(expect_input_error(dir / "notes.txt").find("unrecognised"), std::string::npos);
}

// Corrupting valid files byte by byte must give either a mesh or an InputError, nothing else.
TEST(IoReadErrors, CorruptedValidFilesNeverCrash) {
  const fs::path dir = fresh_temp_dir("io_corrupt");
  Mesh box = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  write_stl(dir / "a.stl", box);
  write_ply(dir / "a.ply", box, {{"chart", std::vector<int>(12, 3)}});
  write_obj(dir / "a.obj", box);
  // the text formats too: OFF, ASCII STL, a PLY of triangle strips
  std::string off = "OFF\n8 12 0\n", ascii = "solid box\n";
  for (const Vec3& v : box.vertices) off += std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
  for (const Face& f : box.faces) {
    off += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + "\n";
    ascii += "facet normal 0 0 1\nouter loop\n";
    for (int v : f)
      ascii += "vertex " + std::to_string(box.vertices[v].x()) + " " + std::to_string(box.vertices[v].y()) + " " +
               std::to_string(box.vertices[v].z()) + "\n";
    ascii += "endloop\nendfacet\n";
  }
  ascii += "endsolid box\n";
  write_bytes(dir / "a.off", off);
  write_bytes(dir / "b.stl", ascii);
  write_bytes(dir / "s.ply",
              "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
              "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
              "0 0 0\n1 0 0\n0 1 0\n0 0 1\n6 0 1 2 3 0 1\n");
  // Tokens a broken exporter or a hostile file puts where numbers go.
  const std::vector<std::string> tokens = {"-1", "4294967295", "1e308", "nan", "-inf", "999999999999", " ", "\n", "#", "-"};
  std::mt19937 rng(777);
  for (const char* name : {"a.stl", "a.ply", "a.obj", "a.off", "b.stl", "s.ply"}) {
    const std::string original = read_bytes(dir / name);
    for (int trial = 0; trial < 200; ++trial) {
      std::string bytes = original;
      for (int k = 0; k < 1 + trial % 4; ++k) bytes[rng() % bytes.size()] = static_cast<char>(rng());
      if (trial % 3 == 0) bytes.insert(rng() % bytes.size(), tokens[rng() % tokens.size()]);
      if (trial % 7 == 0) bytes.resize(rng() % bytes.size());
      // A new name each time: truncating one file over and over is slow on some file systems.
      const fs::path path = dir / (std::to_string(trial) + "_" + name);
      write_bytes(path, bytes);
      try {
        Mesh mesh = read_mesh(path);
        for (const Face& f : mesh.faces)
          for (int idx : f) ASSERT_TRUE(idx >= 0 && idx < mesh.num_vertices());
        for (const Vec3& v : mesh.vertices) ASSERT_TRUE(v.allFinite()) << path;
      } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(path.string(), 0), 0u) << e.what();
      }
    }
  }
}

TEST(IoReadErrors, NonFiniteCoordinatesAreCounted) {
  const fs::path dir = fresh_temp_dir("io_nan");
  write_bytes(dir / "nan.obj", "v nan 0 0\nv 0 inf 0\nv 0 0 1\nf 1 2 3\n");
  EXPECT_NE(expect_input_error(dir / "nan.obj").find("2 of 3 vertices"), std::string::npos);
  Mesh box = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  box.vertices[0].x() = std::numeric_limits<double>::quiet_NaN();
  int corners = 0;
  for (const Face& f : box.faces) corners += static_cast<int>(std::count(f.begin(), f.end(), 0));
  write_stl(dir / "nan.stl", box);  // a soup: each corner on vertex 0 is one NaN vertex
  EXPECT_NE(expect_input_error(dir / "nan.stl").find(std::to_string(corners) + " of 36 vertices"),
            std::string::npos);
}

TEST(IoReadErrors, UnparsableNumbersAndBadIndices) {
  const fs::path dir = fresh_temp_dir("io_bad_numbers");
  write_bytes(dir / "abc.obj", "v 0 0 0\nv 1.0 abc 2\nv 0 1 0\nf 1 2 3\n");
  const std::string msg = expect_input_error(dir / "abc.obj");
  EXPECT_NE(msg.find("abc.obj:2:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'abc'"), std::string::npos) << msg;
  const std::vector<std::pair<std::string, std::string>> cases{
      {"range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"},
      {"zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"},
      {"relative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n"},
      {"two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n"},
      {"range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"},
      {"range.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
       "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"},
      {"float_index.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
       "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1.5\n"},
      {"bad.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 x 0\n"},
      {"open.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"},
      {"noxyz.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nelement face 0\n"
       "end_header\n0\n"}};
  for (const auto& [name, text] : cases) {
    write_bytes(dir / name, text);
    expect_input_error(dir / name);
  }
  EXPECT_NE(expect_input_error(dir / "range.obj").find("out of range"), std::string::npos);
}

// Read speed is measured by bench/ (no timed unit tests); here only the content.
TEST(IoReadKitten, BundledModelReads) {
  Mesh kitten = read_mesh(test::bundled_kitten());
  EXPECT_EQ(kitten.num_faces(), 37128);
  EXPECT_GT(kitten.num_vertices(), 18000);
  EXPECT_LE(kitten.num_vertices(), 18564);  // the file's v lines, possibly welded
  for (const Face& f : kitten.faces)
    for (int idx : f) ASSERT_TRUE(idx >= 0 && idx < kitten.num_vertices());
}

int stops_called = 0;
void count_stop() { ++stops_called; }

TEST(IoOutputBatch, AnInterruptDuringOutputsWaitsForTheLastBatch) {
  on_deferred_interrupt(count_stop);
  EXPECT_FALSE(writing_outputs());
  {
    const OutputBatch outer;
    EXPECT_TRUE(writing_outputs());
    {
      const OutputBatch inner;
      defer_interrupt();  // what the CLI's handler does when a signal comes now
    }
    EXPECT_EQ(stops_called, 0);  // the outer batch is still being written
    EXPECT_TRUE(writing_outputs());
  }
  EXPECT_EQ(stops_called, 1);
  EXPECT_FALSE(writing_outputs());
  on_deferred_interrupt(nullptr);
}

TEST(IoAtomicWrite, ReplacesTheTargetAndLeavesNoTemporaryFiles) {
  const fs::path dir = fresh_temp_dir("io_atomic_ok");
  write_file_atomically(dir / "out.txt", [](std::ostream& os) { os << "first"; });
  write_file_atomically(dir / "out.txt", [](std::ostream& os) { os << "second"; });
  EXPECT_EQ(read_bytes(dir / "out.txt"), "second");
  write_obj(dir / "m.obj", test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1)));
  write_stl(dir / "m.stl", test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1)));
  write_ply(dir / "m.ply", test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1)));
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"out.txt", "m.obj", "m.stl", "m.ply"}));
}

TEST(IoAtomicWrite, FailureKeepsTheOldFileAndRemovesTheTemporary) {
  const fs::path dir = fresh_temp_dir("io_atomic_fail");
  const fs::path path = dir / "out.txt";
  try {
    write_file_atomically(path, [](std::ostream& os) {
      os << "partial";
      throw std::runtime_error("boom");
    });
    ADD_FAILURE() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": cannot write: ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("boom"), std::string::npos);
  }
  EXPECT_TRUE(fs::is_empty(dir));
  write_bytes(path, "old");
  EXPECT_THROW(write_file_atomically(path, [](std::ostream& os) { os.setstate(std::ios::badbit); }), IoError);
  EXPECT_EQ(read_bytes(path), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(IoAtomicWrite, MissingDirectoryIsReported) {
  const fs::path path = fresh_temp_dir("io_atomic_nodir") / "no_such_dir" / "out.obj";
  try {
    write_obj(path, test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1)));
    ADD_FAILURE() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path.parent_path()));
}

TEST(IoAtomicWrite, RefusesToOverwriteProtectedInputs) {
  const fs::path dir = fresh_temp_dir("io_atomic_protect");
  const Mesh box = test::make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  write_obj(dir / "in.obj", box);
  const std::string before = read_bytes(dir / "in.obj");
  fs::create_directory(dir / "sub");
  fs::create_symlink(dir / "in.obj", dir / "link.obj");
  fs::create_hard_link(dir / "in.obj", dir / "hard.obj");
  protect_input_file(dir / "sub" / ".." / "in.obj");
  for (const fs::path& target : {dir / "in.obj", dir / "." / "in.obj", dir / "link.obj", dir / "hard.obj"}) {
    try {
      write_stl(target, box);
      ADD_FAILURE() << target << " overwritten";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find("refusing to overwrite input file"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(read_bytes(dir / "in.obj"), before);
  write_obj(dir / "out.obj", box);  // other files stay writable
  EXPECT_TRUE(fs::exists(dir / "out.obj"));
}

}  // namespace
}  // namespace rotomill
