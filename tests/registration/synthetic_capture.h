// Test helpers: synthetic photo sets of the frame written to a temp folder.
#pragma once

#include <string>
#include <vector>

#include "core/io/registration/register.h"
#include "core/io/registration/synthetic_photo.h"

namespace mg::testing {

// A fresh, empty folder under the build tree, named after the test.
std::string TempDir(const std::string& name);

// The 1200 x 900 test camera: off-centre principal point, barrel
// distortion; no supersampling (fast).
SyntheticScene TestScene(uint64_t seed = 1);

// Views on the 3 x 3 highlight pattern (row-major from top-left), each
// looking near the frame centre with a little roll, blur, noise, vignetting.
std::vector<SyntheticView> PatternViews(int count);

// Renders and writes an 8-bit PNG (or JPEG when the name ends in .jpg);
// returns the path.
std::string WritePhoto(const std::string& dir, const std::string& name,
                       const SyntheticScene& scene, const SyntheticView& view);

// Registration options for photos of the scene's frame (its size and depth).
RegistrationOptions OptionsFor(const SyntheticScene& scene);

}  // namespace mg::testing
