// A reader for the text files OpenCV's cv::FileStorage writes — YAML, XML and
// JSON — into a small tree of maps, sequences and scalars.
//
// rayspace does not hand these files to cv::FileStorage: OpenCV 4.6's YAML and
// XML parsers dereference null on truncated or malformed input (an XML header
// cut short is enough; fuzz/regressions/opencv_yaml/ holds such inputs), which
// no caller can catch. This reader takes what FileStorage writes and the edits
// people make by hand, and answers anything else with an InputError naming the
// file and line. Nesting deeper than limits::kMaxNestingDepth is an error, so
// the recursion is bounded.
//
// What it reads:
//  - YAML (the default): an optional "%YAML:1.0" directive and "---"; block
//    maps ("key: value"), block sequences ("- item"), flow sequences and maps
//    ("[ 1., 2. ]", "{ x:1, y:2 }") across lines, plain, 'single' and "double"
//    quoted scalars, tags ("!!opencv-matrix" sets type_id), "#" comments.
//  - XML (first character '<'): "<?xml ...?>", comments, one root element
//    (opencv_storage) whose children are the top-level map; an element with
//    child elements is a map, or a sequence if all of them are named "_"; an
//    element with text is a scalar (one token) or a sequence (several, split at
//    white space; "quoted strings" are one token); the type_id attribute sets
//    type_id; the five predefined entities and numeric character references.
//  - JSON: YAML's flow style, read by the same parser (what OpenCV writes as
//    JSON is not always JSON: it escapes ' as \'); a "type_id" member sets
//    type_id.
// Not read: base64 ("!!binary", "$base64$") blocks, YAML anchors, aliases and
// multi-line plain scalars, XML CDATA and DOCTYPE.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace rayspace::calib {

struct StorageNode {
  struct Member;  // a map's key and value
  enum class Kind { kEmpty, kScalar, kSequence, kMap };
  Kind kind = Kind::kEmpty;
  std::string scalar;              // kScalar: the text, quotes removed and escapes resolved
  bool quoted = false;             // kScalar: written as a quoted string
  std::string type_id;             // e.g. "opencv-matrix"; empty if none
  std::vector<StorageNode> items;  // kSequence
  std::vector<Member> members;     // kMap, in file order

  // kMap: the first member named `name`; nullptr if there is none (or not a map).
  const StorageNode* Find(std::string_view name) const;
};

struct StorageNode::Member {
  std::string key;
  StorageNode value;
};

// Parses `text`, the content of `file` (named in every error): XML if its first
// character (after a byte-order mark and white space) is '<', YAML (and JSON)
// otherwise. Throws InputError "FILE:LINE: what" on a syntax error.
StorageNode ParseFileStorageText(std::string_view text, const std::filesystem::path& file);

}  // namespace rayspace::calib
