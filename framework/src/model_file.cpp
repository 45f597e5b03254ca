#include "pkmcal/framework/model_file.h"

#include <fmt/format.h>

#include <cstddef>
#include <iterator>
#include <map>
#include <vector>

#include "model_document.h"
#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/error.h"

namespace pkmcal {

struct ModelWriter::Impl {
  nlohmann::json object = nlohmann::json::object();
};

ModelWriter::ModelWriter() : impl_(std::make_unique<Impl>()) {}
ModelWriter::~ModelWriter() = default;
ModelWriter::ModelWriter(ModelWriter&&) noexcept = default;
ModelWriter& ModelWriter::operator=(ModelWriter&&) noexcept = default;

void ModelWriter::Set(std::string_view key, double value) {
  impl_->object[std::string(key)] = value;
}
void ModelWriter::Set(std::string_view key, const Eigen::Vector3d& value) {
  impl_->object[std::string(key)] = {value.x(), value.y(), value.z()};
}
void ModelWriter::Set(std::string_view key, const Eigen::Vector4d& value) {
  impl_->object[std::string(key)] = {value[0], value[1], value[2], value[3]};
}
void ModelWriter::Set(std::string_view key, std::string_view value) {
  impl_->object[std::string(key)] = std::string(value);
}
void ModelWriter::Set(std::string_view key, ModelWriter&& child) {
  impl_->object[std::string(key)] = std::move(child.impl_->object);
}
void ModelWriter::Append(std::string_view key, ModelWriter&& child) {
  nlohmann::json& array = impl_->object[std::string(key)];
  if (!array.is_array()) array = nlohmann::json::array();
  array.push_back(std::move(child.impl_->object));
}
void ModelWriter::SetInElement(std::string_view array_key, int index, std::string_view key,
                               double value) {
  const auto it = impl_->object.find(std::string(array_key));
  if (it == impl_->object.end() || !it->is_array() || index < 0 ||
      static_cast<std::size_t>(index) >= it->size() || !(*it)[index].is_object()) {
    throw Error(
        fmt::format("model writer: no object {}[{}] to set '{}' in", array_key, index + 1, key));
  }
  (*it)[index][std::string(key)] = value;
}
int ModelWriter::ArraySize(std::string_view key) const {
  const auto it = impl_->object.find(std::string(key));
  return it != impl_->object.end() && it->is_array() ? static_cast<int>(it->size()) : 0;
}
std::string ModelWriter::ToJson() const {
  return impl_->object.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

namespace detail {
namespace {

// Points at the last character the JSON lexer has read, so the SAX events below know where
// they are: nlohmann's parser reports a position only with errors.
class TrackingIterator {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  TrackingIterator() = default;
  TrackingIterator(const char* p, const char** last_read) : p_(p), last_read_(last_read) {}
  const char& operator*() const {
    *last_read_ = p_;
    return *p_;
  }
  TrackingIterator& operator++() {
    ++p_;
    return *this;
  }
  TrackingIterator operator++(int) {
    TrackingIterator old = *this;
    ++p_;
    return old;
  }
  bool operator==(const TrackingIterator& other) const { return p_ == other.p_; }
  bool operator!=(const TrackingIterator& other) const { return p_ != other.p_; }

 private:
  const char* p_ = nullptr;
  const char** last_read_ = nullptr;
};

// Builds the document from SAX events without recursion, refusing nesting deeper than
// kMaxModelDepth and duplicated keys, each at its line and column.
class ModelSax {
 public:
  using json = nlohmann::json;
  ModelSax(const std::string& text, const std::string& source, const char** last_read)
      : text_(text), source_(source), last_read_(last_read) {}

  bool null() { return Value(nullptr); }
  bool boolean(bool b) { return Value(b); }
  bool number_integer(json::number_integer_t n) { return Value(n); }
  bool number_unsigned(json::number_unsigned_t n) { return Value(n); }
  bool number_float(json::number_float_t x, const json::string_t&) { return Value(x); }
  bool string(json::string_t& s) { return Value(std::move(s)); }
  bool binary(json::binary_t&) { return Fail(LastOffset(), "unexpected binary value"); }
  bool start_object(std::size_t) { return Open(json::object()); }
  bool start_array(std::size_t) { return Open(json::array()); }
  bool end_object() { return Close(); }
  bool end_array() { return Close(); }
  bool key(json::string_t& k) {
    json& object = *stack_.back();
    if (object.contains(k)) {
      return Fail(KeyStart(),
                  fmt::format("duplicated key \"{}\" (each key may appear once)", Excerpt(k)));
    }
    element_ = &object[k];
    return true;
  }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& e) {
    // "[json.exception.KIND.ID] parse error at line L, column C: WHAT" or "[...] WHAT": the
    // position is ours (the library's counts lines only), the words are the library's.
    std::string what = e.what();
    const size_t bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    if (what.rfind("parse error", 0) == 0) {
      const size_t colon = what.find(": ");
      if (colon != std::string::npos) what = what.substr(colon + 2);
    }
    size_t offset = position > 0 ? position - 1 : 0;
    if (e.id == 406 && position >= last_token.size()) offset = position - last_token.size();
    return Fail(offset, "invalid JSON: " + what);
  }

  json root;
  std::string error;  // the message, once parsing failed

 private:
  bool Value(json value) {
    if (stack_.empty()) {
      root = std::move(value);
    } else if (stack_.back()->is_array()) {
      stack_.back()->push_back(std::move(value));
    } else {
      *element_ = std::move(value);
    }
    return true;
  }
  bool Open(json empty) {
    if (stack_.size() >= kMaxModelDepth) {
      return Fail(LastOffset(), fmt::format("nested deeper than {} levels", kMaxModelDepth));
    }
    json* slot = nullptr;
    if (stack_.empty()) {
      root = std::move(empty);
      slot = &root;
    } else if (stack_.back()->is_array()) {
      stack_.back()->push_back(std::move(empty));
      slot = &stack_.back()->back();
    } else {
      *element_ = std::move(empty);
      slot = element_;
    }
    stack_.push_back(slot);
    return true;
  }
  bool Close() {
    stack_.pop_back();
    return true;
  }
  size_t LastOffset() const {
    return *last_read_ ? static_cast<size_t>(*last_read_ - text_.data()) : 0;
  }
  // The opening quote of the key just read (the last character read is its closing quote):
  // the first quote before it that no odd run of backslashes escapes.
  size_t KeyStart() const {
    size_t i = LastOffset();
    while (i > 0) {
      --i;
      if (text_[i] != '"') continue;
      size_t backslashes = 0;
      while (backslashes < i && text_[i - 1 - backslashes] == '\\') ++backslashes;
      if (backslashes % 2 == 0) return i;
    }
    return 0;
  }
  bool Fail(size_t offset, const std::string& what) {
    const auto [line, column] = LineAndColumn(text_, offset);
    error = FormatLocation(source_, line, column) + what;
    return false;
  }

  const std::string& text_;
  const std::string& source_;
  const char** last_read_;
  std::vector<json*> stack_;
  json* element_ = nullptr;
};

}  // namespace

nlohmann::json ParseModelJson(const std::string& text, const std::string& source) {
  const char* last_read = nullptr;
  ModelSax sax(text, source, &last_read);
  const TrackingIterator begin(text.data(), &last_read);
  const TrackingIterator end(text.data() + text.size(), &last_read);
  if (!nlohmann::json::sax_parse(begin, end, &sax) || !sax.error.empty()) {
    throw InputError(sax.error.empty() ? FormatLocation(source, 0, 0) + "invalid JSON" : sax.error);
  }
  return std::move(sax.root);
}

}  // namespace detail

namespace {

std::shared_ptr<detail::ModelDocument> MakeDocument(nlohmann::json root, std::string source) {
  auto document = std::make_shared<detail::ModelDocument>();
  document->root = std::move(root);
  document->source = std::move(source);
  document->text = document->root.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
  return document;
}

}  // namespace

ModelFile::ModelFile(std::shared_ptr<const detail::ModelDocument> document)
    : document_(std::move(document)) {
  const ModelNode root(document_, &document_->root, "", {});
  if (!document_->root.is_object()) {
    throw InputError(FormatLocation(document_->source, 1, 1) +
                     "a model file must be a JSON object");
  }
  mechanism_ = root.Child("mechanism").AsString();
  if (!root.Child("nominal").IsObject()) root.Child("nominal").Fail("expected an object");
}

ModelFile ModelFile::Parse(const std::string& text, const std::string& source) {
  auto document = std::make_shared<detail::ModelDocument>();
  document->source = source;
  document->text = text;
  document->root = detail::ParseModelJson(text, source);
  return ModelFile(std::move(document));
}

ModelFile ModelFile::Read(const std::string& path) { return Parse(ReadTextFile(path), path); }

ModelFile ModelFile::Create(const std::string& mechanism, ModelWriter&& nominal,
                            const std::string& source) {
  nlohmann::json root = nlohmann::json::object();
  root["mechanism"] = mechanism;
  root["nominal"] = std::move(nominal.impl_->object);
  return ModelFile(MakeDocument(std::move(root), source));
}

const std::string& ModelFile::source() const { return document_->source; }

std::optional<ModelNode> ModelFile::TopLevel(const std::string& key) const {
  const auto it = overrides_.find(key);
  if (it != overrides_.end()) {
    if (!it->second) return std::nullopt;  // removed
    return ModelNode(it->second, &it->second->root, "", {}).Child(key);
  }
  const ModelNode root(document_, &document_->root, "", {});
  if (!root.Has(key)) return std::nullopt;
  return root.Child(key);
}

ModelNode ModelFile::nominal() const {
  if (std::optional<ModelNode> node = TopLevel("nominal")) return *node;
  return ModelNode(document_, &document_->root, "", {}).Child("nominal");  // throws: missing
}

std::optional<ModelNode> ModelFile::identified() const { return TopLevel("identified"); }

// The document's other keys are carried by reference: a copy shares the parsed document and
// holds only the replaced keys, each a small document of its own.
ModelFile ModelFile::WithTopLevel(const std::string& key, ModelWriter* value) const {
  ModelFile copy = *this;
  if (value == nullptr) {
    copy.overrides_[key] = nullptr;
  } else {
    nlohmann::json root = nlohmann::json::object();
    root[key] = std::move(value->impl_->object);
    copy.overrides_[key] = MakeDocument(std::move(root), document_->source);
  }
  return copy;
}

ModelFile ModelFile::WithIdentified(ModelWriter&& identified) const {
  if (identified.impl_->object.empty()) return WithTopLevel("identified", nullptr);
  return WithTopLevel("identified", &identified);
}

ModelFile ModelFile::WithExtra(const std::string& key, ModelWriter&& value) const {
  return WithTopLevel(key, &value);
}

std::string ModelFile::Format() const {
  const auto dump = [](const nlohmann::json& value) {
    return value.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
  };
  if (overrides_.empty()) return dump(document_->root) + "\n";
  // As nlohmann's dump(2) of the merged object: keys in order, each member's lines indented
  // by one more level (its text holds no raw newline inside strings).
  std::map<std::string, const nlohmann::json*> members;
  for (const auto& [key, value] : document_->root.items()) members[key] = &value;
  for (const auto& [key, document] : overrides_) {
    if (document) {
      members[key] = &document->root.at(key);
    } else {
      members.erase(key);
    }
  }
  if (members.empty()) return "{}\n";
  std::string out = "{\n";
  bool first = true;
  for (const auto& [key, value] : members) {
    if (!first) out += ",\n";
    first = false;
    out += "  " + dump(nlohmann::json(key)) + ": ";
    const std::string text = dump(*value);
    for (const char c : text) {
      out += c;
      if (c == '\n') out += "  ";
    }
  }
  return out + "\n}\n";
}

}  // namespace pkmcal
