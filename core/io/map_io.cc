#include "core/io/map_io.h"

#include <torch/torch.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/engine/svbrdf_maps.h"
#include "core/io/cv_tensor.h"
#include "core/io/image_io.h"
#include "core/io/mosaic.h"

namespace mg {
namespace {

namespace fs = std::filesystem;
using torch::indexing::Slice;

// [1,9,H,W] or [9,H,W] -> detached CPU [9,H,W].
StatusOr<torch::Tensor> MapsChw(const torch::Tensor& maps,
                                const std::string& what) {
  torch::Tensor m = maps.dim() == 4 && maps.size(0) == 1 ? maps[0] : maps;
  if (m.dim() != 3 || m.size(0) != channels::kCount) {
    return InvalidArgumentError(what + ": expected maps [1,9,H,W], got " +
                                c10::str(maps.sizes()));
  }
  m = m.detach().cpu();
  if (!torch::isfinite(m).all().item<bool>()) {
    return InvalidArgumentError(what + ": maps have non-finite values");
  }
  return m;
}

Status CreateDir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return InvalidArgumentError("cannot create directory " + dir + ": " +
                                ec.message());
  }
  return OkStatus();
}

Status WriteMat(const std::string& path, const cv::Mat& mat) {
  try {
    if (cv::imwrite(path, mat)) return OkStatus();
  } catch (const cv::Exception& e) {
    return InvalidArgumentError("could not write " + path + ": " + e.what());
  }
  return InvalidArgumentError("could not write " + path);
}

// One map file as stored, checked for depth and channel count; returns the
// matrix with 1 or 3 channels (an alpha channel is dropped).
StatusOr<cv::Mat> ReadMapMat(const std::string& path, bool gray_ok) {
  MG_ASSIGN_OR_RETURN(cv::Mat mat, ReadMat(path, cv::IMREAD_UNCHANGED));
  if (mat.depth() != CV_8U && mat.depth() != CV_16U) {
    return InvalidArgumentError("map file " + path +
                                ": only 8-bit and 16-bit PNGs are supported");
  }
  if (mat.channels() == 4) cv::cvtColor(mat, mat, cv::COLOR_BGRA2BGR);
  if (mat.channels() == 2 || (mat.channels() == 1 && !gray_ok)) {
    return InvalidArgumentError("map file " + path + ": expected RGB, got " +
                                std::to_string(mat.channels()) + " channel(s)");
  }
  if (mat.rows != mat.cols) {
    return InvalidArgumentError(
        "map file " + path + ": maps must be square, got " +
        std::to_string(mat.cols) + "x" + std::to_string(mat.rows));
  }
  return mat;
}

// Stored values v in [0,1] as float32 [C,H,W] at `res` (0: as stored).
// public: Lanczos-4 on the integers, as the public load_textures_th.
// Otherwise area averaging when shrinking, bicubic when enlarging, in float.
StatusOr<torch::Tensor> MapValues(const cv::Mat& mat, int64_t res,
                                  bool public_resize, const std::string& path) {
  const int size = static_cast<int>(res);
  cv::Mat m = mat;
  if (res > 0 && res != mat.rows) {
    if (public_resize) {
      cv::resize(mat, m, cv::Size(size, size), 0, 0, cv::INTER_LANCZOS4);
    } else {
      const double scale = mat.depth() == CV_16U ? 65535.0 : 255.0;
      cv::Mat f;
      mat.convertTo(f, CV_32F, 1.0 / scale);
      const int filter = res < mat.rows ? cv::INTER_AREA : cv::INTER_CUBIC;
      cv::resize(f, m, cv::Size(size, size), 0, 0, filter);
      return MatToChw(m).clamp(0, 1);
    }
  }
  return MatToTensor(m, "map file " + path);
}

constexpr char kFloatMagic[8] = {'M', 'G', 'M', 'A', 'P', 'F', '3', '2'};
constexpr uint32_t kFloatVersion = 1;
constexpr uint32_t kMaxDims = 8;

}  // namespace

Status WriteMapPngs(const torch::Tensor& maps, const std::string& dir) {
  MG_ASSIGN_OR_RETURN(torch::Tensor m, MapsChw(maps, "WriteMapPngs " + dir));
  MG_RETURN_IF_ERROR(CreateDir(dir));
  // Stored values v = (t + 1) / 2; the normal from its unit reconstruction
  // with q clamped to [0, 1] (no epsilon), as the public exporter.
  auto stored = [](const torch::Tensor& t) { return (t + 1) * 0.5; };
  const auto normal =
      ReconstructNormal(m.index({Slice(3, 5)}).unsqueeze(0), 0.0)[0];
  const auto dif = Quantize8(stored(m.index({Slice(0, 3)})));  // [3,H,W]
  const auto nom = Quantize8(stored(normal));                  // [3,H,W]
  const auto rgh = Quantize8(stored(m.index({Slice(5, 6)})));  // [1,H,W]
  const auto spe = Quantize8(stored(m.index({Slice(6, 9)})));  // [3,H,W]
  const fs::path d(dir);
  MG_RETURN_IF_ERROR(WriteMat(d / "dif.png", IntTensorToMat(dif, CV_8U)));
  MG_RETURN_IF_ERROR(WriteMat(d / "nom.png", IntTensorToMat(nom, CV_8U)));
  MG_RETURN_IF_ERROR(WriteMat(d / "rgh.png", IntTensorToMat(rgh, CV_8U)));
  MG_RETURN_IF_ERROR(WriteMat(d / "spe.png", IntTensorToMat(spe, CV_8U)));
  const auto tex =
      Mosaic(torch::stack({nom, dif, spe, rgh.expand({3, -1, -1})}), 2);
  return WriteMat(d / "tex.png", IntTensorToMat(tex, CV_8U));
}

StatusOr<torch::Tensor> ReadMapPngs(const std::string& dir, int64_t resolution,
                                    bool public_resize) {
  const fs::path d(dir);
  const char* names[4] = {"dif.png", "nom.png", "rgh.png", "spe.png"};
  std::vector<cv::Mat> mats;
  for (const char* name : names) {
    const std::string path = d / name;
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      return InvalidArgumentError("map folder " + dir + ": missing " + name);
    }
    MG_ASSIGN_OR_RETURN(cv::Mat mat,
                        ReadMapMat(path, std::string(name) == "rgh.png"));
    if (!mats.empty() && mat.size() != mats[0].size()) {
      return InvalidArgumentError(
          "map file " + path + " is " + std::to_string(mat.cols) + "x" +
          std::to_string(mat.rows) + " but dif.png is " +
          std::to_string(mats[0].cols) + "x" + std::to_string(mats[0].rows));
    }
    mats.push_back(mat);
  }
  std::vector<torch::Tensor> v;  // stored values, [C,H,W] each
  for (size_t i = 0; i < mats.size(); ++i) {
    MG_ASSIGN_OR_RETURN(
        torch::Tensor t,
        MapValues(mats[i], resolution, public_resize, (d / names[i]).string()));
    v.push_back(t);
  }
  auto normal = v[1] * 2 - 1;  // [3,H,W]
  normal = normal / normal.norm(2, 0, true).clamp_min(1e-12);
  auto rough = v[2].mean(0, true) * 2 - 1;  // [1,H,W]
  return torch::cat(
             {v[0] * 2 - 1, normal.index({Slice(0, 2)}), rough, v[3] * 2 - 1})
      .unsqueeze(0);  // [1,9,H,W]
}

Status WriteMapsFloat(const torch::Tensor& maps, const std::string& path) {
  const auto data = maps.detach().cpu().to(torch::kFloat32).contiguous();
  if (data.dim() < 1 || data.dim() > static_cast<int64_t>(kMaxDims)) {
    return InvalidArgumentError("WriteMapsFloat " + path +
                                ": unsupported rank " +
                                std::to_string(data.dim()));
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return InvalidArgumentError("cannot open " + path + " for writing");
  const uint32_t header[2] = {kFloatVersion, static_cast<uint32_t>(data.dim())};
  out.write(kFloatMagic, sizeof(kFloatMagic));
  out.write(reinterpret_cast<const char*>(header), sizeof(header));
  for (int64_t s : data.sizes()) {
    out.write(reinterpret_cast<const char*>(&s), sizeof(s));
  }
  out.write(static_cast<const char*>(data.data_ptr()),
            static_cast<std::streamsize>(data.numel() * sizeof(float)));
  out.close();
  if (!out) return InvalidArgumentError("could not write " + path);
  return OkStatus();
}

StatusOr<torch::Tensor> ReadMapsFloat(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("float maps file " + path + " does not exist");
  char magic[sizeof(kFloatMagic)];
  uint32_t header[2];
  if (!in.read(magic, sizeof(magic)) ||
      std::memcmp(magic, kFloatMagic, sizeof(magic)) != 0) {
    return InvalidArgumentError(path + ": not a float maps file (bad magic)");
  }
  if (!in.read(reinterpret_cast<char*>(header), sizeof(header)) ||
      header[0] != kFloatVersion || header[1] < 1 || header[1] > kMaxDims) {
    return InvalidArgumentError(path + ": unsupported version or rank");
  }
  std::vector<int64_t> sizes(header[1]);
  int64_t numel = 1;
  for (auto& s : sizes) {
    if (!in.read(reinterpret_cast<char*>(&s), sizeof(s)) || s <= 0 ||
        s > (int64_t{1} << 31) || numel > (int64_t{1} << 34) / s) {
      return InvalidArgumentError(path + ": bad or truncated shape");
    }
    numel *= s;
  }
  auto data = torch::empty(sizes, torch::kFloat32);
  const auto bytes = static_cast<std::streamsize>(numel * sizeof(float));
  if (!in.read(static_cast<char*>(data.data_ptr()), bytes)) {
    return InvalidArgumentError(path + ": truncated data (expected " +
                                std::to_string(bytes) + " bytes)");
  }
  if (in.peek() != std::char_traits<char>::eof()) {
    return InvalidArgumentError(path + ": trailing bytes after the data");
  }
  return data;
}

Status WriteRenders(const torch::Tensor& renders, const std::string& dir,
                    bool png16) {
  if (renders.dim() != 4 || renders.size(1) != 3) {
    return InvalidArgumentError("WriteRenders " + dir +
                                ": expected [N,3,H,W], got " +
                                c10::str(renders.sizes()));
  }
  MG_RETURN_IF_ERROR(CreateDir(dir));
  const auto r = renders.detach().cpu();
  const PngDepth depth = png16 ? PngDepth::k16 : PngDepth::k8;
  const int64_t n = r.size(0);
  for (int64_t i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%02lld.png", static_cast<long long>(i));
    MG_RETURN_IF_ERROR(WritePng((fs::path(dir) / name).string(), r[i], depth));
  }
  // all.png: a near-square grid (3x3 for the public 9 views).
  const auto cols = static_cast<int64_t>(std::ceil(std::sqrt(n)));
  return WritePng((fs::path(dir) / "all.png").string(), Mosaic(r, cols), depth);
}

}  // namespace mg
