#include "apps/accuracy.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "glc/classify.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::apps {
namespace {

// Clamped RGB of the compared pixels, the truth's elsewhere (CV_32FC3 each).
void PrepareRgb(const cv::Mat& image, const cv::Mat& truth, const cv::Mat& mask, cv::Mat* a,
                cv::Mat* b) {
  *a = cv::Mat(image.size(), CV_32FC3);
  *b = cv::Mat(image.size(), CV_32FC3);
  for (int y = 0; y < image.rows; ++y) {
    const auto* p = image.ptr<cv::Vec4f>(y);
    const auto* t = truth.ptr<cv::Vec4f>(y);
    const auto* m = mask.ptr<uint8_t>(y);
    auto* pa = a->ptr<cv::Vec3f>(y);
    auto* pb = b->ptr<cv::Vec3f>(y);
    for (int x = 0; x < image.cols; ++x) {
      for (int c = 0; c < 3; ++c) {
        pb[x][c] = std::clamp(t[x][c], 0.0f, 1.0f);
        pa[x][c] = m[x] ? std::clamp(p[x][c], 0.0f, 1.0f) : pb[x][c];
      }
    }
  }
}

// SSIM map averaged over the channels (CV_32F), Wang et al. 2004.
cv::Mat SsimMap(const cv::Mat& a, const cv::Mat& b) {
  constexpr double kC1 = 0.01 * 0.01, kC2 = 0.03 * 0.03;  // L = 1
  const cv::Size window(11, 11);
  constexpr double kSigma = 1.5;
  auto blur = [&](const cv::Mat& in) {
    cv::Mat out;
    cv::GaussianBlur(in, out, window, kSigma, kSigma, cv::BORDER_REFLECT);
    return out;
  };
  std::vector<cv::Mat> channels_a, channels_b;
  cv::split(a, channels_a);
  cv::split(b, channels_b);
  cv::Mat mean(a.size(), CV_32F, cv::Scalar(0));
  for (size_t c = 0; c < channels_a.size(); ++c) {
    const cv::Mat& x = channels_a[c];
    const cv::Mat& y = channels_b[c];
    const cv::Mat mu_x = blur(x), mu_y = blur(y);
    const cv::Mat mu_xx = mu_x.mul(mu_x), mu_yy = mu_y.mul(mu_y), mu_xy = mu_x.mul(mu_y);
    const cv::Mat var_x = blur(x.mul(x)) - mu_xx;
    const cv::Mat var_y = blur(y.mul(y)) - mu_yy;
    const cv::Mat cov = blur(x.mul(y)) - mu_xy;
    const cv::Mat numerator = (2 * mu_xy + kC1).mul(2 * cov + kC2);
    const cv::Mat denominator = (mu_xx + mu_yy + kC1).mul(var_x + var_y + kC2);
    cv::Mat ssim;
    cv::divide(numerator, denominator, ssim);
    mean += ssim / static_cast<double>(channels_a.size());
  }
  return mean;
}

RegionAccuracy Region(const cv::Mat& a, const cv::Mat& b, const cv::Mat& ssim,
                      const cv::Mat& mask) {
  double squared = 0, ssim_sum = 0;
  int64_t n = 0;
  for (int y = 0; y < a.rows; ++y) {
    const auto* pa = a.ptr<cv::Vec3f>(y);
    const auto* pb = b.ptr<cv::Vec3f>(y);
    const auto* s = ssim.ptr<float>(y);
    const auto* m = mask.ptr<uint8_t>(y);
    for (int x = 0; x < a.cols; ++x) {
      if (!m[x]) continue;
      for (int c = 0; c < 3; ++c) {
        const double d = static_cast<double>(pa[x][c]) - pb[x][c];
        squared += d * d;
      }
      ssim_sum += s[x];
      ++n;
    }
  }
  RegionAccuracy region;
  region.pixels = n;
  if (n == 0) return region;
  region.mse = squared / (3.0 * static_cast<double>(n));
  // 99 dB stands for "identical" (MSE 0): finite, so it can be plotted and sorted.
  region.psnr_db = region.mse > 0 ? 10 * std::log10(1.0 / region.mse) : 99.0;
  region.ssim = ssim_sum / static_cast<double>(n);
  return region;
}

void CheckImage(const cv::Mat& image, const cv::Size& size, int type, const char* what) {
  RAYSPACE_CHECK(image.type() == type && image.size() == size,
                 what << ": " << image.cols << "x" << image.rows << " type " << image.type()
                      << ", expected " << size.width << "x" << size.height << " type " << type);
}

}  // namespace

PixelLabels LabelPixels(const mosaic::RayMesh& mesh, const mosaic::TilingReport& tiling,
                        bool use_copy_path) {
  RAYSPACE_CHECK(tiling.types.size() == mesh.triangles.size());
  PixelLabels labels;
  labels.type = cv::Mat(mesh.height, mesh.width, CV_8S, cv::Scalar(-1));
  labels.copy = cv::Mat(mesh.height, mesh.width, CV_8U, cv::Scalar(0));
  for (int y = 0; y < mesh.height; ++y) {
    auto* type = labels.type.ptr<int8_t>(y);
    auto* copy = labels.copy.ptr<uint8_t>(y);
    for (int x = 0; x < mesh.width; ++x) {
      const int triangle = mosaic::TriangleAt(mesh, x, y);
      const auto& t = tiling.types[triangle];
      if (t) type[x] = static_cast<int8_t>(mosaic::TypeIndex(*t));
      const auto& tri = mesh.triangles[triangle];
      const bool covered = mesh.vertices[tri[0]].covered && mesh.vertices[tri[1]].covered &&
                           mesh.vertices[tri[2]].covered;
      copy[x] = covered && use_copy_path && mosaic::CopyFragment(mesh, triangle) >= 0 ? 1 : 0;
    }
  }
  return labels;
}

RegionAccuracy CompareRegion(const cv::Mat& image, const cv::Mat& truth, const cv::Mat& mask) {
  CheckImage(image, truth.size(), CV_32FC4, "image");
  CheckImage(truth, image.size(), CV_32FC4, "truth");
  CheckImage(mask, image.size(), CV_8U, "mask");
  cv::Mat a, b;
  PrepareRgb(image, truth, mask, &a, &b);
  return Region(a, b, SsimMap(a, b), mask);
}

AccuracyReport MeasureAccuracy(const cv::Mat& image, const cv::Mat& coverage, const cv::Mat& truth,
                               const cv::Mat& truth_coverage, const PixelLabels& labels) {
  const cv::Size size = image.size();
  CheckImage(image, size, CV_32FC4, "image");
  CheckImage(truth, size, CV_32FC4, "truth");
  CheckImage(coverage, size, CV_32FC2, "coverage");
  CheckImage(truth_coverage, size, CV_32FC2, "truth coverage");
  CheckImage(labels.type, size, CV_8S, "labels.type");
  CheckImage(labels.copy, size, CV_8U, "labels.copy");
  // Coverage fractions are means of N^2 samples in float: 1 within rounding.
  constexpr float kWhole = 1.0f - 1e-4f;
  AccuracyReport report;
  cv::Mat compared(size, CV_8U, cv::Scalar(0));
  for (int y = 0; y < size.height; ++y) {
    const auto* c = coverage.ptr<cv::Vec2f>(y);
    const auto* t = truth_coverage.ptr<cv::Vec2f>(y);
    auto* m = compared.ptr<uint8_t>(y);
    for (int x = 0; x < size.width; ++x) {
      ++report.pixels;
      if (c[x][0] <= 0) {
        ++report.outside_fragments;
        continue;
      }
      const bool unseen = c[x][1] < 0.5f * c[x][0];
      if (unseen) ++report.unseen;
      if (t[x][1] < kWhole) ++report.truth_unseen;
      if (c[x][0] >= kWhole && t[x][1] >= kWhole) {
        m[x] = 1;
        if (unseen) ++report.unseen_compared;
      }
    }
  }
  cv::Mat a, b;
  PrepareRgb(image, truth, compared, &a, &b);
  const cv::Mat ssim = SsimMap(a, b);
  report.all = Region(a, b, ssim, compared);
  cv::Mat copied = compared & labels.copy;
  cv::Mat ray_lookup = compared & (labels.copy == 0);
  report.copied = Region(a, b, ssim, copied);
  report.ray_lookup = Region(a, b, ssim, ray_lookup);
  for (int k = 0; k < mosaic::kGlcTypeCount; ++k) {
    cv::Mat of_type = compared & (labels.type == k);
    report.per_type[k] = Region(a, b, ssim, of_type);
  }
  return report;
}

nlohmann::json ToJson(const RegionAccuracy& region) {
  nlohmann::json json = {{"pixels", region.pixels}, {"mse", region.mse}};
  json["psnr_db"] = region.psnr_db ? nlohmann::json(*region.psnr_db) : nlohmann::json();
  json["ssim"] = region.ssim ? nlohmann::json(*region.ssim) : nlohmann::json();
  return json;
}

nlohmann::json ToJson(const AccuracyReport& report) {
  nlohmann::json json = ToJson(report.all);
  nlohmann::json per_type = nlohmann::json::object();
  for (glc::GlcType type : glc::kAllGlcTypes) {
    const RegionAccuracy& region = report.per_type[mosaic::TypeIndex(type)];
    if (region.pixels > 0) per_type[std::string(glc::ToString(type))] = ToJson(region);
  }
  json["regions"] = {{"copied", ToJson(report.copied)},
                     {"ray_lookup", ToJson(report.ray_lookup)},
                     {"per_type", per_type}};
  json["holes"] = {{"pixels", report.pixels},
                   {"outside_fragments", report.outside_fragments},
                   {"unseen", report.unseen},
                   {"unseen_compared", report.unseen_compared},
                   {"truth_unseen", report.truth_unseen}};
  return json;
}

}  // namespace rayspace::apps
