#include "core/io/result_writer.h"

#include <filesystem>
#include <fstream>

#include "core/io/loss_plot.h"
#include "core/io/map_io.h"

namespace mg {

namespace fs = std::filesystem;

namespace {

Status WriteMapsWithFloats(const torch::Tensor& maps, const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return InternalError("cannot create " + dir.string() + ": " +
                               ec.message());
  MG_RETURN_IF_ERROR(WriteMapPngs(maps, dir.string()));
  return WriteMapsFloat(maps, (dir / "maps.f32").string());
}

Status WriteHistoryCsv(const std::vector<LossRecord>& history,
                       const fs::path& path) {
  std::ofstream out(path);
  if (!out) return InternalError("cannot write " + path.string());
  out << "stage,start,phase,resolution,iteration,mse,vgg,total,seconds\n";
  for (const auto& r : history) {
    out << r.stage << ',' << r.start << ',' << r.phase << ',' << r.resolution
        << ',' << r.iteration << ',' << r.mse << ',' << r.vgg << ','
        << r.total << ',' << r.seconds << '\n';
  }
  return out ? OkStatus() : InternalError("short write " + path.string());
}

}  // namespace

Status WriteReconstruction(const ReconstructResult& result,
                           const std::string& out_dir) {
  const fs::path out(out_dir);
  MG_RETURN_IF_ERROR(WriteMapsWithFloats(result.maps, out));
  for (const auto& stage : result.stages) {
    MG_RETURN_IF_ERROR(WriteMapsWithFloats(
        stage.maps, out / std::to_string(stage.resolution)));
  }
  if (result.renders.defined()) {
    MG_RETURN_IF_ERROR(
        WriteRenders(result.renders, (out / "render").string()));
  }
  MG_RETURN_IF_ERROR(WriteHistoryCsv(result.history, out / "loss.csv"));
  MG_RETURN_IF_ERROR(
      WriteLossPlot(result.history, (out / "loss.png").string()));
  std::ofstream summary(out / "summary.json");
  summary << result.summary_json << '\n';
  if (!summary) return InternalError("cannot write summary.json in " + out_dir);
  return OkStatus();
}

}  // namespace mg
