// The paper capture frame of shared/reference/capture-frame.md: 16 tag36h11
// markers (ids 0..15) on the ring of a 5 x 5 grid, in "frame units"
// (1 unit = size / 18 cm). World frame: origin at the sheet centre, x right,
// y up (towards the row with the letter "A"), z towards the camera.
#pragma once

#include <array>
#include <opencv2/core.hpp>

namespace mg {

inline constexpr int kFrameTagCount = 16;
inline constexpr double kFrameTagSideUnits = 2.0;
inline constexpr double kFrameTagPitchUnits = 4.0;
inline constexpr double kFrameExtentUnits = 18.0;     // outer edges of the ring
inline constexpr double kFrameCutoutHalfUnits = 6.0;  // the empty centre
inline constexpr double kFrameSheetUnits = 22.0;  // print incl. white margin

// Centre of tag `id` (0..15) in frame units: clockwise from the top-left.
cv::Point2d FrameTagCentreUnits(int id);

// The tag's black-square corners in frame units, in a fixed geometric order:
// top-left, top-right, bottom-right, bottom-left (as seen with y up).
std::array<cv::Point2d, 4> FrameTagCornersUnits(int id);

// The 10 x 10 cell image of tag36h11 tag `id` (white outer cells, black
// border, 6 x 6 data bits), row 0 at the top; 0 = black, 255 = white.
cv::Mat Tag36h11Cells(int id);

// The printable frame at `px_per_unit` (white sheet of 22 units, tags on the
// ring, centre left white; the "A" label and cut line are not drawn), CV_8U.
// Pixel edges are area-sampled so non-integer scales stay exact. Ring
// position k carries tag first_id + k (another frame when first_id != 0).
cv::Mat RenderFramePrint(double px_per_unit, int first_id = 0);

// Area-sampled rendering of one tag's cells onto a square patch of side
// `patch_units` centred on the tag, at `px_per_unit`, CV_32F in [0,1].
cv::Mat RenderTagPatch(int id, double patch_units, double px_per_unit);

}  // namespace mg
