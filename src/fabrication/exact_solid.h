// Private to the fabrication stage: solids with exact (rational) vertex coordinates, so that a
// chain of Booleans never rounds an intersection point between two operations. Rounding to
// doubles happens once, when a result leaves the chain.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rotomill/types.h"

#include <memory>
#include <string>

namespace rotomill::fabrication_internal {

class ExactSolid {
 public:
  ExactSolid();
  // Throws Error naming `what` when `mesh` is not a closed manifold surface.
  ExactSolid(const Mesh& mesh, const std::string& what);
  ExactSolid(const ExactSolid& other);
  ExactSolid& operator=(const ExactSolid& other);
  ExactSolid(ExactSolid&&) noexcept;
  ExactSolid& operator=(ExactSolid&&) noexcept;
  ~ExactSolid();

  // The solid with its coordinates rounded to doubles.
  [[nodiscard]] Mesh to_mesh() const;
  [[nodiscard]] int num_faces() const;

  // Exact Booleans (CGAL corefinement on the exact kernel); Error naming `what` on failure. The
  // operands are consumed (corefinement refines them): move in what is no longer needed.
  [[nodiscard]] static ExactSolid unite(ExactSolid a, ExactSolid b, const std::string& what);
  [[nodiscard]] static ExactSolid intersect(ExactSolid a, ExactSolid b, const std::string& what);
  [[nodiscard]] static ExactSolid subtract(ExactSolid a, ExactSolid b, const std::string& what);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rotomill::fabrication_internal
