#pragma once
// Write access to one JSON object of a model file being built, without a JSON library in
// the mechanism's code. Numbers are written to round-trip exactly.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>

namespace pkmcal {

class ModelWriter {
 public:
  /// A writer for a new, empty object.
  ModelWriter();
  ~ModelWriter();
  ModelWriter(ModelWriter&&) noexcept;
  ModelWriter& operator=(ModelWriter&&) noexcept;

  void Set(std::string_view key, double value);
  void Set(std::string_view key, const Eigen::Vector3d& value);
  /// Four numbers in order (a quaternion w, x, y, z).
  void Set(std::string_view key, const Eigen::Vector4d& value);
  void Set(std::string_view key, std::string_view value);
  /// Sets key to the object `child` holds (moved in).
  void Set(std::string_view key, ModelWriter&& child);
  /// Appends the object `child` holds to the array at `key` (created when absent).
  void Append(std::string_view key, ModelWriter&& child);
  /// Sets `key` to `value` in element `index` (0-based) of the array of objects at
  /// `array_key`, which must exist and have that element (Error otherwise): how the framework
  /// adds keys of its own (a limb's "gain") to what a mechanism wrote.
  void SetInElement(std::string_view array_key, int index, std::string_view key, double value);
  /// The number of elements of the array at `key` (0 when absent or not an array).
  int ArraySize(std::string_view key) const;

  /// The object as JSON text (for ModelFile; not for mechanisms).
  std::string ToJson() const;

 private:
  friend class ModelFile;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pkmcal
