#include "core/io/loss_plot.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace mg {

namespace {
const cv::Scalar kPalette[] = {{200, 80, 30}, {40, 40, 200}, {30, 150, 30},
                               {150, 30, 150}, {0, 140, 200}, {90, 90, 90}};
}  // namespace

Status WriteLossPlot(const std::vector<LossRecord>& history,
                     const std::string& path) {
  const int width = 800, height = 480, margin = 50;
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  // One curve per (stage, start, resolution), x = step index within it.
  std::map<std::string, std::vector<double>> curves;
  for (const auto& r : history) {
    if (!(r.total > 0) || !std::isfinite(r.total)) continue;
    curves[r.stage + "/" + r.start + "/" + std::to_string(r.resolution)]
        .push_back(std::log10(r.total));
  }
  double lo = 1e300, hi = -1e300;
  size_t longest = 1;
  for (const auto& [name, ys] : curves) {
    for (double y : ys) lo = std::min(lo, y), hi = std::max(hi, y);
    longest = std::max(longest, ys.size());
  }
  if (curves.empty()) lo = 0, hi = 1;
  if (hi - lo < 1e-9) hi = lo + 1;
  cv::rectangle(canvas, {margin, margin / 2},
                {width - margin / 2, height - margin}, {0, 0, 0});
  int c = 0;
  for (const auto& [name, ys] : curves) {
    const cv::Scalar color = kPalette[c % 6];
    for (size_t i = 1; i < ys.size(); ++i) {
      auto pt = [&](size_t k) {
        double x = margin + (width - 1.5 * margin) * k / double(longest);
        double y = height - margin -
                   (height - 1.5 * margin) * (ys[k] - lo) / (hi - lo);
        return cv::Point(int(x), int(y));
      };
      cv::line(canvas, pt(i - 1), pt(i), color, 1, cv::LINE_AA);
    }
    cv::putText(canvas, name, {margin + 10, margin + 16 * (c + 1)},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, color, 1, cv::LINE_AA);
    ++c;
  }
  char label[64];
  std::snprintf(label, sizeof(label), "log10 total loss [%.2f, %.2f]", lo, hi);
  cv::putText(canvas, label, {margin, height - 15}, cv::FONT_HERSHEY_SIMPLEX,
              0.5, {0, 0, 0}, 1, cv::LINE_AA);
  try {
    if (!cv::imwrite(path, canvas))
      return InternalError("cannot write loss plot " + path);
  } catch (const cv::Exception& e) {
    return InternalError("cannot write loss plot " + path + ": " + e.what());
  }
  return OkStatus();
}

}  // namespace mg
