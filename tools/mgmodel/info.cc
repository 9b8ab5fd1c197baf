#include <cstdio>

#include "core/engine/model.h"
#include "tools/mgmodel/commands.h"
#include "tools/mgmodel/material_output.h"

namespace mgmodel {

int Info(const std::string& path) {
  auto model = mg::LoadModel(path);
  if (!model.ok()) return Fail(model.status());
  std::printf("manifest:\n");
  for (const auto& e : model->manifest) {
    std::printf("  %-20s %12lld bytes  sha256 %s  %s\n", e.role.c_str(),
                static_cast<long long>(e.bytes), e.sha256.c_str(),
                e.path.c_str());
  }
  const auto& a = model->generator->architecture();
  std::printf("generator (inferred from shapes):\n");
  std::printf("  resolution       %d\n", a.resolution);
  std::printf("  image channels   %d\n", a.image_channels);
  std::printf("  w_dim / z_dim    %d / %d\n", a.w_dim, a.z_dim);
  std::printf("  W+ rows          %d\n", a.num_ws);
  std::printf("  mapping layers   %d (hidden width %d)\n", a.mapping_layers,
              a.mapping_width);
  std::printf("  channels         ");
  for (size_t b = 0; b < a.block_channels.size(); ++b) {
    std::printf("%s%d:%d", b ? ", " : "", 4 << b, a.block_channels[b]);
  }
  std::printf("\n  noise layers     %zu (resolutions",
              a.noise_resolutions.size());
  for (int r : a.noise_resolutions) std::printf(" %d", r);
  std::printf(")\n  parameters       %lld\n",
              static_cast<long long>(a.parameter_count));
  std::printf("mean latent        %s\n", model->latent_avg.defined()
                                             ? "latent_avg file"
                                             : "truncation.w_avg repeated");
  std::printf("specular start     %s\n",
              model->has_specular_start() ? "yes" : "no");
  std::printf("vgg19              %s\n",
              !model->vgg ? "absent"
              : model->vgg->convention() == mg::VggConvention::kTorchvision
                  ? "torchvision (avg pool, mean/std)"
                  : "vgg_conv (max pool, Caffe mean)");
  return 0;
}

}  // namespace mgmodel
