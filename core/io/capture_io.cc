#include "core/io/capture_io.h"

#include <torch/torch.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <vector>

#include "core/io/image_io.h"

namespace mg {
namespace {

namespace fs = std::filesystem;
using Rows = std::vector<std::vector<double>>;

constexpr const char* kCameraFile = "camera_pos.txt";
constexpr const char* kLightFile = "light_pos.txt";
constexpr const char* kSizeFile = "image_size.txt";
constexpr const char* kPowerFile = "light_power.txt";
constexpr double kDefaultPower = 1500.0;  // the public light_pow default
// Plausible set-ups (docs/capture-guide.md, "Calibration ranges"): a phone
// and its flash 1 cm to 10 m from the material's centre, a light power up
// to 1e7 (the public default is 1500). A finite value beyond, such as a
// camera at 1e308 cm, is a broken file, not a capture.
constexpr double kMinDistanceCm = 1, kMaxDistanceCm = 1000;
constexpr double kMaxLightPower = 1e7;

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Shortest decimal text that reads back as exactly `v`.
std::string ExactNum(double v) {
  for (int precision = 6; precision < 17; ++precision) {
    std::ostringstream s;
    s.precision(precision);
    s << v;
    if (std::strtod(s.str().c_str(), nullptr) == v) return s.str();
  }
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// One number, the whole token, finite.
StatusOr<double> ParseNumber(const std::string& token,
                             const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (token.empty() || end != token.c_str() + token.size() || errno == ERANGE) {
    return InvalidArgumentError(where + ": '" + token + "' is not a number");
  }
  if (!std::isfinite(v)) {
    return InvalidArgumentError(where + ": value '" + token +
                                "' is not finite");
  }
  return v;
}

// Rows of numbers separated by commas and/or blanks; blank lines skipped.
// `line_numbers` (optional) receives each row's line in the file.
StatusOr<Rows> ReadNumberRows(const fs::path& path,
                              std::vector<int>* line_numbers = nullptr) {
  const std::string name = path.filename().string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    return InvalidArgumentError("capture file " + name + " is missing (" +
                                path.string() + ")");
  }
  std::ifstream in(path);
  if (!in) return InvalidArgumentError("cannot read " + path.string());
  Rows rows;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream tokens(line);
    std::vector<double> row;
    for (std::string token; tokens >> token;) {
      MG_ASSIGN_OR_RETURN(
          double v,
          ParseNumber(token, name + " line " + std::to_string(line_no)));
      row.push_back(v);
    }
    if (row.empty()) continue;
    rows.push_back(std::move(row));
    if (line_numbers) line_numbers->push_back(line_no);
  }
  if (rows.empty()) return InvalidArgumentError(name + " holds no numbers");
  return rows;
}

// A world position [3] above the material (z > 0).
Status CheckPosition(const std::vector<double>& p, const std::string& where,
                     const std::string& what) {
  if (p.size() != 3) {
    return InvalidArgumentError(where +
                                ": expected 3 numbers x,y,z (cm), got " +
                                std::to_string(p.size()));
  }
  for (double v : p) {
    if (!std::isfinite(v)) {
      return InvalidArgumentError(where + ": non-finite coordinate");
    }
  }
  if (p[2] <= 0) {
    return InvalidArgumentError(where + ": z = " + Num(p[2]) + " cm puts the " +
                                what +
                                " at or below the material surface (z must "
                                "be > 0)");
  }
  // libm's two-argument hypot does not overflow for finite input.
  const double distance = std::hypot(std::hypot(p[0], p[1]), p[2]);
  if (!(distance >= kMinDistanceCm && distance <= kMaxDistanceCm)) {
    return InvalidArgumentError(
        where + ": the " + what + " is " + Num(distance) +
        " cm from the material's centre; a capture has it " +
        Num(kMinDistanceCm) + " to " + Num(kMaxDistanceCm) + " cm away");
  }
  return OkStatus();
}

torch::Tensor ToTensor(const Rows& rows) {  // [N,3] float64
  auto t =
      torch::empty({static_cast<int64_t>(rows.size()), 3}, torch::kFloat64);
  auto a = t.accessor<double, 2>();
  for (size_t i = 0; i < rows.size(); ++i) {
    for (int k = 0; k < 3; ++k) a[i][k] = rows[i][k];
  }
  return t;
}

StatusOr<torch::Tensor> ReadPositions(const fs::path& path,
                                      const std::string& what) {
  std::vector<int> lines;
  MG_ASSIGN_OR_RETURN(Rows rows, ReadNumberRows(path, &lines));
  for (size_t i = 0; i < rows.size(); ++i) {
    MG_RETURN_IF_ERROR(CheckPosition(
        rows[i], path.filename().string() + " line " + std::to_string(lines[i]),
        what));
  }
  return ToTensor(rows);
}

Status CheckSize(double size, const std::string& where) {
  if (!std::isfinite(size) || size <= 0) {
    return InvalidArgumentError(where +
                                ": the side of the square must be a "
                                "positive length in cm, got " +
                                Num(size));
  }
  return OkStatus();
}

// Light power: 3 numbers (RGB) or 1 (grey), each positive.
StatusOr<torch::Tensor> PowerTensor(std::vector<double> p,
                                    const std::string& where) {
  if (p.size() == 1) p.assign(3, p[0]);
  if (p.size() != 3) {
    return InvalidArgumentError(where + ": expected 3 numbers R,G,B, got " +
                                std::to_string(p.size()));
  }
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(p[k]) || p[k] <= 0 || p[k] > kMaxLightPower) {
      return InvalidArgumentError(where +
                                  ": light power must be positive and at "
                                  "most " +
                                  Num(kMaxLightPower) + ", got " + Num(p[k]) +
                                  " in channel " + "RGB"[k]);
    }
  }
  return torch::tensor(p, torch::kFloat64);
}

// Photos NN.<ext> of a text-format folder: contiguous indices from 0.
StatusOr<std::vector<fs::path>> ListPhotos(const fs::path& dir) {
  std::map<int, fs::path> by_index;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file()) continue;
    MG_ASSIGN_OR_RETURN(std::optional<int> index, PhotoViewIndex(name));
    if (!index) continue;
    auto [it, inserted] = by_index.emplace(*index, entry.path());
    if (!inserted) {
      return InvalidArgumentError(
          "capture folder " + dir.string() + ": two photos for view " +
          std::to_string(*index) + " (" + it->second.filename().string() +
          ", " + name + ")");
    }
  }
  if (ec) {
    return InvalidArgumentError("cannot list " + dir.string() + ": " +
                                ec.message());
  }
  std::vector<fs::path> photos;
  for (const auto& [index, path] : by_index) {
    if (index != static_cast<int>(photos.size())) {
      return InvalidArgumentError(
          "capture folder " + dir.string() + ": photo " +
          std::to_string(photos.size()) + " is missing (found " +
          path.filename().string() + " after " +
          (photos.empty() ? std::string("none")
                          : photos.back().filename().string()) +
          ")");
    }
    photos.push_back(path);
  }
  return photos;
}

Status CheckPhotoCount(const fs::path& dir, size_t photos, int64_t views) {
  if (static_cast<int64_t>(photos) == views) return OkStatus();
  return InvalidArgumentError("capture folder " + dir.string() + ": " +
                              std::to_string(photos) +
                              " photos (00.png...) but " + kCameraFile +
                              " has " + std::to_string(views) + " rows");
}

// Every photo square and of the first photo's size; `image` is [3,H,W].
Status CheckPhotoShape(const fs::path& path, const torch::Tensor& image,
                       const fs::path& first_path, int64_t first_side) {
  const int64_t h = image.size(1), w = image.size(2);
  const std::string name = path.filename().string();
  if (h != w) {
    return InvalidArgumentError("photo " + name + " is " + std::to_string(w) +
                                "x" + std::to_string(h) +
                                "; capture photos must be square crops");
  }
  if (first_side > 0 && h != first_side) {
    return InvalidArgumentError(
        "photo " + name + " is " + std::to_string(w) + "x" + std::to_string(h) +
        " but " + first_path.filename().string() + " is " +
        std::to_string(first_side) + "x" + std::to_string(first_side));
  }
  return OkStatus();
}

// Reads the photos, all square and of one size: [N,3,H,W].
StatusOr<torch::Tensor> ReadPhotos(const std::vector<fs::path>& paths) {
  std::vector<torch::Tensor> images;
  for (const auto& path : paths) {
    MG_ASSIGN_OR_RETURN(torch::Tensor image, ReadImageRgb(path.string()));
    MG_RETURN_IF_ERROR(CheckPhotoShape(path, image, paths[0],
                                       images.empty() ? 0 : images[0].size(1)));
    images.push_back(image);
  }
  return torch::stack(images);
}

// --- public capture JSON (§6.3) ---------------------------------------

StatusOr<double> JsonNumber(const nlohmann::json& v, const std::string& where) {
  if (!v.is_number()) {
    return InvalidArgumentError(where + ": expected a number, got " + v.dump());
  }
  return v.get<double>();
}

StatusOr<std::vector<double>> JsonNumbers(const nlohmann::json& v,
                                          const std::string& where) {
  if (!v.is_array()) {
    return InvalidArgumentError(where + ": expected a list of numbers, got " +
                                v.dump());
  }
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); ++i) {
    MG_ASSIGN_OR_RETURN(
        double x, JsonNumber(v[i], where + "[" + std::to_string(i) + "]"));
    out.push_back(x);
  }
  return out;
}

StatusOr<torch::Tensor> JsonPositions(const nlohmann::json& doc,
                                      const std::string& file,
                                      const std::string& field,
                                      const std::string& what) {
  const std::string where = file + ": field '" + field + "'";
  if (!doc.contains(field)) return InvalidArgumentError(where + " is missing");
  const auto& list = doc[field];
  if (!list.is_array() || list.empty()) {
    return InvalidArgumentError(where + ": expected a list of [x,y,z] rows");
  }
  Rows rows;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string row_where = where + "[" + std::to_string(i) + "]";
    MG_ASSIGN_OR_RETURN(std::vector<double> p, JsonNumbers(list[i], row_where));
    MG_RETURN_IF_ERROR(CheckPosition(p, row_where, what));
    rows.push_back(p);
  }
  return ToTensor(rows);
}

StatusOr<Capture> LoadJsonCapture(const fs::path& path,
                                  const CaptureLoadOptions& options) {
  const std::string file = path.filename().string();
  std::ifstream in(path);
  if (!in) return NotFoundError("capture JSON " + path.string() + " not found");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    return InvalidArgumentError(file + ": invalid JSON: " + e.what());
  }
  if (!doc.is_object()) {
    return InvalidArgumentError(file + ": expected a JSON object");
  }
  Capture capture;
  Lighting& lighting = capture.lighting;
  if (!doc.contains("im_size")) {
    return InvalidArgumentError(file + ": field 'im_size' is missing");
  }
  MG_ASSIGN_OR_RETURN(lighting.im_size_cm,
                      JsonNumber(doc["im_size"], file + ": field 'im_size'"));
  MG_RETURN_IF_ERROR(
      CheckSize(lighting.im_size_cm, file + ": field 'im_size'"));
  MG_ASSIGN_OR_RETURN(torch::Tensor cameras,
                      JsonPositions(doc, file, "camera_pos", "camera"));
  MG_ASSIGN_OR_RETURN(torch::Tensor lights,
                      JsonPositions(doc, file, "light_pos", "light"));
  if (cameras.size(0) != lights.size(0)) {
    return InvalidArgumentError(
        file + ": 'camera_pos' has " + std::to_string(cameras.size(0)) +
        " rows but 'light_pos' has " + std::to_string(lights.size(0)));
  }
  std::vector<double> power(3, kDefaultPower);
  if (doc.contains("light_pow")) {
    const auto& p = doc["light_pow"];
    if (p.is_number()) {
      power.assign(1, p.get<double>());
    } else {
      MG_ASSIGN_OR_RETURN(power, JsonNumbers(p, file + ": field 'light_pow'"));
    }
  }
  MG_ASSIGN_OR_RETURN(lighting.light_power,
                      PowerTensor(power, file + ": field 'light_pow'"));

  std::vector<int64_t> idx;
  if (doc.contains("idx")) {
    const auto& list = doc["idx"];
    if (!list.is_array() || list.empty()) {
      return InvalidArgumentError(file +
                                  ": field 'idx': expected a list of "
                                  "view indices");
    }
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string where =
          file + ": field 'idx'[" + std::to_string(i) + "]";
      if (!list[i].is_number_integer()) {
        return InvalidArgumentError(where + ": expected an integer, got " +
                                    list[i].dump());
      }
      const int64_t k = list[i].get<int64_t>();
      if (k < 0 || k >= cameras.size(0)) {
        return InvalidArgumentError(where + ": index " + std::to_string(k) +
                                    " is outside camera_pos (" +
                                    std::to_string(cameras.size(0)) + " rows)");
      }
      idx.push_back(k);
    }
  } else {
    for (int64_t k = 0; k < cameras.size(0); ++k) idx.push_back(k);
  }
  lighting.camera_pos = cameras;
  lighting.light_pos = lights;
  lighting = lighting.Select(idx);
  for (int64_t k : idx) {
    char name[32];
    std::snprintf(name, sizeof(name), "%02lld.png", static_cast<long long>(k));
    capture.names.push_back(name);
  }
  if (!options.load_images) return capture;

  std::string target = "target";
  if (doc.contains("target_dir")) {
    if (!doc["target_dir"].is_string()) {
      return InvalidArgumentError(file +
                                  ": field 'target_dir': expected a "
                                  "folder name");
    }
    target = doc["target_dir"].get<std::string>();
  }
  const fs::path target_dir = path.parent_path() / target;
  std::vector<fs::path> photos;
  for (const auto& name : capture.names) {
    const fs::path photo = target_dir / name;
    std::error_code ec;
    if (!fs::is_regular_file(photo, ec)) {
      return InvalidArgumentError(file + ": field 'target_dir': photo " +
                                  photo.string() + " is missing");
    }
    photos.push_back(photo);
  }
  MG_ASSIGN_OR_RETURN(capture.images, ReadPhotos(photos));
  return capture;
}

StatusOr<Capture> LoadTextCapture(const fs::path& dir,
                                  const CaptureLoadOptions& options) {
  Capture capture;
  MG_ASSIGN_OR_RETURN(capture.lighting, LoadLighting(dir.string()));
  const int64_t views = capture.lighting.num_views();
  if (!options.load_images) {
    for (int64_t k = 0; k < views; ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "%02lld.png",
                    static_cast<long long>(k));
      capture.names.push_back(name);
    }
    return capture;
  }
  MG_ASSIGN_OR_RETURN(std::vector<fs::path> photos, ListPhotos(dir));
  MG_RETURN_IF_ERROR(CheckPhotoCount(dir, photos.size(), views));
  for (const auto& p : photos) capture.names.push_back(p.filename().string());
  MG_ASSIGN_OR_RETURN(capture.images, ReadPhotos(photos));
  return capture;
}

std::optional<fs::path> SingleJson(const fs::path& dir) {
  std::optional<fs::path> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".json") {
      if (found) return std::nullopt;
      found = entry.path();
    }
  }
  return found;
}

Status WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  out.close();
  if (!out) return InvalidArgumentError("could not write " + path.string());
  return OkStatus();
}

std::string PositionText(const torch::Tensor& rows) {  // [N,3]
  const auto a = rows.to(torch::kFloat64).cpu().contiguous();
  std::string text;
  for (int64_t i = 0; i < a.size(0); ++i) {
    for (int k = 0; k < 3; ++k) {
      text += ExactNum(a[i][k].item<double>()) + (k < 2 ? "," : "\n");
    }
  }
  return text;
}

}  // namespace

StatusOr<Lighting> LoadLighting(const std::string& dir,
                                int64_t expected_views) {
  const fs::path d(dir);
  Lighting lighting;
  MG_ASSIGN_OR_RETURN(lighting.camera_pos,
                      ReadPositions(d / kCameraFile, "camera"));
  MG_ASSIGN_OR_RETURN(lighting.light_pos,
                      ReadPositions(d / kLightFile, "light"));
  if (lighting.camera_pos.size(0) != lighting.light_pos.size(0)) {
    return InvalidArgumentError(std::string(kCameraFile) + " has " +
                                std::to_string(lighting.camera_pos.size(0)) +
                                " rows but " + kLightFile + " has " +
                                std::to_string(lighting.light_pos.size(0)));
  }
  if (expected_views >= 0 && lighting.camera_pos.size(0) != expected_views) {
    return InvalidArgumentError(std::string(kCameraFile) + " has " +
                                std::to_string(lighting.camera_pos.size(0)) +
                                " rows, expected " +
                                std::to_string(expected_views));
  }
  MG_ASSIGN_OR_RETURN(Rows size, ReadNumberRows(d / kSizeFile));
  if (size.size() != 1 || size[0].size() != 1) {
    return InvalidArgumentError(std::string(kSizeFile) +
                                ": expected one number (cm)");
  }
  MG_RETURN_IF_ERROR(CheckSize(size[0][0], kSizeFile));
  lighting.im_size_cm = size[0][0];
  MG_ASSIGN_OR_RETURN(Rows power, ReadNumberRows(d / kPowerFile));
  if (power.size() != 1) {
    return InvalidArgumentError(std::string(kPowerFile) +
                                ": expected one row R,G,B, got " +
                                std::to_string(power.size()) + " rows");
  }
  MG_ASSIGN_OR_RETURN(
      lighting.light_power,
      PowerTensor(power[0], std::string(kPowerFile) + " line 1"));
  return lighting;
}

StatusOr<std::optional<int>> PhotoViewIndex(const std::string& name) {
  static const std::regex kPhoto(R"((\d+)\.(png|jpe?g|heic|heif))",
                                 std::regex::icase);
  std::smatch m;
  if (!std::regex_match(name, m, kPhoto)) return std::optional<int>();
  // from_chars, not stoi: "99999999999.png" is a bad name, not an
  // exception in a worker.
  int index = 0;
  const std::string digits = m[1].str();
  if (std::from_chars(digits.data(), digits.data() + digits.size(), index).ec !=
      std::errc()) {
    return InvalidArgumentError("photo " + name +
                                " has a view number out of range");
  }
  return std::optional<int>(index);
}

StatusOr<CaptureFacts> CheckCaptureFolder(const std::string& dir) {
  MG_ASSIGN_OR_RETURN(Lighting lighting, LoadLighting(dir));
  MG_ASSIGN_OR_RETURN(std::vector<fs::path> photos, ListPhotos(dir));
  MG_RETURN_IF_ERROR(CheckPhotoCount(dir, photos.size(), lighting.num_views()));
  CaptureFacts facts;
  facts.views = lighting.num_views();
  for (const fs::path& path : photos) {  // one decoded photo at a time
    MG_ASSIGN_OR_RETURN(torch::Tensor image, ReadImageRgb(path.string()));
    MG_RETURN_IF_ERROR(
        CheckPhotoShape(path, image, photos[0], facts.resolution));
    facts.resolution = image.size(1);
  }
  return facts;
}

StatusOr<Capture> LoadCapture(const std::string& path,
                              const CaptureLoadOptions& options) {
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) {
    if (p.extension() != ".json") {
      return InvalidArgumentError(path +
                                  ": a capture is a folder or a .json file");
    }
    return LoadJsonCapture(p, options);
  }
  if (!fs::is_directory(p, ec)) {
    return NotFoundError("capture " + path + " does not exist");
  }
  const bool any_text =
      fs::exists(p / kCameraFile, ec) || fs::exists(p / kLightFile, ec) ||
      fs::exists(p / kSizeFile, ec) || fs::exists(p / kPowerFile, ec);
  if (!any_text) {
    if (auto json = SingleJson(p)) return LoadJsonCapture(*json, options);
  }
  return LoadTextCapture(p, options);
}

Status WriteCapture(const Capture& capture, const std::string& dir,
                    bool png16) {
  const fs::path d(dir);
  std::error_code ec;
  fs::create_directories(d, ec);
  if (ec) {
    return InvalidArgumentError("cannot create directory " + dir + ": " +
                                ec.message());
  }
  const Lighting& l = capture.lighting;
  if (capture.images.defined()) {
    if (capture.images.size(0) != l.num_views()) {
      return InvalidArgumentError(
          "WriteCapture: " + std::to_string(capture.images.size(0)) +
          " images but " + std::to_string(l.num_views()) + " views");
    }
    for (int64_t i = 0; i < capture.images.size(0); ++i) {
      char name[32];
      std::snprintf(name, sizeof(name), "%02lld.png",
                    static_cast<long long>(i));
      MG_RETURN_IF_ERROR(WritePng((d / name).string(), capture.images[i],
                                  png16 ? PngDepth::k16 : PngDepth::k8));
    }
  }
  MG_RETURN_IF_ERROR(WriteText(d / kCameraFile, PositionText(l.camera_pos)));
  MG_RETURN_IF_ERROR(WriteText(d / kLightFile, PositionText(l.light_pos)));
  MG_RETURN_IF_ERROR(WriteText(d / kSizeFile, ExactNum(l.im_size_cm) + "\n"));
  const auto p = l.light_power.to(torch::kFloat64).cpu();
  return WriteText(d / kPowerFile, ExactNum(p[0].item<double>()) + "," +
                                       ExactNum(p[1].item<double>()) + "," +
                                       ExactNum(p[2].item<double>()) + "\n");
}

bool IsRegisteredCapture(const std::string& dir) {
  const fs::path d(dir);
  std::error_code ec;
  for (const char* f : {kCameraFile, kLightFile, kSizeFile, kPowerFile}) {
    if (!fs::is_regular_file(d / f, ec)) return false;
  }
  return true;
}

}  // namespace mg
