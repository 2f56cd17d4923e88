// SPDX-License-Identifier: MIT
#pragma once
// Min/max plot decimation: a time axis is cut into columns of equal width (one per pixel of the
// plot), and each column that holds samples is drawn as its minimum and its maximum sample, in
// the order they occurred. A line through those points covers exactly the vertical extent the
// raw samples would paint in that pixel column, whatever the sample rate, so a plot of N pixels
// costs at most 2 N points.
//
// Columns sit on an absolute grid: column k holds the samples with floor(t / width) == k
// (minMaxColumn()), so a scrolling plot's columns do not shift under old data as time advances.
//
// StreamingMinMax folds samples into its columns as they arrive (O(1) per sample), keeping the
// newest `capacity` non-empty columns; collecting a window walks only the columns, so the per-frame
// cost of a plot is independent of the rate. decimateMinMax() is the same on a batch of samples
// (used to rebuild after the window or the width changes).
//
// Threads: plain values; one thread at a time per object.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hapticon::core {

struct DecimatedPoint {
  double t = 0.0;  // time of the sample [s]
  double v = 0.0;  // its value (the caller's unit)
};

// Index of the grid column holding time t [s] for columns `width` [s] wide.
inline std::int64_t minMaxColumn(double t, double width) {
  return static_cast<std::int64_t>(std::floor(t / width));
}

// Batch decimation of samples (t[i], v[i]), i < n, t non-decreasing. Columns of `width` [s]
// (> 0) on the absolute grid; only the columns from minMaxColumn(t0) to minMaxColumn(t1)
// (inclusive) are emitted, samples outside them are ignored, and non-finite values are skipped.
// Appends the points to `out` (oldest first) and returns how many it appended.
std::size_t decimateMinMax(const double* t, const double* v, std::size_t n, double t0, double t1,
                           double width, std::vector<DecimatedPoint>& out);

class StreamingMinMax {
 public:
  struct Column {
    std::int64_t index = 0;  // grid column
    DecimatedPoint min;
    DecimatedPoint max;
    bool min_first = true;  // the minimum occurred before (or with) the maximum
  };

  StreamingMinMax() = default;
  // Columns `width` [s] wide (> 0, finite), keeping the newest `capacity` (>= 1) non-empty ones.
  // Allocates once here; clears the content. Throws std::invalid_argument for bad values.
  void configure(double width, std::size_t capacity);
  void clear();

  double width() const { return width_; }
  std::size_t capacity() const { return columns_.size(); }
  std::size_t size() const { return count_; }  // non-empty columns held
  bool empty() const { return count_ == 0; }
  // Time of the newest sample added [s] (-inf when empty).
  double lastTime() const { return last_t_; }

  // Adds one sample. Non-finite values are skipped; a sample older than the newest column is
  // folded into the newest column (times are expected non-decreasing, as telemetry is).
  void add(double t, double v) {
    if (!std::isfinite(v) || !std::isfinite(t) || columns_.empty()) return;
    std::int64_t k = minMaxColumn(t, width_);
    if (count_ > 0 && k < newest().index) k = newest().index;
    if (count_ == 0 || k != newest().index) {
      head_ = (head_ + 1) % columns_.size();
      if (count_ < columns_.size()) ++count_;
      Column& c = columns_[head_];
      c.index = k;
      c.min = {t, v};
      c.max = {t, v};
      c.min_first = true;
    } else {
      Column& c = columns_[head_];
      if (v < c.min.v) {
        c.min = {t, v};
        c.min_first = false;
      } else if (v > c.max.v) {
        c.max = {t, v};
        c.min_first = true;
      }
    }
    if (t > last_t_) last_t_ = t;
  }

  // Calls out(const DecimatedPoint&) for the min and max of every held column from
  // minMaxColumn(t0) to minMaxColumn(t1), oldest first, each column's two in time order (one
  // point when they are the same sample). Returns the number of points emitted.
  template <typename Out>
  std::size_t collect(double t0, double t1, Out&& out) const {
    if (count_ == 0) return 0;
    const std::int64_t k0 = minMaxColumn(t0, width_);
    const std::int64_t k1 = minMaxColumn(t1, width_);
    // Walk back from the newest to the first column inside the range, then forward.
    std::size_t back = 0;
    while (back < count_ && at(back).index >= k0)
      ++back;
    std::size_t emitted = 0;
    for (std::size_t i = back; i-- > 0;) {
      const Column& c = at(i);
      if (c.index > k1) break;
      const bool same = c.min.t == c.max.t && c.min.v == c.max.v;
      if (same) {
        out(c.min);
        ++emitted;
      } else if (c.min_first) {
        out(c.min);
        out(c.max);
        emitted += 2;
      } else {
        out(c.max);
        out(c.min);
        emitted += 2;
      }
    }
    return emitted;
  }

  // The i-th newest held column (0: the newest), i < size().
  const Column& at(std::size_t i) const {
    return columns_[(head_ + columns_.size() - i) % columns_.size()];
  }

 private:
  const Column& newest() const { return columns_[head_]; }

  double width_ = 1.0;
  std::vector<Column> columns_;
  std::size_t head_ = 0;  // slot of the newest column
  std::size_t count_ = 0;
  double last_t_ = -INFINITY;
};

}  // namespace hapticon::core
