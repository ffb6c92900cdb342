// Accuracy figures: hand-worked PSNR, SSIM bounds, hole classes, regions.
#include "apps/accuracy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "glc/classify.h"

namespace rayspace::apps {
namespace {

constexpr int kW = 40, kH = 30;

cv::Mat Flat(float value) { return cv::Mat(kH, kW, CV_32FC4, cv::Scalar(value, value, value, 1)); }
cv::Mat FullCoverage() { return cv::Mat(kH, kW, CV_32FC2, cv::Scalar(1, 1)); }

// A textured truth: a smooth pattern, not constant (SSIM needs structure).
cv::Mat Pattern() {
  cv::Mat image(kH, kW, CV_32FC4);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const float v = 0.5f + 0.4f * std::sin(0.5f * x) * std::cos(0.3f * y);
      image.at<cv::Vec4f>(y, x) = cv::Vec4f(v, 1 - v, 0.5f, 1);
    }
  }
  return image;
}

PixelLabels Labels() {
  PixelLabels labels;
  labels.type = cv::Mat(kH, kW, CV_8S, cv::Scalar(mosaic::TypeIndex(glc::GlcType::kPinhole)));
  labels.copy = cv::Mat(kH, kW, CV_8U, cv::Scalar(1));
  // The right half: ray-looked-up cross-slits.
  labels.type.colRange(kW / 2, kW).setTo(mosaic::TypeIndex(glc::GlcType::kXslit));
  labels.copy.colRange(kW / 2, kW).setTo(0);
  return labels;
}

TEST(Accuracy, IdenticalImagesGive99DbAndSsimOne) {
  const cv::Mat truth = Pattern();
  const AccuracyReport r = MeasureAccuracy(truth, FullCoverage(), truth, FullCoverage(), Labels());
  EXPECT_EQ(r.all.pixels, kW * kH);
  EXPECT_DOUBLE_EQ(*r.all.psnr_db, 99.0);
  EXPECT_NEAR(*r.all.ssim, 1.0, 1e-6);
  EXPECT_EQ(r.outside_fragments, 0);
  EXPECT_EQ(r.unseen, 0);
}

TEST(Accuracy, HandWorkedPsnrOfAUniformError) {
  // 0.1 on every channel of every pixel: MSE 0.01, PSNR 20 dB exactly.
  const AccuracyReport r =
      MeasureAccuracy(Flat(0.6f), FullCoverage(), Flat(0.5f), FullCoverage(), Labels());
  EXPECT_NEAR(r.all.mse, 0.01, 1e-7);
  EXPECT_NEAR(*r.all.psnr_db, 20.0, 1e-4);
  EXPECT_LT(*r.all.ssim, 1.0);
  // Only the copied half wrong: the regions tell them apart.
  cv::Mat image = Flat(0.5f);
  image.colRange(0, kW / 2).setTo(cv::Scalar(0.6, 0.6, 0.6, 1));
  const AccuracyReport half =
      MeasureAccuracy(image, FullCoverage(), Flat(0.5f), FullCoverage(), Labels());
  EXPECT_NEAR(*half.copied.psnr_db, 20.0, 1e-4);
  EXPECT_DOUBLE_EQ(*half.ray_lookup.psnr_db, 99.0);
  EXPECT_NEAR(*half.all.psnr_db, 10 * std::log10(1 / 0.005), 1e-3);
  EXPECT_EQ(half.per_type[mosaic::TypeIndex(glc::GlcType::kPinhole)].pixels, kW / 2 * kH);
  EXPECT_EQ(half.per_type[mosaic::TypeIndex(glc::GlcType::kXslit)].pixels, kW / 2 * kH);
  EXPECT_EQ(half.per_type[mosaic::TypeIndex(glc::GlcType::kEpi)].pixels, 0);
  EXPECT_FALSE(half.per_type[mosaic::TypeIndex(glc::GlcType::kEpi)].psnr_db.has_value());
}

TEST(Accuracy, SsimFallsWithNoiseAndIsBounded) {
  const cv::Mat truth = Pattern();
  cv::Mat noisy = truth.clone();
  cv::RNG rng(7);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      for (int c = 0; c < 3; ++c) noisy.at<cv::Vec4f>(y, x)[c] += rng.gaussian(0.1);
    }
  }
  const AccuracyReport r = MeasureAccuracy(noisy, FullCoverage(), truth, FullCoverage(), Labels());
  EXPECT_LT(*r.all.ssim, 0.9);
  EXPECT_GT(*r.all.ssim, -1.0);
  EXPECT_LT(*r.all.psnr_db, 25.0);
}

TEST(Accuracy, HolesAreToldApart) {
  cv::Mat coverage = FullCoverage(), truth_coverage = FullCoverage();
  // Column 0: outside every fragment. Column 1: covered, the source sees nothing.
  // Column 2: the truth sees nothing (sky). Column 3: a partly covered edge pixel.
  coverage.col(0).setTo(cv::Scalar(0, 0));
  truth_coverage.col(0).setTo(cv::Scalar(0, 0));
  coverage.col(1).setTo(cv::Scalar(1, 0));
  truth_coverage.col(2).setTo(cv::Scalar(1, 0));
  coverage.col(3).setTo(cv::Scalar(0.5, 0.5));
  truth_coverage.col(3).setTo(cv::Scalar(0.5, 0.5));
  const cv::Mat truth = Pattern();
  const AccuracyReport r = MeasureAccuracy(truth, coverage, truth, truth_coverage, Labels());
  EXPECT_EQ(r.pixels, kW * kH);
  EXPECT_EQ(r.outside_fragments, kH);
  EXPECT_EQ(r.unseen, kH);
  EXPECT_EQ(r.unseen_compared, kH);   // column 1 is still compared
  EXPECT_EQ(r.truth_unseen, 2 * kH);  // columns 2 and 3
  EXPECT_EQ(r.all.pixels, (kW - 3) * kH);
  const nlohmann::json json = ToJson(r);
  EXPECT_EQ(json["holes"]["outside_fragments"], kH);
  EXPECT_EQ(json["holes"]["unseen"], kH);
  EXPECT_TRUE(json["regions"]["per_type"].contains("xslit"));
  EXPECT_FALSE(json["regions"]["per_type"].contains("epi"));
}

TEST(Accuracy, MismatchedSizesAreAProgrammingError) {
  const cv::Mat small(kH - 1, kW, CV_32FC4, cv::Scalar::all(0));
  EXPECT_THROW(MeasureAccuracy(small, FullCoverage(), Pattern(), FullCoverage(), Labels()),
               std::logic_error);
}

}  // namespace
}  // namespace rayspace::apps
