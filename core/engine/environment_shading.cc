#include "core/engine/environment_shading.h"

#include <torch/torch.h>

#include <cmath>

#include "core/engine/microfacet.h"

namespace mg {

namespace {

// The sampling lobe never gets narrower than GGX alpha = 0.02: the public
// D's +1e-6 keeps the BRDF lobe about that wide however small alpha gets,
// and a narrower sampling lobe would miss its tails.
constexpr double kMinSamplingAlpha = 0.02;

// Levels added to the sample's footprint. Colbert and Krivanek add 1; on
// the studio environment (tests/render/ibl_test.cc) +1 blurred sharp
// highlights by up to 11 %, +0 left up to 5.5 % of 64-sample variance on
// broad lobes, +0.5 keeps both under 3.5 %.
constexpr double kLodBias = 0.5;

// Bits of i mirrored about the binary point (base-2 van der Corput).
double RadicalInverse2(uint32_t i) {
  i = (i << 16) | (i >> 16);
  i = ((i & 0x55555555u) << 1) | ((i & 0xAAAAAAAAu) >> 1);
  i = ((i & 0x33333333u) << 2) | ((i & 0xCCCCCCCCu) >> 2);
  i = ((i & 0x0F0F0F0Fu) << 4) | ((i & 0xF0F0F0F0u) >> 4);
  i = ((i & 0x00FF00FFu) << 8) | ((i & 0xFF00FF00u) >> 8);
  return i * 2.3283064365386963e-10;  // 2^-32
}

// Tangent and bitangent [3,P] completing unit normals [3,P] to an
// orthonormal frame (Duff et al., "Building an Orthonormal Basis,
// Revisited", 2017).
std::pair<torch::Tensor, torch::Tensor> TangentFrame(const torch::Tensor& n) {
  auto nx = n[0], ny = n[1], nz = n[2];
  auto sign = (nz >= 0).to(n.dtype()) * 2 - 1;
  auto a = -1 / (sign + nz);
  auto b = nx * ny * a;
  auto tangent = torch::stack({1 + sign * nx * nx * a, sign * b, -sign * nx});
  auto bitangent = torch::stack({b, sign + ny * ny * a, -ny});
  return {tangent, bitangent};
}

}  // namespace

torch::Tensor ShadeEnvironment(const EnvironmentMap& env,
                               const SurfacePoints& p, int samples) {
  const torch::Tensor& n = p.normal;
  const torch::Tensor& v = p.view;
  auto nv = ClampedDot(n, v);
  auto alpha = p.roughness.pow(2);
  auto k = SmithK(alpha);
  auto g1_view = SmithG1(nv, k);
  auto [tangent, bitangent] = TangentFrame(n);
  // The view in the normal's frame, stretched by the sampling alpha: the
  // hemisphere configuration of Heitz's visible-normal sampling.
  auto as = alpha.clamp_min(kMinSamplingAlpha);
  auto a2s = as * as;
  auto vt = (v * tangent).sum(0, true), vb = (v * bitangent).sum(0, true);
  auto vn = nv.clamp_min(1e-6);
  auto stretched = torch::cat({as * vt, as * vb, vn});
  stretched = stretched / stretched.norm(2, 0, true);  // [3,P]
  auto lensq = stretched[0] * stretched[0] + stretched[1] * stretched[1];
  auto inv_len = torch::where(lensq > 1e-12, lensq.clamp_min(1e-12).rsqrt(),
                              torch::zeros_like(lensq));
  auto ones = torch::where(lensq > 1e-12, torch::zeros_like(lensq),
                           torch::ones_like(lensq));
  auto t1 = torch::stack({-stretched[1] * inv_len + ones,
                          stretched[0] * inv_len, torch::zeros_like(lensq)});
  auto t2 = torch::stack({stretched[1] * t1[2] - stretched[2] * t1[1],
                          stretched[2] * t1[0] - stretched[0] * t1[2],
                          stretched[0] * t1[1] - stretched[1] * t1[0]});
  auto half_disk = 0.5 * (1 + stretched[2]);  // [P]
  // Exact Smith G1 of the view for GGX alpha_s: the sampler's density is
  // D(h) G1(v) / (4 n.v) over directions l.
  auto tan2_v = (1 - vn * vn) / (vn * vn);
  auto g1_exact = 2 / (1 + (1 + a2s * tan2_v).sqrt());
  // Solid angle of a top-level texel at the equator.
  const double texel = env.EquatorTexelSolidAngle();
  auto specular = torch::zeros_like(p.diffuse);
  for (int i = 0; i < samples; ++i) {
    const double r = std::sqrt((i + 0.5) / samples);
    const double phi = 2 * M_PI * RadicalInverse2(static_cast<uint32_t>(i));
    const double d1 = r * std::cos(phi);
    auto d2 = (1 - half_disk) * std::sqrt(1 - d1 * d1) +
              half_disk * (r * std::sin(phi));
    auto dz = (1 - d1 * d1 - d2 * d2).clamp_min(0).sqrt();
    auto m = d1 * t1 + d2 * t2 + dz * stretched;  // stretched frame
    auto local =
        torch::cat({as * m.narrow(0, 0, 2), m.narrow(0, 2, 1).clamp_min(0)});
    local = local / local.norm(2, 0, true);
    auto h = local[0] * tangent + local[1] * bitangent + local[2] * n;
    auto nh = local.narrow(0, 2, 1);
    auto vh = (v * h).sum(0, true);
    auto l = 2 * vh * h - v;
    auto nl = ClampedDot(n, l);
    auto valid = (nl > 0) & (vh > 0);
    auto lobe = nh * nh * (a2s - 1) + 1;
    auto pdf = a2s / (M_PI * lobe * lobe) * g1_exact / (4 * vn);
    // Texels of a map at the equator shrink as sin(theta) toward the poles.
    auto sin_l = (1 - l[2] * l[2]).clamp_min(1e-6).sqrt();
    auto lod =
        (0.5 * torch::log2(1 / (samples * pdf.view(-1) * texel * sin_l)) +
         kLodBias)
            .clamp_min(0);
    auto radiance = env.Radiance(l, lod);
    vh = vh.clamp_min(0);
    auto f =
        SpecularLobe(GgxD(nh, alpha), SchlickF(p.specular, FresnelWeight(vh)),
                     g1_view * SmithG1(nl, k), nv, nl);
    specular += radiance * (f * nl / pdf * valid.to(f.dtype()));
  }
  return DiffuseLobe(p.diffuse, p.specular) * env.Irradiance(n) +
         specular / samples;
}

}  // namespace mg
