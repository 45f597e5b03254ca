#include "pkmcal/framework/measurement_import.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <tuple>

#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/line_scanner.h"
#include "pkmcal/framework/reflector_frame.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal {
namespace {

// --- The map file: JSON with the position of every key and value ------------------------
//
// nlohmann-json checks the text (and words its faults); a small scanner over the checked text
// then builds a tree that remembers where each key and value starts, for the messages.

constexpr int kMaxDepth = 16;  // a map is 4 levels deep; deeper nesting is refused

struct Node {
  enum class Kind { kObject, kArray, kString, kNumber, kBool, kNull } kind = Kind::kNull;
  size_t offset = 0;              // where the value starts in the text
  std::string_view literal;       // a scalar's text as written
  std::vector<Node> children;     // members' values or array elements
  std::vector<std::string> keys;  // members' keys (decoded), for objects
  std::vector<size_t> key_offsets;
};

const char* KindName(Node::Kind kind) {
  switch (kind) {
    case Node::Kind::kObject:
      return "an object";
    case Node::Kind::kArray:
      return "an array";
    case Node::Kind::kString:
      return "a string";
    case Node::Kind::kNumber:
      return "a number";
    case Node::Kind::kBool:
      return "a boolean";
    case Node::Kind::kNull:
      return "null";
  }
  return "a value";
}

class JsonScanner {
 public:
  JsonScanner(std::string_view text, const std::string& source) : s_(text), source_(source) {}

  Node Document(size_t start) {
    i_ = start;
    SkipSpace();
    return Value(0);
  }

 private:
  void SkipSpace() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\r' || s_[i_] == '\t'))
      ++i_;
  }
  std::string_view StringLiteral() {  // at '"'; the text is valid JSON
    const size_t begin = i_++;
    while (i_ < s_.size() && s_[i_] != '"') i_ += s_[i_] == '\\' ? 2 : 1;
    ++i_;
    return s_.substr(begin, i_ - begin);
  }
  Node Value(int depth) {
    Node node;
    node.offset = i_;
    if (depth > kMaxDepth) {
      int line = 1, column = 1;
      for (size_t k = 0; k < i_; ++k) {
        column = s_[k] == '\n' ? 1 : column + 1;
        line += s_[k] == '\n';
      }
      throw InputError(FormatLocation(source_, line, column) +
                       fmt::format("nested more than {} levels deep", kMaxDepth));
    }
    const char c = s_[i_];
    if (c == '{') {
      node.kind = Node::Kind::kObject;
      ++i_;
      SkipSpace();
      while (s_[i_] != '}') {
        node.key_offsets.push_back(i_);
        node.keys.push_back(nlohmann::json::parse(StringLiteral()).get<std::string>());
        SkipSpace();
        ++i_;  // ':'
        SkipSpace();
        node.children.push_back(Value(depth + 1));
        SkipSpace();
        if (s_[i_] == ',') ++i_;
        SkipSpace();
      }
      ++i_;
    } else if (c == '[') {
      node.kind = Node::Kind::kArray;
      ++i_;
      SkipSpace();
      while (s_[i_] != ']') {
        node.children.push_back(Value(depth + 1));
        SkipSpace();
        if (s_[i_] == ',') ++i_;
        SkipSpace();
      }
      ++i_;
    } else if (c == '"') {
      node.kind = Node::Kind::kString;
      node.literal = StringLiteral();
    } else {
      const size_t begin = i_;
      while (i_ < s_.size() && s_[i_] != ',' && s_[i_] != '}' && s_[i_] != ']' && s_[i_] != ' ' &&
             s_[i_] != '\n' && s_[i_] != '\r' && s_[i_] != '\t')
        ++i_;
      node.literal = s_.substr(begin, i_ - begin);
      node.kind = c == 't' || c == 'f' ? Node::Kind::kBool
                  : c == 'n'           ? Node::Kind::kNull
                                       : Node::Kind::kNumber;
    }
    return node;
  }

  std::string_view s_;
  const std::string& source_;
  size_t i_ = 0;
};

// A node with its path ("inputs.columns[2]") for the messages.
class MapReader {
 public:
  MapReader(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  [[noreturn]] void Fail(size_t offset, const std::string& what) const {
    const auto [line, column] = Position(offset);
    throw InputError(FormatLocation(source_, line, column) + what);
  }
  std::pair<int, int> Position(size_t offset) const {
    int line = 1, column = 1;
    for (size_t i = 0; i < offset && i < text_.size(); ++i) {
      if (text_[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    return {line, column};
  }
  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string Where(const std::string& path) {
    return path.empty() ? "the map" : fmt::format("'{}'", path);
  }

  void Expect(const Node& node, Node::Kind kind, const std::string& path) const {
    if (node.kind != kind) {
      Fail(node.offset,
           fmt::format("{}: expected {}, found {}", path, KindName(kind), KindName(node.kind)));
    }
  }

  // The object's members, after refusing unknown and duplicated keys.
  void CheckKeys(const Node& object, const std::string& path,
                 const std::vector<std::string>& allowed) const {
    Expect(object, Node::Kind::kObject, path.empty() ? "the map" : path);
    std::set<std::string> seen;
    for (size_t i = 0; i < object.keys.size(); ++i) {
      const std::string& key = object.keys[i];
      bool known = false;
      for (const std::string& a : allowed) known |= a == key;
      if (!known) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(object.key_offsets[i],
             fmt::format("unknown key '{}' in {} (expected one of: {})", key, Where(path), list));
      }
      if (!seen.insert(key).second) {
        Fail(object.key_offsets[i], fmt::format("duplicated key '{}' in {}", key, Where(path)));
      }
    }
  }
  static const Node* Find(const Node& object, const std::string& key) {
    for (size_t i = 0; i < object.keys.size(); ++i)
      if (object.keys[i] == key) return &object.children[i];
    return nullptr;
  }
  const Node& Require(const Node& object, const std::string& path, const std::string& key,
                      const std::string& why = "") const {
    const Node* node = Find(object, key);
    if (!node) {
      Fail(object.offset,
           fmt::format("{}: missing key '{}'{}", path.empty() ? "the map" : path, key, why));
    }
    return *node;
  }

  std::string String(const Node& node, const std::string& path) const {
    Expect(node, Node::Kind::kString, path);
    return nlohmann::json::parse(node.literal).get<std::string>();
  }
  double Number(const Node& node, const std::string& path) const {
    Expect(node, Node::Kind::kNumber, path);
    double value = 0.0;
    const auto [end, ec] =
        std::from_chars(node.literal.data(), node.literal.data() + node.literal.size(), value);
    if (ec != std::errc() || end != node.literal.data() + node.literal.size() ||
        !std::isfinite(value)) {
      Fail(node.offset, fmt::format("{}: {} is out of range", path, node.literal));
    }
    return value;
  }
  int Count(const Node& node, const std::string& path, int max) const {
    const double value = Number(node, path);
    if (!(value >= 0 && value <= max) || value != std::floor(value)) {
      Fail(node.offset, fmt::format("{}: expected a whole number from 0 to {}, found {}", path, max,
                                    node.literal));
    }
    return static_cast<int>(value);
  }
  bool Bool(const Node& node, const std::string& path) const {
    Expect(node, Node::Kind::kBool, path);
    return node.literal == "true";
  }

  std::string_view text_;
  const std::string& source_;
};

struct UnitInfo {
  const char* name;
  double factor;
  char kind;  // 'l' length, 'a' angle, 'r' revolution
};
constexpr UnitInfo kUnits[] = {
    {"m", 1.0, 'l'},       {"mm", 1e-3, 'l'}, {"cm", 1e-2, 'l'},
    {"inch", 0.0254, 'l'}, {"rad", 1.0, 'a'}, {"deg", std::numbers::pi / 180.0, 'a'},
    {"rev", 1.0, 'r'},
};

class MapParser {
 public:
  MapParser(std::string_view text, const std::string& source) : r_(text, source) {
    map_.source = source;
  }

  ImportMap Parse(const Node& root) {
    r_.CheckKeys(root, "", {"description", "format", "id", "inputs", "pose", "points"});
    if (const Node* d = MapReader::Find(root, "description")) r_.String(*d, "description");
    if (const Node* f = MapReader::Find(root, "format")) Format(*f);
    if (const Node* id = MapReader::Find(root, "id")) map_.id = Column(*id, "id", "id", 1.0);
    Inputs(r_.Require(root, "", "inputs", " (the columns of the actuator inputs q1..qN)"));
    const Node* pose = MapReader::Find(root, "pose");
    const Node* points = MapReader::Find(root, "points");
    if (pose && points) {
      r_.Fail(points->offset, "both 'pose' and 'points': a map gives one form of the pose");
    }
    if (!pose && !points) {
      r_.Fail(root.offset,
              "the map: missing key 'pose' (x, y, z and an orientation) or 'points' "
              "(the reflectors m1..n3)");
    }
    if (pose) {
      Pose(*pose);
    } else {
      Points(*points);
    }
    return map_;
  }

 private:
  void Format(const Node& node) {
    const std::string path = "format";
    r_.CheckKeys(node, path, {"delimiter", "comment", "skip_lines", "header", "skip_after_header"});
    if (const Node* d = MapReader::Find(node, "delimiter")) {
      const std::string value = r_.String(*d, "format.delimiter");
      if (value == "whitespace") {
        map_.whitespace_delimited = true;
      } else if (value.size() != 1 || value == "\"" || value == "\n" || value == "\r" ||
                 value == " " || value == "." || value == "-" || value == "+" ||
                 (value[0] >= '0' && value[0] <= '9') || value == "e" || value == "E") {
        r_.Fail(d->offset,
                "format.delimiter: expected one character (\",\", \";\", \"\\t\", ...) that "
                "cannot be part of a number, or \"whitespace\"");
      } else {
        map_.delimiter = value[0];
      }
    }
    if (const Node* c = MapReader::Find(node, "comment")) {
      map_.comment = r_.String(*c, "format.comment");
      if (map_.comment.find_first_of("\r\n") != std::string::npos) {
        r_.Fail(c->offset, "format.comment: must not hold a line break");
      }
    }
    if (const Node* s = MapReader::Find(node, "skip_lines")) {
      map_.skip_lines = r_.Count(*s, "format.skip_lines", 1000000);
    }
    if (const Node* h = MapReader::Find(node, "header")) map_.header = r_.Bool(*h, "format.header");
    if (const Node* s = MapReader::Find(node, "skip_after_header")) {
      map_.skip_after_header = r_.Count(*s, "format.skip_after_header", 1000000);
    }
  }

  // A column spec: "name", 7 (1-based field number), or {"column": ..., "scale": s,
  // "offset": o}.
  ImportColumn Column(const Node& node, const std::string& path, const std::string& role,
                      double factor) {
    ImportColumn column;
    column.role = role;
    column.factor = factor;
    std::tie(column.map_line, column.map_column) = r_.Position(node.offset);
    const Node* ref = &node;
    if (node.kind == Node::Kind::kObject) {
      r_.CheckKeys(node, path, {"column", "scale", "offset"});
      ref = &r_.Require(node, path, "column");
      if (const Node* s = MapReader::Find(node, "scale")) {
        column.scale = r_.Number(*s, path + ".scale");
        if (column.scale == 0.0) r_.Fail(s->offset, path + ".scale: must not be 0");
      }
      if (const Node* o = MapReader::Find(node, "offset")) {
        column.offset = r_.Number(*o, path + ".offset");
      }
    }
    const std::string ref_path = ref == &node ? path : path + ".column";
    if (ref->kind == Node::Kind::kString) {
      column.name = r_.String(*ref, ref_path);
      if (column.name.empty()) r_.Fail(ref->offset, ref_path + ": empty column name");
      if (!map_.header) {
        r_.Fail(ref->offset, fmt::format("{}: column '{}' by name, but format.header is false "
                                         "(give its 1-based field number)",
                                         ref_path, column.name));
      }
    } else if (ref->kind == Node::Kind::kNumber) {
      const double index = r_.Number(*ref, ref_path);
      if (!(index >= 1 && index <= 100000) || index != std::floor(index)) {
        r_.Fail(ref->offset,
                fmt::format("{}: a field number must be a whole number from 1, found {}", ref_path,
                            ref->literal));
      }
      column.index = static_cast<int>(index);
    } else {
      r_.Fail(ref->offset,
              fmt::format("{}: expected a column name (string), a 1-based field number or an "
                          "object {{\"column\", \"scale\", \"offset\"}}, found {}",
                          ref_path, KindName(ref->kind)));
    }
    return column;
  }

  std::vector<ImportColumn> Columns(const Node& object, const std::string& path,
                                    const std::vector<std::string>& roles,
                                    const std::vector<double>& factors) {
    const Node& list = r_.Require(object, path, "columns");
    const std::string list_path = path + ".columns";
    r_.Expect(list, Node::Kind::kArray, list_path);
    if (list.children.size() != roles.size()) {
      std::string names;
      for (const std::string& role : roles) names += (names.empty() ? "" : ", ") + role;
      r_.Fail(list.offset, fmt::format("{}: expected {} columns ({}), found {}", list_path,
                                       roles.size(), names, list.children.size()));
    }
    std::vector<ImportColumn> columns;
    for (size_t i = 0; i < roles.size(); ++i) {
      columns.push_back(
          Column(list.children[i], fmt::format("{}[{}]", list_path, i + 1), roles[i], factors[i]));
    }
    return columns;
  }

  const UnitInfo& Unit(const Node& object, const std::string& path, const std::string& kinds) {
    const Node& node = r_.Require(object, path, "unit");
    const std::string name = r_.String(node, path + ".unit");
    std::string allowed;
    for (const UnitInfo& unit : kUnits) {
      if (kinds.find(unit.kind) == std::string::npos) continue;
      if (name == unit.name) return unit;
      allowed += (allowed.empty() ? "" : ", ") + std::string(unit.name);
    }
    r_.Fail(node.offset,
            fmt::format("{}.unit: unknown unit '{}' (expected one of: {})", path, name, allowed));
  }

  void Inputs(const Node& node) {
    const std::string path = "inputs";
    r_.CheckKeys(node, path, {"unit", "ratio", "columns"});
    const UnitInfo& unit = Unit(node, path, "lar");
    const Node& list = r_.Require(node, path, "columns");
    r_.Expect(list, Node::Kind::kArray, path + ".columns");
    const size_t n = list.children.size();
    if (n == 0) r_.Fail(list.offset, "inputs.columns: no columns (one per actuator, q1..qN)");
    std::vector<double> factors(n, unit.factor);
    const Node* ratio = MapReader::Find(node, "ratio");
    if (unit.kind == 'r') {
      if (!ratio) {
        r_.Fail(node.offset,
                "inputs: missing key 'ratio' (metres or radians per revolution, "
                "one number or one per actuator)");
      }
      if (ratio->kind == Node::Kind::kArray) {
        if (ratio->children.size() != n) {
          r_.Fail(ratio->offset, fmt::format("inputs.ratio: expected {} numbers (one per "
                                             "column), found {}",
                                             n, ratio->children.size()));
        }
        for (size_t i = 0; i < n; ++i) factors[i] = Ratio(ratio->children[i], i + 1);
      } else {
        std::fill(factors.begin(), factors.end(), Ratio(*ratio, 0));
      }
    } else if (ratio) {
      r_.Fail(ratio->offset,
              fmt::format("inputs.ratio: only with unit \"rev\" (the unit is \"{}\")", unit.name));
    }
    std::vector<std::string> roles;
    for (size_t i = 1; i <= n; ++i) roles.push_back(fmt::format("q{}", i));
    map_.inputs = Columns(node, path, roles, factors);
  }
  double Ratio(const Node& node, size_t index) {
    const std::string path = index == 0 ? "inputs.ratio" : fmt::format("inputs.ratio[{}]", index);
    const double value = r_.Number(node, path);
    if (value == 0.0) r_.Fail(node.offset, path + ": must not be 0");
    return value;
  }

  void Pose(const Node& node) {
    map_.form = MeasurementForm::kPose;
    r_.CheckKeys(node, "pose", {"position", "orientation"});
    const Node& position = r_.Require(node, "pose", "position");
    r_.CheckKeys(position, "pose.position", {"unit", "columns"});
    const double length = Unit(position, "pose.position", "l").factor;
    const std::vector<ImportColumn> xyz =
        Columns(position, "pose.position", {"x", "y", "z"}, {length, length, length});
    std::copy(xyz.begin(), xyz.end(), map_.position.begin());

    const Node& orientation = r_.Require(node, "pose", "orientation");
    const std::string path = "pose.orientation";
    r_.Expect(orientation, Node::Kind::kObject, path);
    const Node& type_node = r_.Require(orientation, path, "type", " (\"quaternion\" or \"euler\")");
    const std::string type = r_.String(type_node, path + ".type");
    if (type == "quaternion") {
      map_.orientation = ImportOrientation::kQuaternion;
      r_.CheckKeys(orientation, path, {"type", "order", "columns"});
      const Node& order_node = r_.Require(orientation, path, "order", " (\"wxyz\" or \"xyzw\")");
      const std::string order = r_.String(order_node, path + ".order");
      if (order == "wxyz") {
        map_.rotation = Columns(orientation, path, {"qw", "qx", "qy", "qz"}, {1, 1, 1, 1});
      } else if (order == "xyzw") {
        std::vector<ImportColumn> c =
            Columns(orientation, path, {"qx", "qy", "qz", "qw"}, {1, 1, 1, 1});
        map_.rotation = {c[3], c[0], c[1], c[2]};
      } else {
        r_.Fail(order_node.offset,
                fmt::format("{}.order: '{}' is neither \"wxyz\" (scalar first) nor \"xyzw\" "
                            "(scalar last)",
                            path, order));
      }
    } else if (type == "euler") {
      map_.orientation = ImportOrientation::kEuler;
      r_.CheckKeys(orientation, path, {"type", "sequence", "rotations", "unit", "columns"});
      Sequence(orientation, path);
      const double angle = Unit(orientation, path, "a").factor;
      map_.rotation =
          Columns(orientation, path, {"euler1", "euler2", "euler3"}, {angle, angle, angle});
    } else {
      r_.Fail(type_node.offset,
              fmt::format("{}.type: '{}' is neither \"quaternion\" nor \"euler\"", path, type));
    }
  }

  void Sequence(const Node& orientation, const std::string& path) {
    const Node& node = r_.Require(orientation, path, "sequence", " (e.g. \"ZYX\" or \"xyz\")");
    const std::string sequence = r_.String(node, path + ".sequence");
    bool upper = false, lower = false, valid = sequence.size() == 3;
    for (size_t i = 0; valid && i < 3; ++i) {
      const char c = sequence[i];
      upper |= c >= 'X' && c <= 'Z';
      lower |= c >= 'x' && c <= 'z';
      valid = (c >= 'X' && c <= 'Z') || (c >= 'x' && c <= 'z');
      if (valid) map_.euler_axes[i] = (c | 0x20) - 'x';
      if (valid && i > 0) valid = map_.euler_axes[i] != map_.euler_axes[i - 1];
    }
    if (!valid) {
      r_.Fail(node.offset,
              fmt::format("{}.sequence: '{}' is not three axes x, y, z with no axis twice in a "
                          "row (e.g. \"ZYX\", \"xyz\", \"zxz\")",
                          path, sequence));
    }
    if (const Node* rotations = MapReader::Find(orientation, "rotations")) {
      const std::string kind = r_.String(*rotations, path + ".rotations");
      if (kind != "intrinsic" && kind != "extrinsic") {
        r_.Fail(rotations->offset, fmt::format("{}.rotations: '{}' is neither \"intrinsic\" nor "
                                               "\"extrinsic\"",
                                               path, kind));
      }
      map_.euler_intrinsic = kind == "intrinsic";
    } else if (upper && lower) {
      r_.Fail(node.offset,
              fmt::format("{}.sequence: '{}' mixes upper case (intrinsic) and lower case "
                          "(extrinsic); give \"rotations\"",
                          path, sequence));
    } else {
      map_.euler_intrinsic = upper;
    }
  }

  void Points(const Node& node) {
    map_.form = MeasurementForm::kPoints;
    const std::string path = "points";
    r_.CheckKeys(node, path, {"unit", "m1", "m2", "m3", "n1", "n2", "n3"});
    const double length = Unit(node, path, "l").factor;
    for (const char* point : {"m1", "m2", "m3", "n1", "n2", "n3"}) {
      const std::string p(point);
      const Node& list = r_.Require(node, path, p, " (its x, y, z columns)");
      const std::string list_path = path + "." + p;
      r_.Expect(list, Node::Kind::kArray, list_path);
      if (list.children.size() != 3) {
        r_.Fail(list.offset, fmt::format("{}: expected 3 columns ({}x, {}y, {}z), found {}",
                                         list_path, p, p, p, list.children.size()));
      }
      for (int i = 0; i < 3; ++i) {
        map_.points.push_back(Column(list.children[i], fmt::format("{}[{}]", list_path, i + 1),
                                     p + "xyz"[i], length));
      }
    }
  }

  MapReader r_;
  ImportMap map_;
};

}  // namespace

ImportMap ParseImportMap(std::string_view text, const std::string& source) {
  try {
    // Check the text first (nlohmann-json words the faults); the scanner relies on it.
    [[maybe_unused]] const nlohmann::json checked = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::exception& e) {
    size_t byte = 0;
    std::string what = e.what();
    if (const auto* parse = dynamic_cast<const nlohmann::json::parse_error*>(&e)) {
      byte = parse->byte > 0 ? parse->byte - 1 : 0;
    } else if (const size_t quote = what.find("parsing '"); quote != std::string::npos) {
      // "number overflow parsing '1e999'": no position from the parser; find the number.
      const std::string token = what.substr(quote + 9, what.find('\'', quote + 9) - quote - 9);
      byte = std::min(text.find(token), text.size());
    }
    const auto [line, column] = MapReader(text, source).Position(byte);
    // "[json.exception.parse_error.101] parse error at line 1, column 2: WHAT": keep WHAT (our
    // position replaces theirs).
    if (const size_t tag = what.find("] "); tag != std::string::npos) what = what.substr(tag + 2);
    if (what.rfind("parse error", 0) == 0) {
      if (const size_t colon = what.find(": "); colon != std::string::npos) {
        what = what.substr(colon + 2);
      }
    }
    throw InputError(FormatLocation(source, line, column) + "invalid JSON: " + what);
  }
  size_t start = text.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;  // UTF-8 byte-order mark
  const Node root = JsonScanner(text, source).Document(start);
  return MapParser(text, source).Parse(root);
}

ImportMap ReadImportMap(const std::string& path) {
  return ParseImportMap(ReadTextFile(path), path);
}

namespace {

// --- The foreign measurement file --------------------------------------------------------

struct ForeignField {
  std::string_view text;    // trimmed, quotes removed
  std::int64_t column = 0;  // 1-based character column of its first character
};

ForeignField MakeField(std::string_view line, size_t begin, size_t end) {
  while (begin < end && IsBlank(line[begin])) ++begin;
  while (end > begin && IsBlank(line[end - 1])) --end;
  ForeignField field{line.substr(begin, end - begin), static_cast<std::int64_t>(begin) + 1};
  if (field.text.size() >= 2 && field.text.front() == '"' && field.text.back() == '"') {
    field.text = field.text.substr(1, field.text.size() - 2);
    ++field.column;
  }
  return field;
}

std::vector<ForeignField> SplitForeign(std::string_view line, const ImportMap& map) {
  std::vector<ForeignField> fields;
  if (map.whitespace_delimited) {
    size_t i = 0;
    while (true) {
      while (i < line.size() && IsBlank(line[i])) ++i;
      if (i >= line.size()) break;
      const size_t begin = i;
      while (i < line.size() && !IsBlank(line[i])) ++i;
      fields.push_back(MakeField(line, begin, i));
    }
    return fields;
  }
  size_t start = 0;
  while (true) {
    const size_t end = line.find(map.delimiter, start);
    fields.push_back(MakeField(line, start, end == std::string_view::npos ? line.size() : end));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return fields;
}

class Importer {
 public:
  Importer(const ImportMap& map, const std::string& source) : map_(map), source_(source) {}

  [[noreturn]] void Fail(std::int64_t line, std::int64_t column, const std::string& what) const {
    throw InputError(FormatLocation(source_, line, column) + what);
  }

  MeasurementSet Run(const std::string& text) {
    MeasurementSet set;
    set.source = source_;
    set.form = map_.form;
    int skip_after_header = map_.skip_after_header;
    bool have_header = !map_.header;
    if (!map_.header) Resolve({}, 0);
    LineScanner lines(text);
    for (TextLine next; lines.Next(&next);) {
      if (next.number <= map_.skip_lines) continue;
      const std::string_view line = next.text;
      const std::int64_t line_number = next.number;
      size_t first = 0;
      while (first < line.size() && IsBlank(line[first])) ++first;
      if (first == line.size()) continue;
      if (!map_.comment.empty() && line.substr(first, map_.comment.size()) == map_.comment)
        continue;
      if (!have_header) {
        const std::vector<ForeignField> header = SplitForeign(line, map_);
        Resolve(header, line_number);
        header_fields_ = header.size();
        have_header = true;
        continue;
      }
      if (skip_after_header > 0) {
        --skip_after_header;
        continue;
      }
      set.rows.push_back(Row(line, line_number));
    }
    if (map_.header && header_fields_ == 0) {
      Fail(0, 0, "no header line (the file is empty or only comments and skipped lines)");
    }
    if (set.rows.empty()) Fail(0, 0, "no data rows");
    return set;
  }

 private:
  static std::string MapWhere(const ImportMap& map, const ImportColumn& c) {
    return fmt::format("{}:{}:{}", map.source, c.map_line, c.map_column);
  }

  // Each column the map names -> its 0-based field index.
  void Resolve(const std::vector<ForeignField>& header, std::int64_t line_number) {
    std::vector<const ImportColumn*> all;
    if (map_.id) all.push_back(&*map_.id);
    for (const ImportColumn& c : map_.inputs) all.push_back(&c);
    if (map_.form == MeasurementForm::kPose) {
      for (const ImportColumn& c : map_.position) all.push_back(&c);
      for (const ImportColumn& c : map_.rotation) all.push_back(&c);
    } else {
      for (const ImportColumn& c : map_.points) all.push_back(&c);
    }
    for (const ImportColumn* c : all) {
      int index = -1;
      if (c->index > 0) {
        index = c->index - 1;
        if (map_.header && index >= static_cast<int>(header.size())) {
          Fail(line_number, 1,
               fmt::format("the header has {} fields, but the map ({}) takes field {} for {}",
                           header.size(), MapWhere(map_, *c), c->index, c->role));
        }
      } else {
        for (size_t i = 0; i < header.size(); ++i) {
          if (header[i].text != c->name) continue;
          if (index >= 0) {
            Fail(line_number, header[i].column,
                 fmt::format("column '{}' (for {}, {}) appears twice in the header (also field "
                             "{})",
                             c->name, c->role, MapWhere(map_, *c), index + 1));
          }
          index = static_cast<int>(i);
        }
        if (index < 0) {
          Fail(line_number, 1,
               fmt::format("no column '{}' in the header (the map takes it for {}, {})", c->name,
                           c->role, MapWhere(map_, *c)));
        }
      }
      field_of_[c] = index;
      max_field_ = std::max(max_field_, index + 1);
    }
  }

  std::string ColumnName(const ImportColumn& c) const {
    return c.index > 0 ? fmt::format("field {} ({})", c.index, c.role)
                       : fmt::format("column '{}' ({})", c.name, c.role);
  }

  double Value(const std::vector<ForeignField>& fields, const ImportColumn& c,
               std::int64_t line_number) const {
    const ForeignField& f = fields[field_of_.at(&c)];
    const std::string what = ColumnName(c);
    if (f.text.empty()) Fail(line_number, f.column, what + ": empty value");
    std::string_view digits = f.text;
    // One sign at most, as in our CSV: from_chars takes a '-' but no '+', and "+-0.1" is no
    // number.
    if (digits.front() == '+') digits.remove_prefix(1);
    const bool second_sign = f.text.front() == '+' && !digits.empty() &&
                             (digits.front() == '+' || digits.front() == '-');
    double raw = 0.0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), raw);
    if (ec == std::errc::result_out_of_range) {
      Fail(line_number, f.column,
           fmt::format("{}: value '{}' is out of range", what, Excerpt(f.text)));
    }
    if (second_sign || ec != std::errc() || end != digits.data() + digits.size() ||
        digits.empty()) {
      Fail(line_number, f.column, fmt::format("{}: '{}' is not a number", what, Excerpt(f.text)));
    }
    if (!std::isfinite(raw)) {
      Fail(line_number, f.column, fmt::format("{}: non-finite value '{}'", what, Excerpt(f.text)));
    }
    const double value = c.scale * (raw * c.factor) + c.offset;
    if (!std::isfinite(value)) {
      Fail(line_number, f.column,
           fmt::format("{}: '{}' is not finite after conversion", what, Excerpt(f.text)));
    }
    return value;
  }

  Measurement Row(std::string_view line, std::int64_t line_number) const {
    const std::vector<ForeignField> fields = SplitForeign(line, map_);
    if (map_.header && fields.size() != header_fields_) {
      const std::int64_t column = fields.size() > header_fields_
                                      ? fields[header_fields_].column
                                      : static_cast<std::int64_t>(line.size()) + 1;
      Fail(line_number, column,
           fmt::format("expected {} fields as in the header, found {}", header_fields_,
                       fields.size()));
    }
    if (static_cast<int>(fields.size()) < max_field_) {
      Fail(line_number, static_cast<std::int64_t>(line.size()) + 1,
           fmt::format("the map takes field {}, but the row has {} fields", max_field_,
                       fields.size()));
    }
    Measurement m;
    // A file holds at most kMaxInputBytes < 2^31 bytes, so its line numbers fit an int.
    static_assert(kMaxInputBytes < static_cast<std::uint64_t>(INT32_MAX));
    m.line = static_cast<int>(line_number);
    if (map_.id) {
      const ForeignField& f = fields[field_of_.at(&*map_.id)];
      if (f.text.empty()) Fail(line_number, f.column, ColumnName(*map_.id) + ": empty value");
      if (f.text.find(',') != std::string_view::npos || f.text.front() == '#') {
        Fail(line_number, f.column,
             fmt::format("{}: '{}' cannot be an id (no commas, and no '#' first)",
                         ColumnName(*map_.id), f.text));
      }
      m.id = std::string(f.text);
    } else {
      m.id = std::to_string(line_number);
    }
    m.inputs.resize(static_cast<int>(map_.inputs.size()));
    for (size_t i = 0; i < map_.inputs.size(); ++i) {
      m.inputs[static_cast<int>(i)] = Value(fields, map_.inputs[i], line_number);
    }
    if (map_.form == MeasurementForm::kPose) {
      for (int i = 0; i < 3; ++i) m.pose.position[i] = Value(fields, map_.position[i], line_number);
      if (map_.orientation == ImportOrientation::kQuaternion) {
        Eigen::Vector4d q;
        for (int i = 0; i < 4; ++i) q[i] = Value(fields, map_.rotation[i], line_number);
        const double norm = q.norm();
        if (!(std::abs(norm - 1.0) <= 1e-3)) {
          Fail(line_number, fields[field_of_.at(&map_.rotation[0])].column,
               fmt::format("bad quaternion: norm {:.6g} is off 1 by more than 1e-3", norm));
        }
        m.pose.rotation = RotationFromQuaternion(q);
      } else {
        Eigen::Vector3d angles;
        for (int i = 0; i < 3; ++i) angles[i] = Value(fields, map_.rotation[i], line_number);
        m.pose.rotation = RotationFromEulerSequence(angles, map_.euler_axes, map_.euler_intrinsic);
      }
    } else {
      Eigen::Vector3d p[6];
      for (int k = 0; k < 6; ++k)
        for (int i = 0; i < 3; ++i) p[k][i] = Value(fields, map_.points[3 * k + i], line_number);
      ReflectorPoints points{{p[0], p[1], p[2]}, {p[3], p[4], p[5]}};
      std::string why;
      const std::optional<pkmcal::Pose> tool = FrameFromReflectors(points.platform, &why);
      if (!tool) {
        Fail(line_number, fields[field_of_.at(&map_.points[0])].column,
             "degenerate platform (M1..M3) reflector triangle: " + why);
      }
      const std::optional<pkmcal::Pose> base = FrameFromReflectors(points.base, &why);
      if (!base) {
        Fail(line_number, fields[field_of_.at(&map_.points[9])].column,
             "degenerate base (N1..N3) reflector triangle: " + why);
      }
      m.pose = RelativePose(*base, *tool);
      m.points = points;
    }
    return m;
  }

  const ImportMap& map_;
  std::string source_;
  std::map<const ImportColumn*, int> field_of_;
  int max_field_ = 0;
  size_t header_fields_ = 0;
};

Eigen::Matrix3d AxisRotation(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

}  // namespace

MeasurementSet ImportMeasurements(const ImportMap& map, const std::string& text,
                                  const std::string& source) {
  return Importer(map, source).Run(text);
}

Eigen::Matrix3d RotationFromEulerSequence(const Eigen::Vector3d& angles,
                                          const std::array<int, 3>& axes, bool intrinsic) {
  const Eigen::Matrix3d r1 = AxisRotation(axes[0], angles[0]);
  const Eigen::Matrix3d r2 = AxisRotation(axes[1], angles[1]);
  const Eigen::Matrix3d r3 = AxisRotation(axes[2], angles[2]);
  return intrinsic ? Eigen::Matrix3d(r1 * r2 * r3) : Eigen::Matrix3d(r3 * r2 * r1);
}

}  // namespace pkmcal
