// The FileStorage text reader against OpenCV's own writer and reader, on hand
// edits, and on every truncation of a valid file.
#include "calib/filestorage_text.h"

#include <charconv>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "base/error.h"
#include "tests/calib/test_util.h"
#include "tests/error_of.h"

namespace rayspace::calib {
namespace {

using test_support::ErrorOf;

using namespace std::string_literals;
using Kind = StorageNode::Kind;
const std::filesystem::path kFile = "cam.yml";

// What OpenCV writes with every kind of node a calibration file holds.
std::string WrittenByOpenCv(const char* format) {
  cv::FileStorage out(format, cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  out << "nframes" << 13 << "square_size" << 0.025 << "aspectRatio" << 1.0;
  out << "calibration_time"
      << "Tue Dec 22 15:00:00 2026";
  out << "note"
      << "a \"quoted\" <tag> & 'apostrophe': # not a comment";
  out << "camera_matrix" << cv::Mat(cv::Matx33d(535.9, 0, 342.3, 0, 535.9, 235.6, 0, 0, 1));
  out << "per_view_errors" << cv::Mat(cv::Matx<float, 4, 1>(0.19f, 1.18f, -2.5e-7f, 3e8f));
  out << "counts" << std::vector<int>{1, -2, 3};
  out << "empty_list" << std::vector<int>{};
  out << "board"
      << "{"
      << "width" << 9 << "height" << 6 << "}";
  out << "views"
      << "[";
  for (int i = 0; i < 3; ++i) {
    out << "{"
        << "id" << i << "pose" << cv::Mat(cv::Matx13d(0.1 * i, -0.2, 1e-300)) << "}";
  }
  out << "]";
  out << "points"
      << "[:" << 1.5 << 2.5 << "]";
  return out.releaseAndGetString();
}

// A StorageNode against OpenCV's reading of the same text.
void ExpectSame(const StorageNode& node, const cv::FileNode& expected, const std::string& where) {
  SCOPED_TRACE(where);
  if (expected.isMap()) {
    ASSERT_EQ(node.kind, Kind::kMap);
    std::vector<std::string> keys;
    for (const std::string& key : expected.keys()) {
      if (key != "type_id") keys.push_back(key);
    }
    ASSERT_EQ(node.members.size(), keys.size());
    for (size_t i = 0; i < keys.size(); ++i) {
      EXPECT_EQ(node.members[i].key, keys[i]);
      ExpectSame(node.members[i].value, expected[keys[i]], where + "." + keys[i]);
    }
  } else if (expected.isSeq()) {
    ASSERT_EQ(node.kind, Kind::kSequence);
    ASSERT_EQ(node.items.size(), expected.size());
    for (size_t i = 0; i < node.items.size(); ++i) {
      ExpectSame(node.items[i], expected[static_cast<int>(i)],
                 where + "[" + std::to_string(i) + "]");
    }
  } else if (expected.isInt()) {
    ASSERT_EQ(node.kind, Kind::kScalar);
    int value = 0;
    const auto [end, error] =
        std::from_chars(node.scalar.data(), node.scalar.data() + node.scalar.size(), value);
    EXPECT_TRUE(error == std::errc() && end == node.scalar.data() + node.scalar.size());
    EXPECT_EQ(value, static_cast<int>(expected));
  } else if (expected.isReal()) {
    ASSERT_EQ(node.kind, Kind::kScalar);
    EXPECT_EQ(std::stod(node.scalar), static_cast<double>(expected)) << node.scalar;
  } else if (expected.isString()) {
    ASSERT_EQ(node.kind, Kind::kScalar);
    EXPECT_EQ(node.scalar, static_cast<std::string>(expected));
  } else {
    EXPECT_EQ(node.kind, Kind::kEmpty);
  }
}

TEST(FileStorageText, ReadsWhatOpenCvWritesAsOpenCvReadsIt) {
  for (const char* format : {".yml", ".xml", ".json"}) {
    SCOPED_TRACE(format);
    const std::string text = WrittenByOpenCv(format);
    const StorageNode root = ParseFileStorageText(text, std::string("cam") + format);
    cv::FileStorage in(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    ExpectSame(root, in.root(), "root");
    ASSERT_NE(root.Find("camera_matrix"), nullptr);
    EXPECT_EQ(root.Find("camera_matrix")->type_id, "opencv-matrix");
    EXPECT_EQ(root.Find("views")->items[2].Find("pose")->type_id, "opencv-matrix");
  }
}

TEST(FileStorageText, ReadsHandEditedYaml) {
  const std::string text =
      "\xEF\xBB\xBF# written by hand\r\n"
      "image_width: 640   # pixels\r\n"
      "\"quoted key\": 'it''s'\r\n"
      "list:\r\n"
      "- a\r\n"
      "- name: b\r\n"
      "  value: [ 1,\r\n"
      "     2, ]   # trailing comma\r\n"
      "-\r\n"
      "   - nested\r\n"
      "camera_matrix: !!opencv-matrix { rows: 1, cols: 1, dt: d, data: [ 5. ] }\r\n"
      "url: http://example.org/a:b\r\n"
      "...\r\n";
  const StorageNode root = ParseFileStorageText(text, kFile);
  ASSERT_EQ(root.kind, Kind::kMap);
  ASSERT_EQ(root.members.size(), 5u);
  EXPECT_EQ(root.Find("image_width")->scalar, "640");
  EXPECT_EQ(root.Find("quoted key")->scalar, "it's");
  EXPECT_TRUE(root.Find("quoted key")->quoted);
  const StorageNode& list = *root.Find("list");
  ASSERT_EQ(list.items.size(), 3u);
  EXPECT_EQ(list.items[0].scalar, "a");
  EXPECT_EQ(list.items[1].Find("name")->scalar, "b");
  EXPECT_EQ(list.items[1].Find("value")->items.size(), 2u);
  EXPECT_EQ(list.items[2].items.at(0).scalar, "nested");
  EXPECT_EQ(root.Find("camera_matrix")->type_id, "opencv-matrix");
  EXPECT_EQ(root.Find("camera_matrix")->Find("data")->items.at(0).scalar, "5.");
  EXPECT_EQ(root.Find("url")->scalar, "http://example.org/a:b");
}

TEST(FileStorageText, ReadsHandEditedXml) {
  const std::string text =
      "<?xml version=\"1.0\"?>\n<!-- a comment -->\n<opencv_storage>\n"
      "<name>&lt;a&amp;b&gt; &#65;&#x42;</name>\n<empty/>\n"
      "<list><_>1</_><_ type_id=\"opencv-matrix\"><rows>1</rows></_></list>\n"
      "<!-- between --><words>\"two words\" three</words>\n</opencv_storage>\n";
  const StorageNode root = ParseFileStorageText(text, "cam.xml");
  ASSERT_EQ(root.kind, Kind::kMap);
  const StorageNode& name = *root.Find("name");
  ASSERT_EQ(name.kind, Kind::kSequence);  // two tokens
  EXPECT_EQ(name.items[0].scalar, "<a&b>");
  EXPECT_EQ(name.items[1].scalar, "AB");
  EXPECT_EQ(root.Find("empty")->kind, Kind::kEmpty);
  EXPECT_EQ(root.Find("list")->items.at(1).type_id, "opencv-matrix");
  EXPECT_EQ(root.Find("words")->items.at(0).scalar, "two words");
  EXPECT_TRUE(root.Find("words")->items.at(0).quoted);
}

// OpenCV's own parsers crash on some of these (a truncated XML header among
// them); every one must be answered by a value or an InputError.
TEST(FileStorageText, EveryTruncationOfAValidFileIsAnswered) {
  for (const char* format : {".yml", ".xml", ".json"}) {
    SCOPED_TRACE(format);
    const std::string text = WrittenByOpenCv(format);
    for (size_t size = 0; size <= text.size(); ++size) {
      try {
        ParseFileStorageText(text.substr(0, size), std::string("cam") + format);
      } catch (const InputError& error) {
        EXPECT_EQ(std::string(error.what()).rfind(std::string("cam") + format + ":", 0), 0u)
            << error.what();
      }
    }
  }
}

TEST(FileStorageText, ErrorsNameTheFileAndLine) {
  const auto error = [](const std::string& text, const std::filesystem::path& file = kFile) {
    return ErrorOf([&] { ParseFileStorageText(text, file); });
  };
  EXPECT_EQ(error("a: 1\nb: [1,\n2"), "cam.yml:2: '[' is not closed");
  EXPECT_EQ(error("a: \"open\n"), "cam.yml:1: quoted string is not closed");
  EXPECT_EQ(error("a: 1\n   b: 2\n"), "cam.yml:2: unexpected indentation");
  EXPECT_EQ(error("a: 1\njust text\n"), "cam.yml:2: expected \"key: value\"");
  EXPECT_EQ(error("a: [1] 2\n"), "cam.yml:1: unexpected text after a value");
  EXPECT_EQ(error("a: &anchor 1\n"), "cam.yml:1: YAML anchors and aliases are not supported");
  EXPECT_EQ(error("a: 1\0b"s, kFile), "cam.yml:1: not a text file (control byte 0)");
  EXPECT_EQ(error("<?xml version=", "c.xml"), "c.xml:1: \"<?\" is not closed");
  EXPECT_EQ(error("<a>\n<b>1</c></a>", "c.xml"), "c.xml:2: </c> closes <b>");
  EXPECT_EQ(error("<a>\n<b>1</b>", "c.xml"), "c.xml:1: <a> is not closed");
  EXPECT_EQ(error("<a><b>1</b>x</a>", "c.xml"), "c.xml:1: <a> holds both text and elements");
  EXPECT_EQ(error("<a>&bogus;</a>", "c.xml"), "c.xml:1: unknown entity &bogus;");
  EXPECT_EQ(error("<a></a><b/>", "c.xml"), "c.xml:1: unexpected content after </a>");
  EXPECT_EQ(error("{\"a\": }", "c.json"), "c.json:1: expected a value");
  EXPECT_EQ(error("{\"a\": \"\\ud800\"}", "c.json"),
            "c.json:1: unpaired surrogate in a \\u escape");
}

TEST(FileStorageText, NestingIsBoundedInEveryFormat) {
  const std::string deep(200, '[');
  EXPECT_EQ(ErrorOf([&] { ParseFileStorageText("a: " + deep, kFile); }),
            "cam.yml:1: nested deeper than 100 levels");
  std::string xml = "<a>";
  for (int i = 0; i < 200; ++i) xml += "<b>";
  EXPECT_EQ(ErrorOf([&] { ParseFileStorageText(xml, "c.xml"); }),
            "c.xml:1: nested deeper than 100 levels");
  EXPECT_EQ(ErrorOf([&] { ParseFileStorageText("{\"a\": " + deep, "c.json"); }),
            "c.json:1: nested deeper than 100 levels");
}

}  // namespace
}  // namespace rayspace::calib
