#include "core/io/registration/frame_geometry.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cstdlib>

namespace mg {
namespace {

constexpr double kCellUnits = 0.25;  // tag36h11: 8 cells span the black side
constexpr int kTagCells = 10;        // incl. the white outer ring of cells

// [out, cells] overlap of output pixels with cells along one axis, as a
// fraction of the pixel: out_lo + k / px_per_unit is the edge of pixel k.
cv::Mat OverlapMatrix(int out_count, double out_lo, double px_per_unit,
                      int cell_count, double cell_lo) {
  cv::Mat w(out_count, cell_count, CV_32F, cv::Scalar(0));
  const double pixel = 1.0 / px_per_unit;
  for (int p = 0; p < out_count; ++p) {
    const double p_lo = out_lo + p * pixel, p_hi = p_lo + pixel;
    const int c_first = std::max(0, int((p_lo - cell_lo) / kCellUnits) - 1);
    const int c_last =
        std::min(cell_count - 1, int((p_hi - cell_lo) / kCellUnits) + 1);
    for (int c = c_first; c <= c_last; ++c) {
      const double c_lo = cell_lo + c * kCellUnits;
      const double overlap =
          std::min(p_hi, c_lo + kCellUnits) - std::max(p_lo, c_lo);
      if (overlap > 0) w.at<float>(p, c) = float(overlap / pixel);
    }
  }
  return w;
}

// Area-samples a white-padded cell image (CV_32F in [0,1], cell (0,0) with
// its top-left at (left, top) in "x right / v = -y down" units).
cv::Mat SampleCells(const cv::Mat& cells, double cells_left, double cells_top,
                    double out_left, double out_top, double px_per_unit,
                    int out_w, int out_h) {
  const cv::Mat wx = OverlapMatrix(out_w, out_left, px_per_unit, cells.cols,
                                   cells_left);  // [W, Cx]
  const cv::Mat wy = OverlapMatrix(out_h, out_top, px_per_unit, cells.rows,
                                   cells_top);  // [H, Cy]
  cv::Mat sx, sy;
  cv::reduce(wx, sx, 1, cv::REDUCE_SUM);  // [W, 1] covered fraction
  cv::reduce(wy, sy, 1, cv::REDUCE_SUM);  // [H, 1]
  cv::Mat covered = sy * sx.t();          // [H, W]
  cv::Mat out = wy * cells * wx.t() + (1.0 - covered);
  return out;
}

}  // namespace

cv::Point2d FrameTagCentreUnits(int id) {
  const double p = kFrameTagPitchUnits;
  if (id <= 4) return {-2 * p + id * p, 2 * p};         // top, left->right
  if (id <= 8) return {2 * p, 2 * p - (id - 4) * p};    // right, downward
  if (id <= 12) return {2 * p - (id - 8) * p, -2 * p};  // bottom, r->l
  return {-2 * p, -2 * p + (id - 12) * p};              // left, upward
}

std::array<cv::Point2d, 4> FrameTagCornersUnits(int id) {
  const cv::Point2d c = FrameTagCentreUnits(id);
  const double h = kFrameTagSideUnits / 2;
  return {cv::Point2d(c.x - h, c.y + h), cv::Point2d(c.x + h, c.y + h),
          cv::Point2d(c.x + h, c.y - h), cv::Point2d(c.x - h, c.y - h)};
}

cv::Mat Tag36h11Cells(int id) {
  apriltag_family_t* family = tag36h11_create();
  image_u8_t* image = apriltag_to_image(family, id);
  cv::Mat cells(image->height, image->width, CV_8U);
  for (int r = 0; r < image->height; ++r) {
    for (int c = 0; c < image->width; ++c) {
      cells.at<uint8_t>(r, c) = image->buf[r * image->stride + c];
    }
  }
  // image_u8_destroy lives in libapriltag-utils, which apriltag.pc does not
  // link; the image is two calloc'd blocks.
  free(image->buf);
  free(image);
  tag36h11_destroy(family);
  return cells;
}

cv::Mat RenderFramePrint(double px_per_unit, int first_id) {
  const int cells_per_side = int(kFrameSheetUnits / kCellUnits + 0.5);
  cv::Mat cells(cells_per_side, cells_per_side, CV_32F, cv::Scalar(1));
  for (int id = 0; id < kFrameTagCount; ++id) {
    const cv::Point2d c = FrameTagCentreUnits(id);
    const double half = kTagCells * kCellUnits / 2;
    const int col0 =
        int((c.x - half + kFrameSheetUnits / 2) / kCellUnits + 0.5);
    const int row0 =
        int((-c.y - half + kFrameSheetUnits / 2) / kCellUnits + 0.5);
    cv::Mat tag;
    Tag36h11Cells(first_id + id).convertTo(tag, CV_32F, 1.0 / 255);
    tag.copyTo(cells(cv::Rect(col0, row0, kTagCells, kTagCells)));
  }
  const int side = int(kFrameSheetUnits * px_per_unit + 0.5);
  const double lo = -kFrameSheetUnits / 2;
  cv::Mat sampled = SampleCells(cells, lo, lo, lo, lo, px_per_unit, side, side);
  cv::Mat print;
  sampled.convertTo(print, CV_8U, 255.0);
  return print;
}

cv::Mat RenderTagPatch(int id, double patch_units, double px_per_unit) {
  cv::Mat tag;
  Tag36h11Cells(id).convertTo(tag, CV_32F, 1.0 / 255);
  const double half_tag = kTagCells * kCellUnits / 2;
  const int side = int(patch_units * px_per_unit + 0.5);
  // Centred patch: its edges at -side/2 pixels around the tag centre.
  const double half_patch = 0.5 * side / px_per_unit;
  return SampleCells(tag, -half_tag, -half_tag, -half_patch, -half_patch,
                     px_per_unit, side, side);
}

}  // namespace mg
