// SPDX-License-Identifier: GPL-3.0-or-later
// Clean-up and validation of loaded meshes into closed, outward-oriented solids.
#include "rotomill/errors.h"
#include "rotomill/mesh.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace rotomill {

void remove_unreferenced_vertices(Mesh& mesh) {
  std::vector<int> remap(mesh.vertices.size(), -1);
  std::vector<Vec3> kept;
  kept.reserve(mesh.vertices.size());
  for (Face& t : mesh.faces)
    for (int& v : t) {
      if (remap[v] < 0) {
        remap[v] = static_cast<int>(kept.size());
        kept.push_back(mesh.vertices[v]);
      }
      v = remap[v];
    }
  mesh.vertices = std::move(kept);
}

int remove_degenerate_faces(Mesh& mesh, double min_area) {
  const std::vector<double> areas = face_areas(mesh);
  std::vector<Face> kept;
  kept.reserve(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& t = mesh.faces[f];
    const bool repeated = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    if (!repeated && areas[f] > min_area) kept.push_back(t);
  }
  const int removed = static_cast<int>(mesh.faces.size() - kept.size());
  mesh.faces = std::move(kept);
  if (removed > 0) remove_unreferenced_vertices(mesh);
  return removed;
}

int weld_vertices(Mesh& mesh, double tolerance) {
  // Sort vertex ids lexicographically by (quantised) position; equal keys merge.
  const double cell = tolerance > 0.0 ? tolerance : 0.0;
  auto key = [&](const Vec3& p) -> std::array<double, 3> {
    if (cell == 0.0) return {p.x(), p.y(), p.z()};
    return {std::floor(p.x() / cell), std::floor(p.y() / cell), std::floor(p.z() / cell)};
  };
  std::vector<int> order(mesh.vertices.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const auto ka = key(mesh.vertices[a]), kb = key(mesh.vertices[b]);
    return ka != kb ? ka < kb : a < b;
  });
  std::vector<int> remap(mesh.vertices.size());
  int merged = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (i > 0 && key(mesh.vertices[order[i]]) == key(mesh.vertices[order[i - 1]])) {
      remap[order[i]] = remap[order[i - 1]];
      ++merged;
    } else {
      remap[order[i]] = order[i];
    }
  }
  if (merged == 0) return 0;
  for (Face& t : mesh.faces)
    for (int& v : t) v = remap[v];
  remove_unreferenced_vertices(mesh);
  return merged;
}

void keep_largest_component(Mesh& mesh) {
  const Components components = connected_components(mesh);
  if (components.count <= 1) return;
  const std::vector<double> areas = face_areas(mesh);
  std::vector<double> component_area(components.count, 0.0);
  for (int f = 0; f < mesh.num_faces(); ++f) component_area[components.face_component[f]] += areas[f];
  const int largest = static_cast<int>(std::max_element(component_area.begin(), component_area.end()) -
                                       component_area.begin());
  std::vector<Face> kept;
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (components.face_component[f] == largest) kept.push_back(mesh.faces[f]);
  mesh.faces = std::move(kept);
  remove_unreferenced_vertices(mesh);
}

ShellCleanup keep_main_shell(Mesh& mesh, const std::function<bool(const Mesh& shell)>& also_keep) {
  ShellCleanup cleanup;
  const Components components = connected_components(mesh);
  if (components.count <= 1) return cleanup;
  // Signed volume of each shell: the divergence theorem over its faces, about the mesh's first
  // vertex (closer than the origin, less cancellation).
  const Vec3 origin = mesh.vertices.empty() ? Vec3::Zero() : mesh.vertices.front();
  std::vector<double> volume(components.count, 0.0);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Face& t = mesh.faces[f];
    const Vec3 a = mesh.vertices[t[0]] - origin, b = mesh.vertices[t[1]] - origin, c = mesh.vertices[t[2]] - origin;
    volume[components.face_component[f]] += a.dot(b.cross(c)) / 6.0;
  }
  const int main = static_cast<int>(std::max_element(volume.begin(), volume.end()) - volume.begin());
  std::vector<char> keep(components.count, 0);
  keep[main] = 1;
  if (also_keep) {
    std::vector<Mesh> shells(components.count);
    for (int f = 0; f < mesh.num_faces(); ++f) {
      Mesh& shell = shells[components.face_component[f]];
      Face t = mesh.faces[f];
      for (int& v : t) {
        shell.vertices.push_back(mesh.vertices[v]);
        v = shell.num_vertices() - 1;
      }
      shell.faces.push_back(t);
    }
    for (int c = 0; c < components.count; ++c)
      if (c != main && also_keep(shells[c])) keep[c] = 1;
  }
  for (int c = 0; c < components.count; ++c) {
    if (keep[c]) continue;
    if (volume[c] > 0.0) {
      ++cleanup.loose;
      cleanup.loose_volume += volume[c];
    } else {
      ++cleanup.voids;
      cleanup.void_volume -= volume[c];
    }
  }
  std::vector<Face> kept;
  kept.reserve(mesh.faces.size());
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (keep[components.face_component[f]]) kept.push_back(mesh.faces[f]);
  mesh.faces = std::move(kept);
  remove_unreferenced_vertices(mesh);
  return cleanup;
}

void flip_orientation(Mesh& mesh) {
  for (Face& t : mesh.faces) std::swap(t[1], t[2]);
}

bool validate_solid(Mesh& mesh, const std::string& source, const ValidationOptions& options,
                    std::vector<std::string>& warnings) {
  bool enveloped = false;
  auto fail = [&](const std::string& what) { throw InputError(source + ": " + what); };
  if (mesh.faces.empty()) fail("mesh has no faces");
  for (const Vec3& p : mesh.vertices)
    if (!p.allFinite()) fail("mesh has non-finite (NaN or Inf) vertex coordinates");

  // Degenerate faces carry no surface; scale the threshold by the model size so that it is unit-free.
  const double diagonal = bounding_box(mesh).diagonal();
  if (!(diagonal > 0.0)) fail("mesh has zero extent");
  const int degenerate = remove_degenerate_faces(mesh, 1e-14 * diagonal * diagonal);
  if (degenerate > 0)
    warnings.push_back(source + ": removed " + std::to_string(degenerate) + " degenerate face(s)");
  if (mesh.faces.empty()) fail("mesh has only degenerate faces");

  // --repair's last resort: the outer envelope of the solid, whatever the surface does inside.
  const auto replace_by_envelope = [&](const std::string& why) {
    // Fine enough for the detail (a thousandth of the diagonal), coarse enough that the envelope
    // has about as many faces as the input (twice, at least 50,000): a level-set surface has about
    // two triangles per voxel face it crosses.
    const double budget = std::max(2.0 * mesh.num_faces(), 50000.0);
    const double voxel = std::max(diagonal / options.envelope_cells, std::sqrt(2.0 * surface_area(mesh) / budget));
    Mesh envelope = outer_envelope(mesh, voxel);
    const ShellCleanup dropped = keep_main_shell(envelope);
    if (envelope.faces.empty()) fail(why + ", and its outer envelope is empty");
    std::ostringstream line;
    line.precision(3);
    line << source << ": " << why << "; replaced by the outer envelope of its solid (--repair: level set of "
         << voxel << " voxels, within about " << 0.5 * std::sqrt(3.0) * voxel << " of the surface it keeps; "
         << envelope.num_faces() << " faces";
    if (dropped.loose > 0) line << "; " << dropped.loose << " separate piece(s) dropped, " << dropped.loose_volume << " in all";
    line << ")";
    warnings.push_back(line.str());
    mesh = std::move(envelope);
    enveloped = true;
  };
  MeshReport report = inspect_mesh(mesh);
  if (report.components > 1 && options.repair && !options.largest_component) {
    replace_by_envelope("mesh has " + std::to_string(report.components) + " separate components");
    report = inspect_mesh(mesh);
  }
  if (!report.manifold() && options.repair) {
    replace_by_envelope("mesh has " + std::to_string(report.non_manifold_edges) + " non-manifold edge(s)");
    report = inspect_mesh(mesh);
  }
  if (report.components > 1) {
    if (!options.largest_component)
      fail("mesh has " + std::to_string(report.components) +
           " separate components (use --largest-component to keep the largest)");
    keep_largest_component(mesh);
    warnings.push_back(source + ": kept the largest of " + std::to_string(report.components) + " components");
    report = inspect_mesh(mesh);
  }
  if (!report.manifold())
    fail("mesh has " + std::to_string(report.non_manifold_edges) + " non-manifold edge(s) (shared by 3+ faces)");
  if (!report.oriented()) {
    if (!options.repair)
      fail("mesh has inconsistent face orientation on " + std::to_string(report.inconsistent_edges) +
           " edge(s) (use --repair to reorient)");
    if (!orient_consistently(mesh)) fail("mesh is not orientable");
    warnings.push_back(source + ": reoriented faces consistently");
    report = inspect_mesh(mesh);
  }
  if (!report.closed()) {
    if (!options.repair)
      fail("mesh is open: " + std::to_string(report.boundary_edges) +
           " boundary edge(s) (use --repair to fill holes)");
    const int holes = fill_holes(mesh);
    report = inspect_mesh(mesh);
    if (!report.closed())
      fail("mesh is open and hole filling failed: " + std::to_string(report.boundary_edges) +
           " boundary edge(s) remain");
    warnings.push_back(source + ": filled " + std::to_string(holes) + " hole(s) (--repair)");
  }
  // A closed surface that encloses (almost) nothing is no solid: two coincident sheets, a flat fold.
  if (std::abs(report.signed_volume) <= 1e-9 * diagonal * diagonal * diagonal)
    fail("mesh encloses no volume (a flat or doubled surface, not a solid)");
  if (report.signed_volume < 0.0) {
    flip_orientation(mesh);
    warnings.push_back(source + ": normals pointed inwards (negative volume); flipped all faces");
  }
  // A surface crossing itself bounds no solid a planner can use: found here (exact predicates),
  // not by a Boolean of the fabrication after the whole segmentation.
  const long crossings = count_self_intersections(mesh);
  if (crossings > 0) {
    const std::string why = "mesh intersects itself: " + std::to_string(crossings) + " pair(s) of faces cross";
    if (!options.repair) fail(why + " (use --repair to replace it with the outer envelope of its solid)");
    replace_by_envelope(why);
    report = inspect_mesh(mesh);
    if (!report.closed() || !report.manifold() || count_self_intersections(mesh) != 0)
      fail(why + ", and its outer envelope is not a clean solid");
  }
  return enveloped;
}

}  // namespace rotomill
