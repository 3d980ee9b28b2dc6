// RotoMill stage "mesh": geometric queries, topology and validation of triangle meshes.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace rotomill {

// ---- Geometry ------------------------------------------------------------------------------

[[nodiscard]] BoundingBox bounding_box(const Mesh& mesh);
// Indices of `points` sorted along a 30-bit Morton (Z-order) curve over `box`, ties by index:
// nearby points come out near each other, for queries that gain from coherence.
[[nodiscard]] std::vector<int> morton_order(const std::vector<Vec3>& points, const BoundingBox& box);
// Unit normal of each face (zero vector for a degenerate face). #F.
[[nodiscard]] std::vector<Vec3> face_normals(const Mesh& mesh);
// Area of each face. #F.
[[nodiscard]] std::vector<double> face_areas(const Mesh& mesh);
// Centroid of each face. #F.
[[nodiscard]] std::vector<Vec3> face_centroids(const Mesh& mesh);
[[nodiscard]] double surface_area(const Mesh& mesh);
// Signed enclosed volume (positive for an outward-oriented closed mesh).
[[nodiscard]] double signed_volume(const Mesh& mesh);
// Mean edge length over all face edges (each interior edge counted twice).
[[nodiscard]] double mean_edge_length(const Mesh& mesh);

// Applies an affine 4x4 transform to every vertex.
[[nodiscard]] Mesh transformed(const Mesh& mesh, const Mat4& transform);
// The vertices and faces of `b` appended to those of `a` (no welding).
[[nodiscard]] Mesh concatenated(const Mesh& a, const Mesh& b);

// ---- Topology ------------------------------------------------------------------------------

// Face-face adjacency across edges: for face f, entry [f][i] is the face sharing edge
// (v_i, v_{i+1}), or -1 when the edge is a boundary edge or non-manifold. #F.
[[nodiscard]] std::vector<std::array<int, 3>> face_adjacency(const Mesh& mesh);

// Vertex one-rings (unique neighbouring vertex ids, sorted). #V.
[[nodiscard]] std::vector<std::vector<int>> vertex_neighbors(const Mesh& mesh);

// Connected components over shared edges: one id per face in [0, count), ordered by first face.
struct Components {
  std::vector<int> face_component;
  int count = 0;
};
[[nodiscard]] Components connected_components(const Mesh& mesh);

// ---- Validation and clean-up ---------------------------------------------------------------

struct MeshReport {
  int num_vertices = 0;
  int num_faces = 0;
  int degenerate_faces = 0;       // zero-area or repeated-index faces
  int boundary_edges = 0;         // edges used by one face
  int non_manifold_edges = 0;     // edges used by three or more faces
  int inconsistent_edges = 0;     // interior edges traversed in the same direction by both faces
  int components = 0;
  int non_finite_vertices = 0;
  double signed_volume = 0.0;
  [[nodiscard]] bool closed() const { return boundary_edges == 0; }
  [[nodiscard]] bool manifold() const { return non_manifold_edges == 0; }
  [[nodiscard]] bool oriented() const { return inconsistent_edges == 0; }
};
[[nodiscard]] MeshReport inspect_mesh(const Mesh& mesh);

// Removes faces with repeated indices or area below `min_area`; drops unreferenced vertices.
// Returns the number of faces removed.
int remove_degenerate_faces(Mesh& mesh, double min_area = 0.0);

// What a collapse must keep besides a closed manifold surface with no face turned over. The
// defaults ask nothing more (a tiny feature's edges, which must go whatever their faces look like).
struct CollapseLimits {
  double min_cos = -1.0;           // no face may turn by more than acos(min_cos) (-1: only not over)
  double max_edge = std::numeric_limits<double>::infinity();  // no edge longer than this is made (mesh units)
  double min_altitude_ratio = 0.0;  // no face comes out with its lowest altitude below this x its longest side (a sliver)
};

// Collapses every edge (p, q) for which `collapse(p, q)` holds and whose collapse keeps a closed
// manifold surface manifold, turns no face over and holds `limits`, moving q onto p; drops the two
// faces of each collapsed edge and the unreferenced vertices. Deterministic (face order). Returns
// the number of edges collapsed.
int collapse_edges(Mesh& mesh, const std::function<bool(const Vec3&, const Vec3&)>& collapse,
                   const CollapseLimits& limits = {});
// The same for the listed edges (vertex index pairs, either order) only.
int collapse_marked_edges(Mesh& mesh, std::vector<std::array<int, 2>> edges);

// Distance of the apex opposite the longest edge from that edge: how thin a cap is (0 for a
// degenerate triangle).
[[nodiscard]] double cap_altitude(const Vec3& a, const Vec3& b, const Vec3& c);
// Spacing of single-precision floats (as a binary STL stores them) at the mesh's largest
// coordinate, or at 1 if all are smaller.
[[nodiscard]] double float_spacing(const Mesh& mesh);

// Flips the longest edge of every cap: a face whose apex lies within `min_altitude` of the
// opposite edge, which any rounding of the coordinates (the floats of an STL) can turn over into
// its neighbours. The flip splits the neighbour across that edge at the apex instead, so the
// surface moves by at most the cap's altitude. Only flips that keep the surface manifold (the new
// edge does not exist yet), turn neither new face against the neighbour's normal and make no new
// cap are made. Deterministic (face order). With `only`, just the faces it marks are flipped.
// Returns the number of flips.
int flip_caps(Mesh& mesh, double min_altitude, const std::vector<char>* only = nullptr);

// Drops vertices no face references, renumbering faces.
void remove_unreferenced_vertices(Mesh& mesh);

// Merges vertices closer than `tolerance` (exact duplicates with 0). Returns vertices merged.
int weld_vertices(Mesh& mesh, double tolerance = 0.0);

// Keeps only the component with the largest surface area.
void keep_largest_component(Mesh& mesh);

// What keep_main_shell took away.
struct ShellCleanup {
  int loose = 0;               // closed shells of positive volume apart from the main one (pieces cut free)
  double loose_volume = 0.0;   // mm3
  int voids = 0;               // shells of negative volume (cavities inside, filled by dropping them)
  double void_volume = 0.0;    // mm3, as a positive number
};
// Keeps only the shell (component over shared edges) of largest positive signed volume of a
// closed, outward mesh: loose pieces fall away, voids are filled. A shell for which `also_keep`
// (when given) returns true stays as well, and is not counted.
ShellCleanup keep_main_shell(Mesh& mesh, const std::function<bool(const Mesh& shell)>& also_keep = {});

// Pairs of faces that cross (exact predicates; faces sharing a vertex or an edge cross only when
// they overlap beyond it); -1 when the faces do not make a manifold surface.
[[nodiscard]] long count_self_intersections(const Mesh& mesh);

// The outer envelope of a closed-enough surface as one outward solid: a narrow-band level set of
// `voxel` (mm) whose inside is what a flood from outside does not reach (self-crossings, overlapping
// shells and closed-off pockets become solid), meshed back at its zero level (OpenVDB).
[[nodiscard]] Mesh outer_envelope(const Mesh& mesh, double voxel);

// Reverses the orientation of every face.
void flip_orientation(Mesh& mesh);

// Reorients faces so that each component is consistently oriented (BFS over manifold edges).
// Returns false if some component is non-orientable.
bool orient_consistently(Mesh& mesh);

// Fills boundary holes with CGAL's triangulate-refine-fair (for --repair). Returns holes filled.
int fill_holes(Mesh& mesh);

// Options for turning an arbitrary loaded mesh into a valid closed solid.
struct ValidationOptions {
  bool repair = false;              // fill holes and fix orientation instead of rejecting (--repair)
  bool largest_component = false;   // keep the largest component instead of rejecting (--largest-component)
  double envelope_cells = 1000.0;   // --repair's outer envelope: voxels along the bounding-box diagonal (its voxel is diagonal / this)
};

// Validates `mesh` (loaded from `source`, used in messages) and cleans it in place: removes
// degenerate faces, flips a negatively oriented solid, and with the options repairs holes, keeps
// the largest component or replaces the mesh by its outer envelope. Warnings (one line each) are
// appended to `warnings`. Returns true when the mesh was replaced by its outer envelope.
// Throws InputError naming `source` for: no faces, non-finite coordinates, open boundary (unless
// repair), non-manifold edges (unless repair), inconsistent orientation (unless repair), several
// components (unless largest_component or repair), self-intersection (unless repair).
bool validate_solid(Mesh& mesh, const std::string& source, const ValidationOptions& options,
                    std::vector<std::string>& warnings);

}  // namespace rotomill
