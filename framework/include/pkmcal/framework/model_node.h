#pragma once
// Read access to one value of a model file (JSON) that knows where it is.
//
// Mechanism plugins read their parameters through ModelNode, so every error names the file,
// the line and column of the value and its path ("identified.limbs[2].l"), and no plugin
// needs a JSON library. Numbers must be finite.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace pkmcal {

namespace detail {
struct ModelDocument;  // the parsed file; defined in model_node.cpp
}

class ModelNode {
 public:
  /// The value's path in the file: "nominal", "identified.limbs[2].n".
  const std::string& path() const { return path_; }

  bool IsObject() const;
  bool IsArray() const;
  bool Has(std::string_view key) const;
  /// A member of this object; throws InputError naming the path if it is missing.
  ModelNode Child(std::string_view key) const;
  /// The length of this array; throws InputError if it is not an array.
  int Size() const;
  /// Element `index` (0-based; paths print it 1-based, as files number limbs from 1).
  ModelNode Element(int index) const;

  double AsNumber() const;
  Eigen::Vector3d AsVector3() const;
  std::string AsString() const;

  double Number(std::string_view key) const { return Child(key).AsNumber(); }
  Eigen::Vector3d Vector3(std::string_view key) const { return Child(key).AsVector3(); }
  /// Child `key`, a number that must be > 0 (in `unit`): else InvalidValueError
  /// "...: must be positive (metres), is -0.1".
  double PositiveNumber(std::string_view key, std::string_view unit = "metres") const;
  /// Child `key`, an array of 3 numbers whose norm is within 1e-6 of 1, returned normalised:
  /// else InvalidValueError "...: must be a unit vector, has norm 1.5".
  Eigen::Vector3d UnitVector3(std::string_view key) const;

  /// Throws InvalidValueError "FILE:LINE:COL: PATH: what" for this value.
  [[noreturn]] void Fail(const std::string& what) const;

  /// "FILE:LINE:COL: PATH" of this value (for messages).
  std::string Where() const;
  /// "FILE:LINE:COL: PATH: what" (no path for the file's root).
  std::string Describe(const std::string& what) const;

 private:
  friend struct detail::ModelDocument;
  friend class ModelFile;
  ModelNode(std::shared_ptr<const detail::ModelDocument> document, const void* value,
            std::string path, std::vector<std::string> tokens);
  std::shared_ptr<const detail::ModelDocument> document_;
  const void* value_;                // the nlohmann::json value inside document_
  std::string path_;                 // for messages
  std::vector<std::string> tokens_;  // keys and array indices (as decimal) from the root
};

}  // namespace pkmcal
