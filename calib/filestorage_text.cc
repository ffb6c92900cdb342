#include "calib/filestorage_text.h"

#include <cstdint>

#include "base/error.h"
#include "base/limits.h"

namespace rayspace::calib {
namespace {

namespace fs = std::filesystem;

// A position in the text with its line, for the two hand-written parsers.
// Peek() past the end is '\0', which the text cannot hold (checked first).
class Cursor {
 public:
  Cursor(std::string_view text, const fs::path& file) : text_(text), file_(file) {}

  bool AtEnd() const { return pos_ >= text_.size(); }
  char Peek(size_t ahead = 0) const {
    return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0';
  }
  bool StartsWith(std::string_view prefix) const {
    return text_.substr(std::min(pos_, text_.size())).starts_with(prefix);
  }
  char Next() {
    const char c = text_[pos_++];
    if (c == '\n') {
      ++line_;
      line_start_ = pos_;
    }
    return c;
  }
  void Skip(size_t count) {
    for (size_t i = 0; i < count && !AtEnd(); ++i) Next();
  }
  size_t Column() const { return pos_ - line_start_; }
  int line() const { return line_; }

  [[noreturn]] void Fail(const std::string& what, int line = 0) const {
    throw InputError(file_.string() + ":" + std::to_string(line > 0 ? line : line_) + ": " + what);
  }
  // Every nested map or sequence passes its depth (the top level is 1).
  void Enter(int depth) const {
    if (depth > limits::kMaxNestingDepth) {
      Fail("nested deeper than " + std::to_string(limits::kMaxNestingDepth) + " levels");
    }
  }

 private:
  std::string_view text_;
  const fs::path& file_;
  size_t pos_ = 0, line_start_ = 0;
  int line_ = 1;
};

bool IsBlank(char c) { return c == ' ' || c == '\t'; }
bool IsLineEnd(char c) { return c == '\n' || c == '\r' || c == '\0'; }

StorageNode Scalar(std::string text, bool quoted) {
  StorageNode node;
  node.kind = StorageNode::Kind::kScalar;
  node.scalar = std::move(text);
  node.quoted = quoted;
  return node;
}

// A Unicode code point (at most 0x10FFFF) in UTF-8.
std::string Utf8(uint32_t code) {
  std::string utf8;
  if (code < 0x80) {
    utf8 += static_cast<char>(code);
  } else if (code < 0x800) {
    utf8 += static_cast<char>(0xC0 | (code >> 6));
    utf8 += static_cast<char>(0x80 | (code & 0x3F));
  } else if (code < 0x10000) {
    utf8 += static_cast<char>(0xE0 | (code >> 12));
    utf8 += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    utf8 += static_cast<char>(0x80 | (code & 0x3F));
  } else {
    utf8 += static_cast<char>(0xF0 | (code >> 18));
    utf8 += static_cast<char>(0x80 | ((code >> 12) & 0x3F));
    utf8 += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    utf8 += static_cast<char>(0x80 | (code & 0x3F));
  }
  return utf8;
}

// The value of a hexadecimal digit, or -1.
int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string TrimRight(std::string text) {
  while (!text.empty() && IsBlank(text.back())) text.pop_back();
  return text;
}

// The YAML that cv::FileStorage writes (see the header).
class YamlParser {
 public:
  YamlParser(std::string_view text, const fs::path& file) : c_(text, file) {}

  StorageNode ParseDocument() {
    SkipBlankLines();
    while (!c_.AtEnd() && c_.Column() == 0 && c_.Peek() == '%') {
      SkipRestOfLine();
      SkipBlankLines();
    }
    if (AtMarker("---")) {
      c_.Skip(3);
      EndLine();
    }
    StorageNode root;
    if (!c_.AtEnd() && !AtMarker("...")) root = ParseBlock(1);
    if (AtMarker("...")) {
      c_.Skip(3);
      EndLine();
    }
    if (!c_.AtEnd()) c_.Fail(c_.Column() > 0 ? "unexpected indentation" : "unexpected text");
    return root;
  }

 private:
  // A node whose first line starts at the cursor (at its first character, in
  // column Column()); its further lines are at that column. Leaves the cursor
  // at the next line with content (or the end).
  StorageNode ParseBlock(int depth) {
    c_.Enter(depth);
    const size_t indent = c_.Column();
    if (AtDash()) return ParseBlockSequence(indent, depth);
    if (LineHasKey()) return ParseBlockMap(indent, depth);
    std::string tag;
    if (c_.Peek() == '!') tag = ParseTag();
    StorageNode node;
    if (!tag.empty() && AtLineEndOrComment()) {
      node = ParseValueBelow(indent, depth);  // "- !!opencv-matrix", its map below
    } else {
      node = ParseInlineValue(depth);
      EndLine();
    }
    if (!tag.empty()) node.type_id = tag;
    return node;
  }

  StorageNode ParseBlockSequence(size_t indent, int depth) {
    StorageNode node;
    node.kind = StorageNode::Kind::kSequence;
    while (!c_.AtEnd() && c_.Column() == indent && AtDash() && !AtDocumentMarker()) {
      c_.Next();
      SkipBlanks();
      node.items.push_back(AtLineEndOrComment() ? ParseValueBelow(indent, depth + 1)
                                                : ParseBlock(depth + 1));
    }
    return node;
  }

  StorageNode ParseBlockMap(size_t indent, int depth) {
    StorageNode node;
    node.kind = StorageNode::Kind::kMap;
    while (!c_.AtEnd() && c_.Column() == indent && !AtDocumentMarker()) {
      if (AtDash()) c_.Fail("a sequence item where a \"key: value\" was expected");
      std::string key = ParseKey();
      SkipBlanks();
      const std::string tag = c_.Peek() == '!' ? ParseTag() : "";
      StorageNode value;
      if (AtLineEndOrComment()) {
        value = ParseValueBelow(indent, depth + 1, /*dash_at_indent=*/true);
      } else {
        value = ParseInlineValue(depth + 1);
        EndLine();
      }
      if (!tag.empty()) value.type_id = tag;
      node.members.push_back({std::move(key), std::move(value)});
    }
    return node;
  }

  // The value of a key or item whose line ends after it: the block on the next
  // lines if they are indented deeper (or, for a key, a "- " sequence at its
  // own indentation), else empty.
  StorageNode ParseValueBelow(size_t indent, int depth, bool dash_at_indent = false) {
    EndLine();
    if (c_.AtEnd()) return {};
    if (c_.Column() > indent || (dash_at_indent && c_.Column() == indent && AtDash())) {
      return ParseBlock(depth);
    }
    return {};
  }

  // A scalar or a flow collection on the current line (a flow one may go on).
  StorageNode ParseInlineValue(int depth) {
    std::string tag;
    if (c_.Peek() == '!') tag = ParseTag();
    StorageNode node;
    const char c = c_.Peek();
    if (c == '[' || c == '{') {
      node = ParseFlow(depth);
    } else if (c == '"' || c == '\'') {
      node = Scalar(ParseQuoted(), true);
    } else if (c == '&' || c == '*') {
      c_.Fail("YAML anchors and aliases are not supported");
    } else if (c == '|' || c == '>') {
      c_.Fail("YAML block scalars are not supported");
    } else if (!AtLineEndOrComment()) {
      std::string text;
      while (!IsLineEnd(c_.Peek()) && !(c_.Peek() == '#' && !text.empty() && IsBlank(text.back())))
        text += c_.Next();
      node = Scalar(TrimRight(std::move(text)), false);
    }
    if (!tag.empty()) node.type_id = tag;
    return node;
  }

  StorageNode ParseFlow(int depth) {
    c_.Enter(depth);
    const int start = c_.line();
    const char open = c_.Next(), close = open == '[' ? ']' : '}';
    StorageNode node;
    node.kind = open == '[' ? StorageNode::Kind::kSequence : StorageNode::Kind::kMap;
    SkipFlowSpace();
    while (c_.Peek() != close) {
      if (c_.AtEnd()) c_.Fail(std::string("'") + open + "' is not closed", start);
      if (open == '[') {
        node.items.push_back(ParseFlowValue(depth + 1));
      } else {
        std::string key = ParseFlowKey();
        SkipFlowSpace();
        StorageNode value = ParseFlowValue(depth + 1);
        if (key == "type_id" && value.kind == StorageNode::Kind::kScalar) {
          node.type_id = value.scalar;  // OpenCV's JSON: {"type_id": "opencv-matrix", ...}
        } else {
          node.members.push_back({std::move(key), std::move(value)});
        }
      }
      SkipFlowSpace();
      if (c_.Peek() == ',') {
        c_.Next();
        SkipFlowSpace();
      } else if (c_.Peek() != close) {
        if (c_.AtEnd()) c_.Fail(std::string("'") + open + "' is not closed", start);
        c_.Fail(std::string("expected ',' or '") + close + "'");
      }
    }
    c_.Next();
    return node;
  }

  StorageNode ParseFlowValue(int depth) {
    std::string tag;
    if (c_.Peek() == '!') {
      tag = ParseTag();
      SkipFlowSpace();
    }
    StorageNode node;
    const char c = c_.Peek();
    if (c == '[' || c == '{') {
      node = ParseFlow(depth);
    } else if (c == '"' || c == '\'') {
      node = Scalar(ParseQuoted(), true);
    } else {
      std::string text;
      while (!IsLineEnd(c_.Peek()) && c_.Peek() != ',' && c_.Peek() != ']' && c_.Peek() != '}')
        text += c_.Next();
      text = TrimRight(std::move(text));
      if (text.empty()) c_.Fail("expected a value");
      node = Scalar(std::move(text), false);
    }
    if (!tag.empty()) node.type_id = tag;
    return node;
  }

  // "key:" or "key: " in a flow map (OpenCV writes "{ x:1, y:2 }").
  std::string ParseFlowKey() {
    std::string key;
    if (c_.Peek() == '"' || c_.Peek() == '\'') {
      key = ParseQuoted();
      SkipBlanks();
    } else {
      while (!IsLineEnd(c_.Peek()) && c_.Peek() != ':' && c_.Peek() != ',' && c_.Peek() != '}')
        key += c_.Next();
      key = TrimRight(std::move(key));
    }
    if (key.empty() || c_.Peek() != ':') c_.Fail("expected \"key: value\" in a flow map");
    c_.Next();
    return key;
  }

  // A block map's key and its ':'.
  std::string ParseKey() {
    std::string key;
    if (c_.Peek() == '"' || c_.Peek() == '\'') {
      key = ParseQuoted();
      SkipBlanks();
    } else {
      while (!IsLineEnd(c_.Peek()) &&
             !(c_.Peek() == ':' && (IsBlank(c_.Peek(1)) || IsLineEnd(c_.Peek(1)))))
        key += c_.Next();
      key = TrimRight(std::move(key));
    }
    if (key.empty() || c_.Peek() != ':') c_.Fail("expected \"key: value\"");
    c_.Next();
    return key;
  }

  // "!!opencv-matrix" or "!tag": the name without the '!'s.
  std::string ParseTag() {
    while (c_.Peek() == '!') c_.Next();
    std::string tag;
    while (!IsLineEnd(c_.Peek()) && !IsBlank(c_.Peek())) tag += c_.Next();
    if (tag.empty()) c_.Fail("expected a tag name after '!'");
    SkipBlanks();
    return tag;
  }

  std::string ParseQuoted() {
    const int start = c_.line();
    const char quote = c_.Next();
    std::string text;
    while (true) {
      if (c_.AtEnd()) c_.Fail("quoted string is not closed", start);
      const char c = c_.Next();
      if (c == quote) {
        if (quote == '\'' && c_.Peek() == '\'') {
          text += c_.Next();  // '' inside '...'
          continue;
        }
        return text;
      }
      if (c != '\\' || quote == '\'') {
        text += c;
        continue;
      }
      if (c_.AtEnd()) c_.Fail("quoted string is not closed", start);
      const char escaped = c_.Next();
      if (escaped == 'u') {
        text += ParseUnicodeEscape();
        continue;
      }
      // Pairs of an escape's letter and its character.
      static constexpr std::string_view kEscapes = "n\nt\tr\rb\bf\f\"\"''\\\\//";
      size_t i = 0;
      while (i < kEscapes.size() && kEscapes[i] != escaped) i += 2;
      if (i == kEscapes.size()) c_.Fail(std::string("unsupported escape \\") + escaped);
      text += kEscapes[i + 1];
    }
  }

  // The four hex digits after "\u" (and a second "\uXXXX" after a high
  // surrogate), as UTF-8.
  std::string ParseUnicodeEscape() {
    const auto four = [&] {
      uint32_t code = 0;
      for (int i = 0; i < 4; ++i) {
        const int digit = HexDigit(c_.Peek());
        if (digit < 0) c_.Fail("expected four hex digits after \\u");
        c_.Next();
        code = code * 16 + static_cast<uint32_t>(digit);
      }
      return code;
    };
    uint32_t code = four();
    if (code >= 0xDC00 && code <= 0xDFFF) c_.Fail("unpaired surrogate in a \\u escape");
    if (code >= 0xD800 && code <= 0xDBFF) {
      if (!c_.StartsWith("\\u")) c_.Fail("unpaired surrogate in a \\u escape");
      c_.Skip(2);
      const uint32_t low = four();
      if (low < 0xDC00 || low > 0xDFFF) c_.Fail("unpaired surrogate in a \\u escape");
      code = 0x10000 + ((code - 0xD800) << 10) + (low - 0xDC00);
    }
    if (code == 0) c_.Fail("\\u0000 in a string");
    return Utf8(code);
  }

  bool AtDash() const { return c_.Peek() == '-' && (IsBlank(c_.Peek(1)) || IsLineEnd(c_.Peek(1))); }
  bool AtMarker(std::string_view marker) const {
    const char after = c_.Peek(marker.size());
    return c_.Column() == 0 && c_.StartsWith(marker) && (IsBlank(after) || IsLineEnd(after));
  }
  bool AtDocumentMarker() const { return AtMarker("---") || AtMarker("..."); }
  bool AtLineEndOrComment() const { return IsLineEnd(c_.Peek()) || c_.Peek() == '#'; }

  // Whether the line from the cursor is "key: ..." (a ':' followed by a blank or
  // the line's end, outside quotes, before any comment), not a lone scalar.
  bool LineHasKey() const {
    char quote = 0;
    for (size_t i = 0; !IsLineEnd(c_.Peek(i)); ++i) {
      const char c = c_.Peek(i);
      if (quote) {
        if (c == quote) quote = 0;
      } else if (i == 0 && (c == '"' || c == '\'')) {
        quote = c;
      } else if (i == 0 && (c == '[' || c == '{' || c == '!')) {
        return false;
      } else if (c == '#' && i > 0 && IsBlank(c_.Peek(i - 1))) {
        return false;
      } else if (c == ':' && (IsBlank(c_.Peek(i + 1)) || IsLineEnd(c_.Peek(i + 1)))) {
        return true;
      }
    }
    return false;
  }

  void SkipBlanks() {
    while (IsBlank(c_.Peek())) c_.Next();
  }
  void SkipRestOfLine() {
    while (!c_.AtEnd() && c_.Peek() != '\n') c_.Next();
  }
  // Blank lines and comment lines, up to the first character of the next line
  // with content.
  void SkipBlankLines() {
    while (!c_.AtEnd()) {
      SkipBlanks();
      if (c_.Peek() == '#') SkipRestOfLine();
      if (c_.Peek() == '\r') c_.Next();
      if (c_.Peek() != '\n') return;
      c_.Next();
    }
  }
  // The rest of the line after a value: blanks and a comment, nothing else.
  void EndLine() {
    SkipBlanks();
    if (c_.Peek() == '#') SkipRestOfLine();
    if (c_.Peek() == '\r') c_.Next();
    if (!c_.AtEnd() && c_.Peek() != '\n') c_.Fail("unexpected text after a value");
    SkipBlankLines();
  }
  // Inside a flow collection: blanks, line breaks and comments.
  void SkipFlowSpace() {
    while (!c_.AtEnd()) {
      const char c = c_.Peek();
      if (IsBlank(c) || c == '\n' || c == '\r') {
        c_.Next();
      } else if (c == '#') {
        SkipRestOfLine();
      } else {
        return;
      }
    }
  }

  Cursor c_;
};

// "lt", "gt", "amp", "quot", "apos", "#NN" and "#xHH" (without '&' and ';') as
// UTF-8 text; false for any other entity.
bool EntityText(std::string_view entity, std::string* text) {
  static const std::pair<std::string_view, std::string_view> kNamed[] = {
      {"lt", "<"}, {"gt", ">"}, {"amp", "&"}, {"quot", "\""}, {"apos", "'"}};
  for (const auto& [name, value] : kNamed) {
    if (entity == name) {
      *text = value;
      return true;
    }
  }
  const bool hex = entity.size() > 2 && entity[0] == '#' && (entity[1] == 'x' || entity[1] == 'X');
  if (entity.size() < 2 || entity[0] != '#') return false;
  uint32_t code = 0;
  for (size_t i = hex ? 2 : 1; i < entity.size(); ++i) {
    const char c = entity[i];
    const int digit = hex ? HexDigit(c) : (c >= '0' && c <= '9' ? c - '0' : -1);
    if (digit < 0 || code > 0x10FFFF) return false;
    code = code * (hex ? 16 : 10) + static_cast<uint32_t>(digit);
  }
  if (code == 0 || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
  *text = Utf8(code);
  return true;
}

// Text whose entities were checked by XmlParser::ParseEntity, decoded.
std::string DecodeEntities(std::string_view raw) {
  std::string text;
  for (size_t i = 0; i < raw.size(); ++i) {
    const size_t end = raw[i] == '&' ? raw.find(';', i) : std::string_view::npos;
    std::string decoded;
    if (end != std::string_view::npos && EntityText(raw.substr(i + 1, end - i - 1), &decoded)) {
      text += decoded;
      i = end;
    } else {
      text += raw[i];
    }
  }
  return text;
}

// The XML that cv::FileStorage writes (see the header).
class XmlParser {
 public:
  XmlParser(std::string_view text, const fs::path& file) : c_(text, file) {}

  StorageNode ParseDocument() {
    SkipMisc();
    if (c_.Peek() != '<') c_.Fail("expected an XML element");
    std::string name;
    StorageNode root = ParseElement(1, &name);
    SkipMisc();
    if (!c_.AtEnd()) c_.Fail("unexpected content after </" + name + ">");
    return root;
  }

 private:
  // White space, declarations ("<?...?>") and comments between elements.
  void SkipMisc() {
    while (true) {
      SkipSpace();
      if (c_.StartsWith("<?")) {
        SkipPast("?>", "\"<?\" is not closed");
      } else if (c_.StartsWith("<!--")) {
        SkipPast("-->", "comment is not closed");
      } else if (c_.StartsWith("<!")) {
        c_.Fail("DOCTYPE and CDATA sections are not supported");
      } else {
        return;
      }
    }
  }

  StorageNode ParseElement(int depth, std::string* name) {
    c_.Enter(depth);
    const int start = c_.line();
    c_.Next();  // '<'
    *name = ParseName("an element name");
    StorageNode node;
    // Attributes, up to '>' or "/>".
    while (true) {
      SkipSpace();
      if (c_.StartsWith("/>")) {
        c_.Skip(2);
        return node;
      }
      if (c_.Peek() == '>') {
        c_.Next();
        break;
      }
      if (c_.AtEnd()) c_.Fail("<" + *name + " is not closed", start);
      const std::string attribute = ParseName("an attribute name");
      SkipSpace();
      if (c_.Peek() != '=') c_.Fail("expected '=' after attribute " + attribute);
      c_.Next();
      SkipSpace();
      const char quote = c_.Peek();
      if (quote != '"' && quote != '\'') c_.Fail("expected a quoted value for " + attribute);
      c_.Next();
      std::string value;
      while (c_.Peek() != quote) {
        if (c_.AtEnd() || c_.Peek() == '<') c_.Fail("value of " + attribute + " is not closed");
        value += c_.Peek() == '&' ? ParseEntity() : std::string(1, c_.Next());
      }
      c_.Next();
      if (attribute == "type_id") node.type_id = value;
    }
    // Content, up to the matching end tag.
    std::string text;
    std::vector<StorageNode::Member> children;
    while (true) {
      if (c_.AtEnd()) c_.Fail("<" + *name + "> is not closed", start);
      if (c_.StartsWith("</")) {
        c_.Skip(2);
        const std::string end = ParseName("an element name");
        SkipSpace();
        if (c_.Peek() != '>') c_.Fail("expected '>' after </" + end);
        c_.Next();
        if (end != *name) c_.Fail("</" + end + "> closes <" + *name + ">");
        break;
      }
      if (c_.StartsWith("<!--")) {
        SkipPast("-->", "comment is not closed");
      } else if (c_.StartsWith("<!") || c_.StartsWith("<?")) {
        c_.Fail("CDATA sections and declarations inside elements are not supported");
      } else if (c_.Peek() == '<') {
        std::string child_name;
        StorageNode child = ParseElement(depth + 1, &child_name);
        children.push_back({std::move(child_name), std::move(child)});
      } else {
        // Entities stay as written until the text is split into tokens (an
        // escaped &quot; inside a "quoted string" does not end it).
        if (c_.Peek() == '&') {
          ParseEntity(&text);
        } else {
          text += c_.Next();
        }
      }
    }
    if (children.empty()) return WithText(std::move(node), text);
    if (text.find_first_not_of(" \t\r\n") != std::string::npos)
      c_.Fail("<" + *name + "> holds both text and elements", start);
    size_t unnamed = 0;
    for (const auto& child : children) unnamed += child.key == "_" ? 1 : 0;
    if (unnamed == children.size()) {
      node.kind = StorageNode::Kind::kSequence;
      for (auto& child : children) node.items.push_back(std::move(child.value));
    } else if (unnamed == 0) {
      node.kind = StorageNode::Kind::kMap;
      node.members = std::move(children);
    } else {
      c_.Fail("<" + *name + "> mixes named and unnamed (<_>) elements", start);
    }
    return node;
  }

  // An element's text: empty, one scalar, or a sequence of the tokens between
  // white space ("quoted strings" are one token each).
  StorageNode WithText(StorageNode node, const std::string& text) {
    std::vector<StorageNode> tokens;
    for (size_t i = 0; i < text.size();) {
      if (std::string_view(" \t\r\n").find(text[i]) != std::string_view::npos) {
        ++i;
      } else if (text[i] == '"') {
        const size_t close = text.find('"', i + 1);
        if (close == std::string::npos) c_.Fail("quoted string is not closed");
        tokens.push_back(Scalar(DecodeEntities(text.substr(i + 1, close - i - 1)), true));
        i = close + 1;
      } else {
        const size_t end = std::min(text.find_first_of(" \t\r\n", i), text.size());
        tokens.push_back(Scalar(DecodeEntities(text.substr(i, end - i)), false));
        i = end;
      }
    }
    std::string type_id = std::move(node.type_id);
    if (tokens.size() == 1) {
      node = std::move(tokens[0]);
    } else if (tokens.size() > 1) {
      node.kind = StorageNode::Kind::kSequence;
      node.items = std::move(tokens);
    }
    node.type_id = std::move(type_id);
    return node;
  }

  std::string ParseName(const char* what) {
    std::string name;
    while (true) {
      const char c = c_.Peek();
      const bool allowed = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                           (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.' || c == ':';
      if (!allowed) break;
      name += c_.Next();
    }
    if (name.empty()) c_.Fail(std::string("expected ") + what);
    return name;
  }

  // The entity at the cursor ("&lt;" ...): its text, and its source in `raw`.
  std::string ParseEntity(std::string* raw = nullptr) {
    std::string entity;
    c_.Next();  // '&'
    while (c_.Peek() != ';') {
      if (IsLineEnd(c_.Peek()) || entity.size() > 10)
        c_.Fail("entity '&" + entity + "' is not closed");
      entity += c_.Next();
    }
    c_.Next();
    std::string text;
    if (!EntityText(entity, &text)) c_.Fail("unknown entity &" + entity + ";");
    if (raw) *raw += "&" + entity + ";";
    return text;
  }

  void SkipSpace() {
    while (c_.Peek() == ' ' || c_.Peek() == '\t' || c_.Peek() == '\r' || c_.Peek() == '\n')
      c_.Next();
  }
  void SkipPast(std::string_view end, const char* unclosed) {
    const int start = c_.line();
    while (!c_.StartsWith(end)) {
      if (c_.AtEnd()) c_.Fail(unclosed, start);
      c_.Next();
    }
    c_.Skip(end.size());
  }

  Cursor c_;
};

// YAML, XML and JSON text holds no control characters but tab, line feed and
// carriage return.
void CheckText(std::string_view text, const fs::path& file) {
  int line = 1;
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte == '\n') {
      ++line;
    } else if (byte < 0x20 && byte != '\t' && byte != '\r') {
      throw InputError(file.string() + ":" + std::to_string(line) +
                       ": not a text file (control byte " + std::to_string(byte) + ")");
    }
  }
}

}  // namespace

const StorageNode* StorageNode::Find(std::string_view name) const {
  for (const Member& member : members) {
    if (member.key == name) return &member.value;
  }
  return nullptr;
}

StorageNode ParseFileStorageText(std::string_view text, const fs::path& file) {
  CheckText(text, file);
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos && text[first] == '<') {
    return XmlParser(text, file).ParseDocument();
  }
  // JSON is YAML's flow style (and what OpenCV writes is not always JSON: it
  // escapes ' as \').
  return YamlParser(text, file).ParseDocument();
}

}  // namespace rayspace::calib
