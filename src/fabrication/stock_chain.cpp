// SPDX-License-Identifier: GPL-3.0-or-later
// The stock chain (paper 3.5.3): result_i = stock_i ∩ (part ∪ K_i) with K_i = {z <= H_i}; since the
// part lies in the stock this is part ∪ E_i with E_i = stock ∩ K_0 ∩ ... ∩ K_i. The E_i chain never
// meets the part's own faces (coplanar overlaps would make corefinement crawl), and the unions with
// the part are independent: each starts as soon as its E_i is ready, on the other cores, while the
// chain (sequential) goes on. They share a cache of corefined clusters (booleans.h): E_i keeps
// E_(i-1)'s crossings of the part over the charts milled before, which a union need not corefine
// again.
#include "fabrication/stock_chain.h"

#include "fabrication/booleans.h"
#include "rotomill/errors.h"
#include "rotomill/fabrication.h"

#include <tbb/task_group.h>

#include <atomic>
#include <chrono>
#include <optional>

namespace rotomill::fabrication_internal {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Rounded chain: exact predicates, points rounded once per Boolean. Each E_i is checked to be a
// valid solid (closed, manifold, outward, free of self-intersections) before anything takes it,
// on the union's core, while the chain goes on with it speculatively. Returns nothing when a check
// or a Boolean failed (a solid the rounding broke can make the next Boolean fail): the exact chain
// then decides.
std::optional<StockChain> rounded_chain(const Mesh& stock, std::size_t n, const RemovalSolids& solid, const Mesh& part,
                                        bool local, const std::function<std::string(std::size_t, const char*)>& what,
                                        Progress* progress, const ResultReady& ready) {
  const auto start = Clock::now();
  StockChain out;
  out.results.resize(n);
  out.cut_free.resize(n);
  std::vector<Mesh> envelope(n);
  std::vector<std::vector<Vec3>> mended(n);
  std::atomic<bool> broke{false};
  const PartContact contact(part);
  // The unions share their corefined clusters: most of one union's are the one before's.
  CorefinementCache clusters;
  // Each union task takes the oldest E_i not yet taken, whichever thread runs it: the thread that
  // finishes the chain would otherwise take the newest first (its own tasks come last in, first
  // out) and leave an older, larger union for last, on the other core.
  std::atomic<std::size_t> next_union{0};
  tbb::task_group unions;
  try {
    Mesh current = stock;
    for (std::size_t i = 0; i < n && !broke; ++i) {
      current = rounded_intersection(current, solid(i), what(i, "stock with the removal region"), &mended[i], local);
      // a piece of it apart from the main body that meets the part stays on it (the union joins
      // them); the others are cut free
      out.cut_free[i] = keep_main_shell(current, [&](const Mesh& piece) { return contact.meets(piece); });
      envelope[i] = current;
      if (progress) progress->advance();
      unions.run([&] {
        const std::size_t i = next_union.fetch_add(1);
        if (!broke && !is_valid_after_rounding(envelope[i], mended[i])) broke = true;
        if (!broke) out.results[i] = rounded_union(envelope[i], part, what(i, "part with the remaining stock"), nullptr, local, &clusters);
        envelope[i] = Mesh{};
        if (progress) progress->advance();
        if (!broke && ready) ready(i, out.results[i]);
      });
    }
  } catch (const Error&) {
    broke = true;
  } catch (...) {
    unions.wait();  // no task may outlive the data it uses
    throw;
  }
  out.chain_seconds = seconds_since(start);
  try {
    unions.wait();
  } catch (const Error&) {
    broke = true;
  }
  if (broke) return std::nullopt;
  out.union_tail_seconds = seconds_since(start) - out.chain_seconds;
  return out;
}

// The same on exact coordinates (the exact-constructions kernel), rounded once per result.
StockChain exact_chain(const Mesh& stock, std::size_t n, const RemovalSolids& solid, const Mesh& part,
                       const std::function<std::string(std::size_t, const char*)>& what, Progress* progress,
                       const ResultReady& ready) {
  const auto start = Clock::now();
  StockChain out;
  out.exact = true;
  out.results.resize(n);
  out.cut_free.resize(n);
  std::vector<ExactSolid> envelope(n);
  const ExactSolid exact_part(part, "fabrication: the part");
  std::atomic<std::size_t> next_union{0};  // oldest first, as in the rounded chain
  tbb::task_group unions;
  try {
    ExactSolid current(stock, "stock");
    for (std::size_t i = 0; i < n; ++i) {
      current = ExactSolid::intersect(std::move(current), ExactSolid(solid(i), what(i, "removal region")),
                                      what(i, "stock with the removal region"));
      envelope[i] = current;
      if (progress) progress->advance();
      unions.run([&] {
        const std::size_t i = next_union.fetch_add(1);
        out.results[i] = ExactSolid::unite(std::move(envelope[i]), exact_part, what(i, "part with the remaining stock")).to_mesh();
        if (progress) progress->advance();
        if (ready) ready(i, out.results[i]);
      });
    }
  } catch (...) {
    unions.wait();
    throw;
  }
  out.chain_seconds = seconds_since(start);
  unions.wait();
  out.union_tail_seconds = seconds_since(start) - out.chain_seconds;
  return out;
}

}  // namespace

StockChain stock_chain(const Mesh& stock, std::size_t count, const RemovalSolids& removal_solid, const Mesh& part,
                       bool exact_only, bool local_booleans,
                       const std::function<std::string(std::size_t, const char*)>& what, Progress* progress,
                       const ResultReady& ready) {
  if (!exact_only) {
    if (std::optional<StockChain> rounded = rounded_chain(stock, count, removal_solid, part, local_booleans, what, progress, ready))
      return *std::move(rounded);
  }
  return exact_chain(stock, count, removal_solid, part, what, progress, ready);
}

}  // namespace rotomill::fabrication_internal
