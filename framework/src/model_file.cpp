#include "pkmcal/framework/model_file.h"

#include <fmt/format.h>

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
std::string ModelWriter::ToJson() const { return impl_->object.dump(); }

namespace {

std::shared_ptr<detail::ModelDocument> MakeDocument(nlohmann::json root, std::string source) {
  auto document = std::make_shared<detail::ModelDocument>();
  document->root = std::move(root);
  document->source = std::move(source);
  document->text = document->root.dump(2);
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
  try {
    document->root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const auto [line, column] = detail::LineAndColumn(text, e.byte > 0 ? e.byte - 1 : 0);
    std::string what = e.what();
    const size_t colon = what.find(": ", what.find("parse error"));
    if (colon != std::string::npos) what = what.substr(colon + 2);
    throw InputError(FormatLocation(source, line, column) + "invalid JSON: " + what);
  }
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

ModelNode ModelFile::nominal() const {
  return ModelNode(document_, &document_->root, "", {}).Child("nominal");
}

std::optional<ModelNode> ModelFile::identified() const {
  const ModelNode root(document_, &document_->root, "", {});
  if (!root.Has("identified")) return std::nullopt;
  return root.Child("identified");
}

ModelFile ModelFile::WithIdentified(ModelWriter&& identified) const {
  nlohmann::json root = document_->root;
  if (identified.impl_->object.empty()) {
    root.erase("identified");
  } else {
    root["identified"] = std::move(identified.impl_->object);
  }
  return ModelFile(MakeDocument(std::move(root), document_->source));
}

ModelFile ModelFile::WithExtra(const std::string& key, ModelWriter&& value) const {
  nlohmann::json root = document_->root;
  root[key] = std::move(value.impl_->object);
  return ModelFile(MakeDocument(std::move(root), document_->source));
}

std::string ModelFile::Format() const { return document_->root.dump(2) + "\n"; }

}  // namespace pkmcal
