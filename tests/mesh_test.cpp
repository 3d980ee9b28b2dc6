// SPDX-License-Identifier: GPL-3.0-or-later
#include "rotomill/errors.h"
#include "rotomill/io.h"
#include "rotomill/mesh.h"
#include "support/models.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numbers>

using namespace rotomill;
using rotomill::test::make_box;
using rotomill::test::make_sphere;
using rotomill::test::split_edge_near_vertex;
using rotomill::test::split_face_near_edge;

namespace {

void expect_rejected(Mesh mesh, const ValidationOptions& options, const std::string& fragment) {
  std::vector<std::string> warnings;
  try {
    validate_solid(mesh, "shape.obj", options, warnings);
    FAIL() << "expected an InputError containing '" << fragment << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("shape.obj"), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "message must be one line";
  }
}

}  // namespace

TEST(MeshGeometry, BoxAreaVolumeAndNormals) {
  const Mesh box = make_box(Vec3(0, 0, 0), Vec3(1, 2, 3));
  EXPECT_NEAR(surface_area(box), 2 * (1 * 2 + 2 * 3 + 1 * 3), 1e-12);
  EXPECT_NEAR(signed_volume(box), 6.0, 1e-12);
  const auto normals = face_normals(box);
  const auto centroids = face_centroids(box);
  const Vec3 center(0.5, 1, 1.5);
  for (std::size_t f = 0; f < normals.size(); ++f) {
    EXPECT_NEAR(normals[f].norm(), 1.0, 1e-12);
    EXPECT_GT(normals[f].dot(centroids[f] - center), 0.0) << "normal must point outward";
  }
}

TEST(MeshGeometry, TransformScalesVolumeAndKeepsOrientationUnderReflection) {
  const Mesh box = make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  Mat4 t = Mat4::Identity();
  t(0, 0) = -2.0;  // reflection with scale
  const Mesh out = transformed(box, t);
  EXPECT_NEAR(signed_volume(out), 2.0, 1e-12);
}

TEST(MeshTopology, SphereIsClosedManifoldOrientedSingleComponent) {
  const Mesh sphere = make_sphere(Vec3::Zero(), 1.0, 24, 12);
  const MeshReport r = inspect_mesh(sphere);
  EXPECT_TRUE(r.closed());
  EXPECT_TRUE(r.manifold());
  EXPECT_TRUE(r.oriented());
  EXPECT_EQ(r.components, 1);
  EXPECT_GT(r.signed_volume, 0.0);
  const auto adjacency = face_adjacency(sphere);
  for (const auto& a : adjacency)
    for (int g : a) EXPECT_GE(g, 0);
}

TEST(MeshTopology, AdjacencyIsSymmetric) {
  const Mesh box = rotomill::test::make_subdivided_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), 3);
  const auto adjacency = face_adjacency(box);
  for (int f = 0; f < box.num_faces(); ++f)
    for (int g : adjacency[f]) {
      ASSERT_GE(g, 0);
      EXPECT_NE(std::find(adjacency[g].begin(), adjacency[g].end(), f), adjacency[g].end());
    }
}


TEST(MeshGeometry, ConcatenatedKeepsBothMeshesAndAddsTheirVolumes) {
  const Mesh a = rotomill::test::make_subdivided_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 2);
  const Mesh b = rotomill::test::make_subdivided_box(Vec3(3, 0, 0), Vec3(5, 1, 1), 1);
  const Mesh both = concatenated(a, b);
  EXPECT_EQ(both.num_vertices(), a.num_vertices() + b.num_vertices());
  EXPECT_EQ(both.num_faces(), a.num_faces() + b.num_faces());
  EXPECT_NEAR(signed_volume(both), 3.0, 1e-12);
  EXPECT_EQ(connected_components(both).count, 2);
}

TEST(MeshTopology, CollapseEdgesUndoesATinySplit) {
  auto shorter_than_1e4 = [](const Vec3& p, const Vec3& q) { return (p - q).norm() < 1e-4; };
  const Mesh box = rotomill::test::make_subdivided_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), 3);
  Mesh split = split_edge_near_vertex(box, 1e-7);
  ASSERT_EQ(split.num_faces(), box.num_faces() + 2);
  EXPECT_EQ(collapse_edges(split, shorter_than_1e4), 1);
  EXPECT_EQ(split.num_faces(), box.num_faces());
  EXPECT_EQ(split.num_vertices(), box.num_vertices());
  const MeshReport report = inspect_mesh(split);
  EXPECT_TRUE(report.closed() && report.manifold() && report.oriented());
  EXPECT_NEAR(signed_volume(split), 8.0, 1e-9);
  // An edge above the threshold stays.
  Mesh kept = split_edge_near_vertex(box, 1e-3);
  EXPECT_EQ(collapse_edges(kept, shorter_than_1e4), 0);
  EXPECT_EQ(kept.num_faces(), box.num_faces() + 2);
}


double smallest_altitude(const Mesh& mesh) {
  double smallest = std::numeric_limits<double>::infinity();
  for (const Face& f : mesh.faces) {
    const Vec3& a = mesh.vertices[f[0]];
    const Vec3& b = mesh.vertices[f[1]];
    const Vec3& c = mesh.vertices[f[2]];
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    smallest = std::min(smallest, (b - a).cross(c - a).norm() / longest);
  }
  return smallest;
}

TEST(MeshTopology, FlipCapsRemovesACapAndKeepsTheSolid) {
  const Mesh box = rotomill::test::make_subdivided_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), 3);
  Mesh capped = split_face_near_edge(box, 1e-9);
  ASSERT_LT(smallest_altitude(capped), 2e-9);
  EXPECT_EQ(flip_caps(capped, 1e-6), 1);
  EXPECT_EQ(capped.num_faces(), box.num_faces() + 2);
  const MeshReport report = inspect_mesh(capped);
  EXPECT_TRUE(report.closed() && report.manifold() && report.oriented());
  EXPECT_NEAR(signed_volume(capped), 8.0, 1e-8);
  EXPECT_GT(smallest_altitude(capped), 1e-3) << "the neighbour is split at the apex instead";
  // A face above the threshold keeps its edges; a second pass finds nothing.
  Mesh fat = split_face_near_edge(box, 1e-3);
  EXPECT_EQ(flip_caps(fat, 1e-6), 0);
  EXPECT_EQ(flip_caps(capped, 1e-6), 0);
}

TEST(MeshTopology, CollapseMarkedEdgesAndFlipMarkedCapsTakeOnlyTheListedOnes) {
  const Mesh box = rotomill::test::make_subdivided_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), 3);
  Mesh split = split_edge_near_vertex(box, 1e-7);
  const int a = split.faces[0][0], needle_end = split.num_vertices() - 1;
  // Two vertices that share no edge (opposite corners), then the needle itself, in either order.
  int far = 0;
  for (int v = 0; v < split.num_vertices(); ++v)
    if ((split.vertices[v] - split.vertices[a]).norm() > (split.vertices[far] - split.vertices[a]).norm()) far = v;
  EXPECT_EQ(collapse_marked_edges(split, {{a, far}}), 0);
  EXPECT_EQ(split.num_faces(), box.num_faces() + 2);
  EXPECT_EQ(collapse_marked_edges(split, {{needle_end, a}}), 1);
  EXPECT_EQ(split.num_faces(), box.num_faces());
  EXPECT_NEAR(signed_volume(split), 8.0, 1e-9);
  Mesh capped = split_face_near_edge(box, 1e-9);
  std::vector<char> only(capped.faces.size(), 0);
  EXPECT_EQ(flip_caps(capped, 1e-6, &only), 0) << "the cap is not marked";
  only[0] = 1;  // split_face_near_edge makes face 0 the cap
  EXPECT_EQ(flip_caps(capped, 1e-6, &only), 1);
  EXPECT_GT(smallest_altitude(capped), 1e-3);
}

TEST(MeshGeometry, CapAltitudeAndFloatSpacing) {
  // Apex 0.25 above the middle of a long edge of length 4.
  EXPECT_DOUBLE_EQ(cap_altitude(Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(2, 0.25, 0)), 0.25);
  EXPECT_EQ(cap_altitude(Vec3(0, 0, 0), Vec3(1, 1, 1), Vec3(2, 2, 2)), 0.0);
  EXPECT_EQ(cap_altitude(Vec3(1, 1, 1), Vec3(1, 1, 1), Vec3(1, 1, 1)), 0.0);
  // Floats are 2^-13 apart in [1024, 2048), 2^-23 below 2 (the spacing at 1 is the floor).
  EXPECT_EQ(float_spacing(make_box(Vec3(-1500, 0, 0), Vec3(1, 1, 1))), 0x1p-13);
  EXPECT_EQ(float_spacing(make_box(Vec3(0, 0, 0), Vec3(0.5, 0.5, 0.5))), 0x1p-23);
}

TEST(MeshValidation, AcceptsClosedSolidAndFlipsInvertedOne) {
  Mesh sphere = make_sphere(Vec3::Zero(), 1.0, 16, 8);
  std::vector<std::string> warnings;
  validate_solid(sphere, "s.obj", {}, warnings);
  EXPECT_TRUE(warnings.empty());
  flip_orientation(sphere);
  EXPECT_LT(signed_volume(sphere), 0.0);
  validate_solid(sphere, "s.obj", {}, warnings);
  EXPECT_GT(signed_volume(sphere), 0.0);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("flipped"), std::string::npos);
}

TEST(MeshValidation, RejectsEmptyAndNonFinite) {
  expect_rejected(Mesh{}, {}, "no faces");
  Mesh sphere = make_sphere(Vec3::Zero(), 1.0, 8, 6);
  sphere.vertices[3].x() = std::numeric_limits<double>::quiet_NaN();
  expect_rejected(sphere, {}, "non-finite");
}

TEST(MeshValidation, OpenMeshRejectedUnlessRepaired) {
  Mesh sphere = make_sphere(Vec3::Zero(), 1.0, 16, 8);
  const double closed_volume = signed_volume(sphere);
  sphere.faces.erase(sphere.faces.begin() + 40);
  expect_rejected(sphere, {}, "open");
  std::vector<std::string> warnings;
  validate_solid(sphere, "shape.obj", {.repair = true}, warnings);
  EXPECT_TRUE(inspect_mesh(sphere).closed());
  EXPECT_NEAR(signed_volume(sphere), closed_volume, 0.01 * closed_volume);  // the hole is a small triangle
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings.back().find("filled 1 hole"), std::string::npos);
}

TEST(MeshValidation, FlatDoubledSurfaceRejected) {
  Mesh flat;
  flat.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  flat.faces = {{0, 1, 2}, {0, 2, 1}};  // closed, manifold, oriented, but no volume
  expect_rejected(flat, {}, "encloses no volume");
}

TEST(MeshValidation, NonManifoldEdgeRejected) {
  Mesh a = make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  // A fin: one extra triangle on an existing box edge makes that edge shared by three faces.
  a.vertices.push_back(Vec3(0.5, -1, -1));
  const Face& first = a.faces[0];
  a.faces.push_back({first[0], first[1], a.num_vertices() - 1});
  expect_rejected(a, {}, "non-manifold");
}

TEST(MeshValidation, InconsistentOrientationRejectedUnlessRepaired) {
  Mesh sphere = make_sphere(Vec3::Zero(), 1.0, 16, 8);
  std::swap(sphere.faces[10][1], sphere.faces[10][2]);
  expect_rejected(sphere, {}, "inconsistent");
  std::vector<std::string> warnings;
  validate_solid(sphere, "shape.obj", {.repair = true}, warnings);
  EXPECT_TRUE(inspect_mesh(sphere).oriented());
  EXPECT_GT(signed_volume(sphere), 0.0);
}

TEST(MeshValidation, SeveralComponentsRejectedUnlessLargestKept) {
  const Mesh big = make_sphere(Vec3::Zero(), 2.0, 16, 8);
  const Mesh small = make_sphere(Vec3(5, 0, 0), 0.5, 16, 8);
  expect_rejected(concatenated(big, small), {}, "2 separate components");
  Mesh both = concatenated(small, big);
  std::vector<std::string> warnings;
  validate_solid(both, "shape.obj", {.largest_component = true}, warnings);
  EXPECT_EQ(both.num_faces(), big.num_faces());
  EXPECT_NEAR(bounding_box(both).center().x(), 0.0, 1e-9);
}

TEST(MeshValidation, DegenerateFacesRemovedWithWarning) {
  Mesh sphere = make_sphere(Vec3::Zero(), 1.0, 16, 8);
  sphere.faces.push_back({0, 0, 1});  // repeated index: no surface, no topology change
  std::vector<std::string> warnings;
  validate_solid(sphere, "shape.obj", {}, warnings);
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings[0].find("degenerate"), std::string::npos);
  EXPECT_EQ(sphere.num_faces(), make_sphere(Vec3::Zero(), 1.0, 16, 8).num_faces());
}

TEST(MeshValidation, WeldMergesCoincidentVertices) {
  Mesh soup;
  const Mesh box = make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  for (const Face& t : box.faces) {
    const int base = soup.num_vertices();
    for (int v : t) soup.vertices.push_back(box.vertices[v]);
    soup.faces.push_back({base, base + 1, base + 2});
  }
  EXPECT_EQ(weld_vertices(soup), 36 - 8);
  EXPECT_EQ(soup.num_vertices(), 8);
  EXPECT_TRUE(inspect_mesh(soup).closed());
}

TEST(MeshRealModels, SharedModelsAreValidSolids) {
  ROTOMILL_REQUIRE_SHARED_MODELS();
  for (const std::string& name : rotomill::test::shared_model_names()) {
    const auto path = rotomill::test::shared_models_dir() / (name + ".obj");
    Mesh mesh = read_mesh(path);
    std::vector<std::string> warnings;
    validate_solid(mesh, path.string(), {}, warnings);
    const MeshReport r = inspect_mesh(mesh);
    EXPECT_TRUE(r.closed() && r.manifold() && r.oriented()) << name;
    EXPECT_EQ(r.components, 1) << name;
    EXPECT_GT(r.signed_volume, 0.0) << name;
  }
}

// One solid: a body with a loose chip beside it and a cavity inside keeps the body alone, and
// says what it took away.
TEST(MeshCleanup, KeepMainShellDropsLoosePiecesAndFillsVoids) {
  const Mesh body = rotomill::test::make_box(Vec3(0, 0, 0), Vec3(10, 10, 10));
  const Mesh chip = rotomill::test::make_box(Vec3(12, 0, 0), Vec3(13, 2, 0.5));  // 1 mm3
  Mesh cavity = rotomill::test::make_box(Vec3(4, 4, 4), Vec3(6, 6, 6));      // 8 mm3, turned inwards
  flip_orientation(cavity);
  Mesh all = concatenated(concatenated(body, chip), cavity);
  ASSERT_EQ(connected_components(all).count, 3);
  Mesh kept = all;
  const ShellCleanup cleanup = keep_main_shell(kept);
  EXPECT_EQ(connected_components(kept).count, 1);
  EXPECT_EQ(kept.num_faces(), body.num_faces());
  EXPECT_NEAR(signed_volume(kept), 1000.0, 1e-9);
  EXPECT_EQ(cleanup.loose, 1);
  EXPECT_NEAR(cleanup.loose_volume, 1.0, 1e-9);
  EXPECT_EQ(cleanup.voids, 1);
  EXPECT_NEAR(cleanup.void_volume, 8.0, 1e-9);
  // A piece the caller keeps (one that meets the part) stays and is not counted.
  Mesh with_chip = all;
  const ShellCleanup kept_chip = keep_main_shell(with_chip, [](const Mesh& shell) { return signed_volume(shell) > 0.0; });
  EXPECT_EQ(connected_components(with_chip).count, 2);
  EXPECT_EQ(kept_chip.loose, 0);
  EXPECT_EQ(kept_chip.voids, 1);
  // One shell: nothing to do.
  Mesh single = body;
  const ShellCleanup none = keep_main_shell(single);
  EXPECT_EQ(none.loose + none.voids, 0);
  EXPECT_EQ(single.num_faces(), body.num_faces());
}
