// SPDX-License-Identifier: GPL-3.0-or-later
// Module "report": write_report, the one entry point (report.h).
#include "rotomill/report.h"

#include "report/html.h"
#include "report/images.h"
#include "report/plan_files.h"
#include "report/png.h"

#include "rotomill/errors.h"
#include "rotomill/io.h"

#include <tbb/parallel_for.h>

#include <fstream>

namespace rotomill {

ReportSummary write_report(const std::filesystem::path& dir, const ReportOptions& options, const ReportSources& sources) {
  if (options.image_width < 16 || options.image_height < 16 || options.supersampling < 1 || options.supersampling > 8)
    throw InputError("report: picture size " + std::to_string(options.image_width) + "x" +
                     std::to_string(options.image_height) + " or supersampling " + std::to_string(options.supersampling) +
                     " out of range");
  const report_internal::ReportPlan plan = report_internal::read_report_plan(dir, options, sources);
  const OutputBatch batch;  // an interrupt waits until the pictures and the page are in place
  ReportSummary summary;
  summary.notes = plan.notes;
  std::vector<std::string> names;
  if (options.images) {
    const auto pictures = report_internal::render_pictures(plan, options);
    std::vector<std::string> files(pictures.size());
    tbb::parallel_for(std::size_t{0}, pictures.size(), [&](std::size_t i) { files[i] = report_internal::encode_png(pictures[i].second); });
    write_directory_atomically(dir / "images", [&](const std::filesystem::path& tmp) {
      for (std::size_t i = 0; i < pictures.size(); ++i) {
        const std::string& name = pictures[i].first;
        const std::string& bytes = files[i];
        std::ofstream out(tmp / name, std::ios::binary);
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        if (!out) throw IoError((dir / "images" / name).string() + ": cannot write");
      }
    });
    for (const auto& picture : pictures) {
      names.push_back(picture.first);
      summary.images.push_back(dir / "images" / picture.first);
    }
  }
  if (options.html) {
    const std::string page = report_internal::build_page(plan, options, names);
    summary.html = dir / "report.html";
    write_file_atomically(summary.html, [&](std::ostream& out) { out << page; });
    summary.html_bytes = page.size();
  }
  return summary;
}

}  // namespace rotomill
