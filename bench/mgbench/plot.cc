#include "bench/mgbench/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace mg::bench {

namespace {

const cv::Scalar kColours[] = {{200, 60, 30}, {30, 140, 30}, {30, 30, 200},
                               {0, 150, 220}, {160, 0, 160}, {120, 120, 0},
                               {90, 90, 90},  {0, 90, 255},  {255, 120, 150},
                               {40, 200, 200}};

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.4,
          cv::Scalar colour = {0, 0, 0}) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1,
              cv::LINE_AA);
}

std::string Short(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}

}  // namespace

Status WriteLinePlot(const std::vector<Curve>& curves, const std::string& title,
                     const std::string& x_label, const std::string& y_label,
                     const std::string& path) {
  double x0 = 0, x1 = 1e-9, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& c : curves)
    for (size_t i = 0; i < c.x.size(); ++i) {
      if (!(c.y[i] > 0) || !std::isfinite(c.y[i])) continue;
      x1 = std::max(x1, c.x[i]);
      y0 = std::min(y0, c.y[i]);
      y1 = std::max(y1, c.y[i]);
    }
  if (!std::isfinite(y0)) return OkStatus();  // nothing to draw
  double ly0 = std::floor(std::log10(y0) * 4) / 4,
         ly1 = std::ceil(std::log10(y1) * 4) / 4;
  if (ly1 - ly0 < 0.25) ly1 = ly0 + 0.25;
  const int w = 900, h = 540, left = 70, right = 230, top = 40, bottom = 50;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const int pw = w - left - right, ph = h - top - bottom;
  auto px = [&](double x) {
    return left + static_cast<int>((x - x0) / (x1 - x0) * pw);
  };
  auto py = [&](double y) {
    return top + static_cast<int>((ly1 - std::log10(y)) / (ly1 - ly0) * ph);
  };
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, {0, 0, 0});
  for (int k = 0; k <= 4; ++k) {
    const double ly = ly0 + (ly1 - ly0) * k / 4;
    const int y = py(std::pow(10, ly));
    cv::line(img, {left, y}, {left + pw, y}, {225, 225, 225});
    Text(img, Short(std::pow(10, ly)), {5, y + 4});
    const double x = x0 + (x1 - x0) * k / 4;
    Text(img, Short(x), {px(x) - 10, top + ph + 18});
  }
  Text(img, title, {left, 25}, 0.55);
  Text(img, x_label, {left + pw / 2 - 30, h - 10});
  Text(img, y_label + " (log)", {left + 5, top + 15});
  for (size_t c = 0; c < curves.size(); ++c) {
    const cv::Scalar colour = kColours[c % std::size(kColours)];
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < curves[c].x.size(); ++i)
      if (curves[c].y[i] > 0 && std::isfinite(curves[c].y[i]))
        pts.push_back({px(curves[c].x[i]), py(curves[c].y[i])});
    if (!pts.empty()) cv::polylines(img, pts, false, colour, 2, cv::LINE_AA);
    const int ly = top + 10 + 18 * static_cast<int>(c);
    cv::line(img, {left + pw + 10, ly - 4}, {left + pw + 30, ly - 4}, colour,
             2);
    Text(img, curves[c].label, {left + pw + 35, ly});
  }
  try {
    if (!cv::imwrite(path, img)) return InternalError("cannot write " + path);
  } catch (const cv::Exception& e) {
    return InternalError("cannot write " + path + ": " + e.what());
  }
  return OkStatus();
}

Status WriteErrorPlots(const std::vector<RunRecord>& runs,
                       const std::string& dir) {
  const std::string plots = dir + "/plots";
  std::filesystem::create_directories(plots);
  std::map<std::string, std::vector<Curve>> by_scene, by_config;
  for (const auto& r : runs) {
    Curve c;
    for (const auto& p : r.points) {
      c.x.push_back(p.seconds);
      c.y.push_back(p.errors.heldout_rmse);
    }
    c.label = r.config;
    by_scene[r.scene].push_back(c);
    c.label = r.scene;
    by_config[r.config].push_back(c);
  }
  for (const auto& [scene, curves] : by_scene)
    MG_RETURN_IF_ERROR(WriteLinePlot(curves, "held-out RMSE, scene " + scene,
                                     "seconds", "RMSE",
                                     plots + "/scene-" + scene + ".png"));
  for (const auto& [config, curves] : by_config)
    MG_RETURN_IF_ERROR(WriteLinePlot(curves, "held-out RMSE, config " + config,
                                     "seconds", "RMSE",
                                     plots + "/config-" + config + ".png"));
  return OkStatus();
}

}  // namespace mg::bench
