#pragma once
// The measured poses a pose-based constraint takes: poses of its own, or a view of a
// measurement set's rows, so that the constraints of every limb and stage share the rows'
// poses instead of each holding a copy.

#include <cstddef>
#include <initializer_list>
#include <iterator>
#include <memory>
#include <vector>

#include "pkmcal/framework/measurement.h"
#include "pkmcal/framework/pose.h"

namespace pkmcal {

class PoseSeries {
 public:
  PoseSeries() = default;
  /// Poses of its own (shared by the copies of this series).
  PoseSeries(std::vector<Pose> poses)  // NOLINT: implicit, so a vector can be passed
      : owned_(std::make_shared<const std::vector<Pose>>(std::move(poses))),
        poses_(owned_->data()),
        size_(owned_->size()) {}
  PoseSeries(std::initializer_list<Pose> poses) : PoseSeries(std::vector<Pose>(poses)) {}
  /// The measured pose of every row, without copying: `rows` must outlive the series (a
  /// plan's stages hold the MeasurementSet they were built on, so its constraints may view it).
  static PoseSeries ViewOf(const std::vector<Measurement>& rows) {
    PoseSeries series;
    series.rows_ = rows.data();
    series.size_ = rows.size();
    return series;
  }

  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const Pose& operator[](size_t k) const { return rows_ ? rows_[k].pose : poses_[k]; }

  class const_iterator {
   public:
    using iterator_category = std::forward_iterator_tag;
    using value_type = Pose;
    using difference_type = std::ptrdiff_t;
    using pointer = const Pose*;
    using reference = const Pose&;
    const_iterator(const PoseSeries* series, size_t k) : series_(series), k_(k) {}
    reference operator*() const { return (*series_)[k_]; }
    pointer operator->() const { return &(*series_)[k_]; }
    const_iterator& operator++() {
      ++k_;
      return *this;
    }
    const_iterator operator++(int) {
      const_iterator before = *this;
      ++k_;
      return before;
    }
    bool operator==(const const_iterator& other) const { return k_ == other.k_; }
    bool operator!=(const const_iterator& other) const { return k_ != other.k_; }

   private:
    const PoseSeries* series_;
    size_t k_;
  };
  const_iterator begin() const { return {this, 0}; }
  const_iterator end() const { return {this, size_}; }

 private:
  std::shared_ptr<const std::vector<Pose>> owned_;
  const Pose* poses_ = nullptr;        // owned_'s poses, or null for a view
  const Measurement* rows_ = nullptr;  // the viewed rows, or null
  size_t size_ = 0;
};

}  // namespace pkmcal
