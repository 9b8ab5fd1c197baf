// Runs tests/fixtures/reference_render.py, the independent float64 numpy
// renderer, on maps and lights given from C++.
#pragma once

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/engine/capture.h"

namespace mg::testing {

namespace fs = std::filesystem;

inline constexpr const char* kPython = "/usr/bin/python3";

inline bool HaveNumpy() {
  return std::system(
             (std::string(kPython) + " -c 'import numpy' >/dev/null 2>&1")
                 .c_str()) == 0;
}

inline nlohmann::json Rows(const torch::Tensor& t) {  // [N,3] -> [[x,y,z],...]
  nlohmann::json rows = nlohmann::json::array();
  for (int64_t i = 0; i < t.size(0); ++i) {
    rows.push_back({t[i][0].item<double>(), t[i][1].item<double>(),
                    t[i][2].item<double>()});
  }
  return rows;
}

// Runs the reference on maps [B,9,R,R]; returns [B,N,3,R,R] float64.
inline torch::Tensor ReferenceRender(const torch::Tensor& maps,
                                     const Lighting& lighting,
                                     const std::string& tag) {
  const fs::path dir = fs::path(MG_BINARY_DIR) / "test_tmp" / "reference" / tag;
  fs::create_directories(dir);
  const auto m = maps.to(torch::kFloat64).contiguous();
  {
    std::ofstream out(dir / "maps.bin", std::ios::binary);
    out.write(static_cast<const char*>(m.data_ptr()), m.numel() * 8);
  }
  nlohmann::json spec;
  spec["res"] = m.size(-1);
  spec["batch"] = m.size(0);
  spec["im_size"] = lighting.im_size_cm;
  spec["camera_pos"] = Rows(lighting.camera_pos);
  spec["light_pos"] = Rows(lighting.light_pos);
  spec["light_pow"] = {lighting.light_power[0].item<double>(),
                       lighting.light_power[1].item<double>(),
                       lighting.light_power[2].item<double>()};
  spec["maps_file"] = (dir / "maps.bin").string();
  std::ofstream(dir / "spec.json") << spec.dump();
  const std::string cmd = std::string(kPython) + " " + MG_SOURCE_DIR +
                          "/tests/fixtures/reference_render.py " +
                          (dir / "spec.json").string() + " " +
                          (dir / "out.bin").string();
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto out =
      torch::empty({m.size(0), lighting.num_views(), 3, m.size(-1), m.size(-1)},
                   torch::kFloat64);
  std::ifstream in(dir / "out.bin", std::ios::binary);
  in.read(static_cast<char*>(out.data_ptr()), out.numel() * 8);
  EXPECT_TRUE(in.good()) << "reference output truncated";
  return out;
}

}  // namespace mg::testing
