// SPDX-License-Identifier: GPL-3.0-or-later
// Module "report": which pictures are drawn, from where.
#include "report/images.h"

#include "report/raster.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdio>
#include <functional>

namespace rotomill::report_internal {
namespace {

constexpr Rgb background{250, 250, 248};
constexpr Rgb axis_color{40, 40, 40};
constexpr Rgb part_color{214, 190, 150};  // light wood

// The view of the machine at A = a: the tool's side direction (0, sin a, cos a) towards the eye,
// the rotary axis across the picture from left to right.
View side_view(double a_deg) {
  const double a = a_deg * M_PI / 180.0;
  const Vec3 toward(0.0, std::sin(a), std::cos(a));
  return {toward, toward.cross(Vec3::UnitX())};
}

// Three-quarter view from above and in front, for solids in their step frame (tool from +Z).
View oblique_view() { return {Vec3(0.25, -0.55, 0.8).normalized(), Vec3::UnitZ()}; }

struct Job {
  std::string name;
  std::function<Image()> draw;
};

}  // namespace

std::vector<std::pair<std::string, Image>> render_pictures(const ReportPlan& plan, const ReportOptions& options) {
  const int w = options.image_width, h = options.image_height, ss = options.supersampling;
  const SegmentedModel& seg = plan.segmentation;
  const double stock_length = plan.plan["stock"].value("length", 100.0);
  std::vector<Job> jobs;

  const BoundingBox part_box = bounds_of({&seg.mesh});
  const auto segmentation_picture = [&, part_box](const View& view, bool axis) {
    Canvas canvas(w, h, ss, part_box, view, background);
    canvas.draw_mesh(seg.mesh, seg.colors, {});
    if (axis)
      canvas.draw_line(Vec3(-0.5 * stock_length, 0, 0), Vec3(0.5 * stock_length, 0, 0), axis_color, 2.0);
    return canvas.resolve();
  };
  for (int a : {0, 90, 180, 270})
    jobs.push_back({"segmentation_A" + std::to_string(a) + ".png", [=] { return segmentation_picture(side_view(a), true); }});
  jobs.push_back({"segmentation_top.png", [=] { return segmentation_picture({Vec3::UnitX(), Vec3::UnitZ()}, false); }});
  jobs.push_back({"segmentation_bottom.png", [=] { return segmentation_picture({-Vec3::UnitX(), Vec3::UnitZ()}, false); }});

  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const StepMeshes& step = plan.steps[i];
    jobs.push_back({"step_" + step.name + ".png", [&plan, &step, i, w, h, ss] {
                      // The target as the tool sees it, framed with the stock it is cut from.
                      const Mesh stock = stock_of(plan.steps, i);
                      const BoundingBox box = bounds_of({stock.empty() ? &step.target : &stock});
                      Canvas canvas(w, h, ss, box, oblique_view(), background);
                      canvas.draw_mesh(step.target, {}, {}, part_color);
                      return canvas.resolve();
                    }});
  }
  // The final part: the last step's target that is not the mold, back in the machine frame.
  for (auto it = plan.steps.rbegin(); it != plan.steps.rend(); ++it) {
    if (it->kind == "mold") continue;
    const StepMeshes* last = &*it;
    jobs.push_back({"final.png", [last, w, h, ss] {
                      const Mesh part = to_machine_frame(last->target, last->machine_to_step);
                      Canvas canvas(w, h, ss, bounds_of({&part}), {Vec3(0.0, -0.6, 0.8).normalized(), Vec3::UnitZ()},
                                    background);
                      canvas.draw_mesh(part, {}, {}, part_color);
                      return canvas.resolve();
                    }});
    break;
  }
  if (plan.deviation) {
    const DeviationModel* d = &*plan.deviation;
    for (int a : {0, 180})
      jobs.push_back({"deviation_A" + std::to_string(a) + ".png", [d, a, w, h, ss] {
                        Canvas canvas(w, h, ss, bounds_of({&d->mesh}), side_view(a), background);
                        canvas.draw_mesh(d->mesh, {}, d->colors);
                        return canvas.resolve();
                      }});
  }

  std::vector<std::pair<std::string, Image>> out(jobs.size());
  tbb::parallel_for(std::size_t{0}, jobs.size(), [&](std::size_t i) { out[i] = {jobs[i].name, jobs[i].draw()}; });
  return out;
}

}  // namespace rotomill::report_internal
