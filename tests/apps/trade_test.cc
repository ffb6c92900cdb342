// rayspace trade: Pareto front and choices on hand-made rows, sweep errors, and
// a small demo layout swept end to end — its layout_default row agrees with
// the PSNR of `rayspace render --ground-truth` (its report, and recomputed from
// the written images).
#include "apps/trade.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/accuracy.h"
#include "apps/demo.h"
#include "base/error.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "tests/run_rayspace.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  return fs::temp_directory_path() / ("rayspace_trade_" + name + "_" + std::to_string(::getpid()));
}

TradeRow Row(double seconds, std::optional<double> db, int cell = 16) {
  TradeRow row;
  row.config.cell_px = cell;
  row.seconds = seconds;
  row.psnr_db = db;
  return row;
}

TEST(TradePareto, FrontKeepsOnlyUndominatedRows) {
  std::vector<TradeRow> rows = {Row(1, 30),   Row(2, 35),           Row(2, 33), Row(3, 34),
                                Row(0.5, 20), Row(4, std::nullopt), Row(1, 30)};
  MarkPareto(rows);
  EXPECT_TRUE(rows[0].pareto);   // fast and fair
  EXPECT_TRUE(rows[1].pareto);   // the most accurate
  EXPECT_FALSE(rows[2].pareto);  // as slow as [1], less accurate
  EXPECT_FALSE(rows[3].pareto);  // slower and less accurate than [1]
  EXPECT_TRUE(rows[4].pareto);   // the fastest
  EXPECT_FALSE(rows[5].pareto);  // no PSNR
  EXPECT_TRUE(rows[6].pareto);   // ties with [0]: neither dominates
  EXPECT_EQ(FastestReaching(rows, 31), 1u);
  EXPECT_EQ(FastestReaching(rows, 10), 4u);
  EXPECT_FALSE(FastestReaching(rows, 36));
}

TEST(TradeQuality, ChoicesFromATable) {
  nlohmann::json table = {{"rows", nlohmann::json::array()}};
  const std::vector<std::tuple<int, double, double>> rows = {
      {32, 0.5, 25}, {16, 1, 33.5}, {8, 3, 34}};
  for (const auto& [cell, seconds, db] : rows) {
    TradeConfig config;
    config.cell_px = cell;
    table["rows"].push_back({{"config", ToJson(config)}, {"seconds", seconds}, {"psnr_db", db}});
  }
  EXPECT_EQ(ChooseQuality(table, Quality::kFast, std::nullopt, "t.json").config.cell_px, 32);
  EXPECT_EQ(ChooseQuality(table, Quality::kBest, std::nullopt, "t.json").config.cell_px, 8);
  // auto: the fastest within 1 dB of the best (34): 33.5 dB at 1 s.
  EXPECT_EQ(ChooseQuality(table, Quality::kAuto, std::nullopt, "t.json").config.cell_px, 16);
  EXPECT_EQ(ChooseQuality(table, Quality::kAuto, 20.0, "t.json").config.cell_px, 32);
  EXPECT_THROW(ChooseQuality(table, Quality::kAuto, 40.0, "t.json"), InputError);
  table["rows"][0]["config"]["proxy"] = "sphere";
  try {
    ChooseQuality(table, Quality::kFast, std::nullopt, "t.json");
    FAIL() << "a bad proxy is an input error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.json.rows[0].config.proxy"), std::string::npos)
        << e.what();
  }
}

int RunRayspace(const std::string& arguments, const fs::path& scratch,
                std::string* err_text = nullptr) {
  const test_support::RayspaceRun run = test_support::RunRayspace(arguments, scratch);
  if (err_text) *err_text = run.err;
  return run.code;
}

class TradeDemoTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(TempDir("demo"));
    fs::remove_all(*dir_);
    try {
      Prepare();
    } catch (const std::exception& e) {
      setup_error_ = new std::string(e.what());
    }
  }
  // A failed set-up fails every test (gtest would only skip them).
  void SetUp() override {
    if (setup_error_ != nullptr) FAIL() << "set-up: " << *setup_error_;
  }
  static void Prepare() {
    DemoOptions demo;
    demo.output = *dir_ / "demo";
    demo.image_width = 96;
    demo.image_height = 72;
    demo.frame_spacing = 15;
    demo.key_views = 3;
    demo.quiet = true;
    RunDemo(demo);
    TradeOptions options;
    options.layout = *dir_ / "demo" / "layout.json";
    options.output = *dir_ / "trade";
    options.repeat = 1;
    options.sweeps = {"cell_px=8,16,auto", "views=1,2", "supersampling=1"};
    options.target_db = 10;
    options.quiet = true;
    result_ = new TradeResult(RunTrade(options));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete result_;
    delete setup_error_;
  }
  static fs::path* dir_;
  static TradeResult* result_;
  static std::string* setup_error_;
};
fs::path* TradeDemoTest::dir_ = nullptr;
TradeResult* TradeDemoTest::result_ = nullptr;
std::string* TradeDemoTest::setup_error_ = nullptr;

TEST_F(TradeDemoTest, GridRowsFrontAndFiles) {
  // cell 8,16,auto x views 1,2 x proxy plane,depth_maps (supersampling 1 only).
  ASSERT_EQ(result_->rows.size(), 12u);
  int defaults = 0, front = 0;
  for (const TradeRow& row : result_->rows) {
    defaults += row.layout_default ? 1 : 0;
    front += row.pareto ? 1 : 0;
    ASSERT_TRUE(row.psnr_db.has_value());
    EXPECT_GT(*row.psnr_db, 15.0);
    EXPECT_GT(row.seconds, 0.0);
    EXPECT_EQ(row.runs_s.size(), 1u);
  }
  EXPECT_EQ(defaults, 1);
  EXPECT_GE(front, 1);
  ASSERT_TRUE(result_->target_row.has_value());
  const nlohmann::json json = io::ReadJsonFile(*dir_ / "trade" / "trade.json");
  EXPECT_EQ(json["truth"]["kind"], "ray_traced");
  EXPECT_EQ(json["rows"].size(), 12u);
  EXPECT_EQ(json["rows"][0]["config"]["cell_px"], "auto");  // sorted first
  EXPECT_TRUE(json["rows"][0]["config"].contains("proxy"));
  EXPECT_TRUE(json["rows"][0].contains("pareto"));
  EXPECT_TRUE(json["rows"][0].contains("layout_default"));
  std::ifstream csv(*dir_ / "trade" / "trade.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 13);
  const io::ImageHeader png = io::ReadImageHeader(*dir_ / "trade" / "trade.png");
  EXPECT_EQ(png.width, 1200);
  EXPECT_EQ(png.height, 800);
  // Depth maps beat the plane z = 0 over a city at equal settings, where rays are
  // looked up (this small demo's key views leave gaps of 8 px, which the 8 and 16 px
  // cells bridge by ray lookup and the adapted cells, at 4 px there, leave open).
  for (const TradeRow& a : result_->rows) {
    for (const TradeRow& b : result_->rows) {
      if (a.ray_lookup_psnr_db && a.config.cell_px == b.config.cell_px &&
          a.config.views == b.config.views &&
          a.config.proxy == lightfield::DepthProxy::kDepthMaps &&
          b.config.proxy == lightfield::DepthProxy::kPlane) {
        EXPECT_GT(*a.psnr_db, *b.psnr_db) << ShortLabel(a.config);
      }
    }
  }
}

TEST_F(TradeDemoTest, LayoutDefaultAgreesWithRenderGroundTruth) {
  const TradeRow* own = nullptr;
  for (const TradeRow& row : result_->rows) {
    if (row.layout_default) own = &row;
  }
  ASSERT_NE(own, nullptr);
  const fs::path out = *dir_ / "render";
  fs::create_directories(out);
  std::string err;
  ASSERT_EQ(
      RunRayspace("render -q " + (*dir_ / "demo" / "layout.json").string() + " -o " +
                      (out / "pano.png").string() + " --ground-truth " + (out / "gt.png").string() +
                      " --report " + (out / "report.json").string(),
                  out, &err),
      0)
      << err;
  const nlohmann::json report = io::ReadJsonFile(out / "report.json");
  // Same rays, same light field, same truth: the same number.
  EXPECT_NEAR(report["accuracy"]["psnr_db"].get<double>(), *own->psnr_db, 1e-9);
  // Recomputed from the 8-bit files: pixels the truth covers wholly (alpha 255).
  const cv::Mat pano = io::ReadImage(out / "pano.png", io::PixelType::kFloat);
  const cv::Mat truth = io::ReadImage(out / "gt.png", io::PixelType::kFloat);
  ASSERT_EQ(pano.size(), truth.size());
  ASSERT_EQ(pano.channels(), 4);
  cv::Mat mask(truth.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < truth.rows; ++y) {
    for (int x = 0; x < truth.cols; ++x) {
      mask.at<uint8_t>(y, x) = truth.at<cv::Vec4f>(y, x)[3] >= 1.0f ? 1 : 0;
    }
  }
  const RegionAccuracy files = CompareRegion(pano, truth, mask);
  EXPECT_NEAR(*files.psnr_db, *own->psnr_db, 0.15) << "8-bit rounding only";
  EXPECT_EQ(files.pixels, report["accuracy"]["pixels"].get<int64_t>());
}

// The layout with "cell_px": "auto" renders what the trade's auto row measured,
// and its report says how the cells were adapted.
TEST_F(TradeDemoTest, AdaptedCellsRowAgreesWithRenderGroundTruth) {
  const TradeRow* adapted = nullptr;
  for (const TradeRow& row : result_->rows) {
    if (row.config.cell_px == kAutoCells && row.config.views == 2 &&
        row.config.proxy == lightfield::DepthProxy::kDepthMaps) {
      adapted = &row;
    }
  }
  ASSERT_NE(adapted, nullptr);
  nlohmann::json layout = io::ReadJsonFile(*dir_ / "demo" / "layout.json");
  layout["mesh"] = {{"cell_px", "auto"}};
  const fs::path out = *dir_ / "render_auto";
  fs::create_directories(out);
  const fs::path layout_file = *dir_ / "demo" / "layout_auto.json";  // beside its sequence
  io::WriteJsonFileAtomic(layout_file, layout);
  std::string err;
  ASSERT_EQ(RunRayspace("render -q " + layout_file.string() + " -o " + (out / "pano.png").string() +
                            " --ground-truth " + (out / "gt.png").string() + " --report " +
                            (out / "report.json").string(),
                        out, &err),
            0)
      << err;
  const nlohmann::json report = io::ReadJsonFile(out / "report.json");
  EXPECT_NEAR(report["accuracy"]["psnr_db"].get<double>(), *adapted->psnr_db, 1e-9);
  const nlohmann::json& mesh = report["mesh"];
  EXPECT_EQ(mesh["cell_px"], "auto");
  EXPECT_LT(mesh["adaptive"]["cells"].get<int>(), mesh["adaptive"]["uniform_cells"].get<int>());
  EXPECT_LE(mesh["adaptive"]["max_error_px"].get<double>(),
            mesh["adaptive"]["tolerance_px"].get<double>());
  EXPECT_NE(mesh["adaptive"]["why"].get<std::string>().find("cells"), std::string::npos);
}

// `layout panorama --cell auto` writes adapted cells; a bad --cell is one line,
// exit 2, and no file.
TEST_F(TradeDemoTest, GeneratedLayoutTakesAdaptedCells) {
  const fs::path out = *dir_ / "generated";
  const std::string sequence = (*dir_ / "demo" / "sequence" / "views.json").string();
  std::string err;
  ASSERT_EQ(RunRayspace("layout panorama -q " + sequence + " -o " + (out / "auto.json").string() +
                            " --cell auto",
                        out, &err),
            0)
      << err;
  const nlohmann::json layout = io::ReadJsonFile(out / "auto.json");
  EXPECT_EQ(layout["mesh"]["cell_px"], "auto");
  EXPECT_EQ(layout["mesh"]["min_px"], 4);
  ASSERT_EQ(RunRayspace("render -q " + (out / "auto.json").string() + " -o " +
                            (out / "auto.png").string() + " --report " +
                            (out / "auto_report.json").string(),
                        out, &err),
            0)
      << err;
  const nlohmann::json report = io::ReadJsonFile(out / "auto_report.json");
  EXPECT_EQ(report["mesh"]["cell_px"], "auto");
  EXPECT_LT(report["mesh"]["adaptive"]["cells"].get<int>(),
            report["mesh"]["adaptive"]["uniform_cells"].get<int>());

  EXPECT_EQ(RunRayspace("layout panorama -q " + sequence + " -o " + (out / "bad.json").string() +
                            " --cell big",
                        out, &err),
            2);
  EXPECT_NE(err.find("--cell: expected a cell size in pixels or auto, got \"big\""),
            std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(out / "bad.json"));
}

TEST(TradeInput, BadSweepsAreOneLineErrors) {
  const fs::path scratch = TempDir("bad");
  fs::remove_all(scratch);
  fs::create_directories(scratch);
  const fs::path layout = fs::path(RAYSPACE_SOURCE_DIR) / "examples" / "layouts" / "missing.json";
  std::string err;
  EXPECT_EQ(
      RunRayspace("trade " + layout.string() + " -o " + (scratch / "out").string(), scratch, &err),
      2);
  EXPECT_NE(err.find("missing.json"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(scratch / "out"));
  TradeOptions options;
  options.layout = layout;
  options.output = scratch / "out";
  for (const std::string sweep : {"zoom=1,2", "cell_px=0", "views", "proxy=sphere"}) {
    options.sweeps = {sweep};
    try {
      RunTrade(options);
      ADD_FAILURE() << sweep << " is an input error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--sweep " + sweep), std::string::npos) << e.what();
    }
  }
  options.sweeps = {};
  options.repeat = 0;
  EXPECT_THROW(RunTrade(options), InputError);
  EXPECT_FALSE(fs::exists(scratch / "out"));
  fs::remove_all(scratch);
}

}  // namespace
}  // namespace rayspace::apps
