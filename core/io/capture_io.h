// Capture folders: the text-file format of shared/captures (NN.png,
// camera_pos.txt, light_pos.txt, image_size.txt, light_power.txt) and the
// public capture JSON (§6.3 of the checkpoint fact sheet).
#pragma once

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

// Writes the text-file format (8-bit PNG photos unless png16).
Status WriteCapture(const Capture& capture, const std::string& dir,
                    bool png16 = false);

// True when `dir` already holds a registered capture's calibration files.
bool IsRegisteredCapture(const std::string& dir);

}  // namespace mg
