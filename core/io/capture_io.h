// Capture folders: the text-file format of shared/captures (NN.png,
// camera_pos.txt, light_pos.txt, image_size.txt, light_power.txt) and the
// public capture JSON (docs/model-format.md §6.3).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/engine/capture.h"
#include "core/engine/status.h"

namespace mg {

struct CaptureLoadOptions {
  bool load_images = true;  // false: calibration files only (mgrender)
};

// Loads and validates a capture folder (or a capture JSON file). Every
// inconsistency is an INVALID_ARGUMENT naming the file and field.
StatusOr<Capture> LoadCapture(const std::string& path,
                              const CaptureLoadOptions& options = {});

// Calibration files only; expected_views < 0 accepts any count.
StatusOr<Lighting> LoadLighting(const std::string& dir,
                                int64_t expected_views = -1);

// The view number of a text-format photo name ("07.png" -> 7; .png, .jpg,
// .jpeg, and .heic/.heif, which the decoder refuses with a message); empty
// when `name` is no photo name; INVALID_ARGUMENT when the number overflows.
StatusOr<std::optional<int>> PhotoViewIndex(const std::string& name);

struct CaptureFacts {
  int64_t views = 0;
  int64_t resolution = 0;  // the photos' side in pixels
};

// Every check LoadCapture makes of a text-format folder (calibration,
// photo names and count, each photo decoded, square, one size), holding one
// decoded photo in memory at a time: what a server checks before accepting.
StatusOr<CaptureFacts> CheckCaptureFolder(const std::string& dir);

// Writes the text-file format (8-bit PNG photos unless png16).
Status WriteCapture(const Capture& capture, const std::string& dir,
                    bool png16 = false);

// True when `dir` already holds a registered capture's calibration files.
bool IsRegisteredCapture(const std::string& dir);

}  // namespace mg
