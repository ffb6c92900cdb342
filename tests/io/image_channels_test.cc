// Named channels and NumPy .npy files: what other tools read back.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <unistd.h>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <opencv2/core.hpp>

#include "base/error.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/npy.h"

namespace rayspace::io {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kRayChannels = {"origin.x",    "origin.y",    "origin.z",
                                               "direction.x", "direction.y", "direction.z"};

class ImageChannelsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rayspace_io_channels_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // stdout of a shell command; exit status in *status.
  static std::string Run(const std::string& command, int* status) {
    std::string out;
    FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
    if (pipe == nullptr) return out;
    char buffer[4096];
    size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
    const int raw = ::pclose(pipe);
    *status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    return out;
  }
  static std::string Bytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  static cv::Mat Rays(int height, int width) {
    cv::Mat rays(height, width, CV_32FC(6));
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        for (int c = 0; c < 6; ++c) rays.ptr<float>(y)[6 * x + c] = 100.0f * y + x + 0.125f * c;
      }
    }
    return rays;
  }
  fs::path dir_;
};

TEST_F(ImageChannelsTest, ExrChannelNamesReadBackByOpenImageIO) {
  const cv::Mat rays = Rays(3, 4);
  const fs::path file = dir_ / "rays.exr";
  WriteImage(file, rays, PixelType::kFloat, kRayChannels);
  auto input = OIIO::ImageInput::open(file.string());
  ASSERT_TRUE(input);
  const OIIO::ImageSpec& spec = input->spec();
  ASSERT_EQ(spec.nchannels, 6);
  EXPECT_EQ(spec.alpha_channel, -1);  // direction.x is not alpha
  // Every named channel holds its values (looked up by name, whatever order the
  // reader lists them in).
  std::vector<float> values(static_cast<size_t>(3) * 4 * 6);
  ASSERT_TRUE(input->read_image(0, 0, 0, 6, OIIO::TypeDesc::FLOAT, values.data()));
  for (int c = 0; c < 6; ++c) {
    const int index = spec.channelindex(kRayChannels[c]);
    ASSERT_GE(index, 0) << kRayChannels[c];
    for (int y = 0; y < 3; ++y) {
      for (int x = 0; x < 4; ++x) {
        EXPECT_EQ(values[(y * 4 + x) * 6 + index], rays.ptr<float>(y)[6 * x + c])
            << kRayChannels[c];
      }
    }
  }
  // The file lists the channels alphabetically (OpenEXR's order), so readers that
  // go by position see direction.* first: docs/ray_export.md says to go by name.
  EXPECT_EQ(spec.channelnames[0], "direction.x");
  // ReadImageChannels puts them back in the order asked for.
  EXPECT_EQ(cv::norm(ReadImageChannels(file, kRayChannels), rays, cv::NORM_INF), 0.0);
  try {
    ReadImageChannels(file, {"origin.x", "colour"});
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("no channel \"colour\""), std::string::npos);
  }
  // Without names: OpenImageIO's defaults, as before.
  WriteImage(dir_ / "plain.exr", rays, PixelType::kFloat);
  auto plain = OIIO::ImageInput::open((dir_ / "plain.exr").string());
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->spec().channelindex("R"), 0);
}

TEST_F(ImageChannelsTest, ExrChannelNamesShownByOiiotool) {
  const fs::path file = dir_ / "rays.exr";
  WriteImage(file, Rays(2, 2), PixelType::kFloat, kRayChannels);
  int status = -1;
  const std::string info = Run("oiiotool --info -v '" + file.string() + "'", &status);
  ASSERT_EQ(status, 0) << info;
  for (const std::string& name : kRayChannels) {
    EXPECT_NE(info.find(name), std::string::npos) << name << " not in:\n" << info;
  }
  EXPECT_EQ(info.find("channel4"), std::string::npos) << info;
  EXPECT_EQ(info.find("alpha channel"), std::string::npos) << info;
}

TEST_F(ImageChannelsTest, NpyHeaderAndValues) {
  const cv::Mat rays = Rays(5, 7);
  const fs::path file = dir_ / "rays.npy";
  WriteImage(file, rays, PixelType::kFloat, kRayChannels);
  const std::string bytes = Bytes(file);
  // Magic, version 1.0, header length; the dict; data at a multiple of 64.
  ASSERT_GE(bytes.size(), 10u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  const size_t header_length = static_cast<unsigned char>(bytes[8]) |
                               static_cast<size_t>(static_cast<unsigned char>(bytes[9])) << 8;
  const size_t data_offset = 10 + header_length;
  EXPECT_EQ(data_offset % 64, 0u);
  const std::string dict = bytes.substr(10, header_length);
  EXPECT_EQ(dict.rfind("{'descr': '<f4', 'fortran_order': False, 'shape': (5, 7, 6), }", 0), 0u)
      << dict;
  EXPECT_EQ(dict.back(), '\n');
  EXPECT_EQ(bytes.size(), data_offset + 5 * 7 * 6 * 4);
  // Little-endian float32 in C order: element (y, x, c) at (y*W + x)*C + c.
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 7; ++x) {
      for (int c = 0; c < 6; ++c) {
        const size_t at = data_offset + ((y * 7 + x) * 6 + c) * 4;
        uint32_t bits = 0;
        for (int k = 0; k < 4; ++k) {
          bits |= uint32_t(static_cast<unsigned char>(bytes[at + k])) << (8 * k);
        }
        float value;
        std::memcpy(&value, &bits, 4);
        EXPECT_EQ(value, 100.0f * y + x + 0.125f * c);
      }
    }
  }
  // And back through the image reader.
  const cv::Mat back = ReadImage(file);
  ASSERT_EQ(back.type(), CV_32FC(6));
  EXPECT_EQ(cv::norm(back, rays, cv::NORM_INF), 0.0);
  const ImageHeader header = ReadImageHeader(file);
  EXPECT_EQ(header.width, 7);
  EXPECT_EQ(header.height, 5);
  EXPECT_EQ(header.channels, 6);
}

TEST_F(ImageChannelsTest, NpyReadByNumPy) {
  const fs::path file = dir_ / "rays.npy";
  WriteImage(file, Rays(5, 7), PixelType::kFloat);
  int status = -1;
  const std::string out =
      Run("/usr/bin/python3 -c \"import numpy; a = numpy.load('" + file.string() +
              "'); print(a.dtype, a.shape, a[4, 6, 5], a[1, 2, 3])\"",
          &status);
  ASSERT_EQ(status, 0) << out;
  EXPECT_EQ(out, "float32 (5, 7, 6) 406.625 102.375\n");
}

TEST_F(ImageChannelsTest, ReadImageChannelsByName) {
  const cv::Mat rays = Rays(3, 5);
  for (const char* name : {"rays.exr", "rays.npy"}) {
    const fs::path file = dir_ / name;
    WriteImage(file, rays, PixelType::kFloat, kRayChannels);
    // In the asked order, whatever the file's own order (EXR: alphabetical).
    const cv::Mat back = ReadImageChannels(file, kRayChannels);
    ASSERT_EQ(back.type(), CV_32FC(6)) << name;
    EXPECT_EQ(cv::norm(back, rays, cv::NORM_INF), 0.0) << name;
  }
  // A subset by name, in another order.
  const cv::Mat directions = ReadImageChannels(dir_ / "rays.exr", {"direction.z", "origin.x"});
  ASSERT_EQ(directions.channels(), 2);
  EXPECT_EQ(directions.at<cv::Vec2f>(2, 4)[0], rays.ptr<float>(2)[6 * 4 + 5]);
  EXPECT_EQ(directions.at<cv::Vec2f>(2, 4)[1], rays.ptr<float>(2)[6 * 4 + 0]);
  try {
    ReadImageChannels(dir_ / "rays.exr", {"origin.x", "origin.w"});
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("origin.w"), std::string::npos) << error.what();
  }
  // No names to go by: the channel count must match.
  EXPECT_THROW(ReadImageChannels(dir_ / "rays.npy", {"origin.x", "origin.y"}), InputError);
}

TEST_F(ImageChannelsTest, BadNpyUseIsAnInputError) {
  const cv::Mat image(2, 2, CV_32FC1, cv::Scalar(1));
  EXPECT_THROW(WriteImage(dir_ / "half.npy", image, PixelType::kHalf), InputError);
  EXPECT_FALSE(fs::exists(dir_ / "half.npy"));
  WriteTextFileAtomic(dir_ / "text.npy", "not numpy");
  try {
    ReadImage(dir_ / "text.npy");
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("text.npy"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("NumPy"), std::string::npos);
  }
  // A float64 array.
  std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 1), }";
  dict.append(128 - 10 - dict.size() - 1, ' ');
  dict.push_back('\n');
  WriteTextFileAtomic(dir_ / "f8.npy", std::string("\x93NUMPY\x01\x00", 8) + char(dict.size()) +
                                           '\0' + dict + std::string(8, '\0'));
  try {
    ReadImage(dir_ / "f8.npy");
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("<f8"), std::string::npos) << error.what();
  }
  // Values cut short.
  WriteImage(dir_ / "whole.npy", cv::Mat(4, 4, CV_32FC2, cv::Scalar(1, 2)), PixelType::kFloat);
  const std::string whole = Bytes(dir_ / "whole.npy");
  WriteTextFileAtomic(dir_ / "short.npy", whole.substr(0, whole.size() - 4));
  EXPECT_THROW(ReadImage(dir_ / "short.npy"), InputError);
}

}  // namespace
}  // namespace rayspace::io
