// SPDX-License-Identifier: MIT
#include "hapticon/core/util/decimator.hpp"

#include <stdexcept>
#include <string>

namespace hapticon::core {

std::size_t decimateMinMax(const double* t, const double* v, std::size_t n, double t0, double t1,
                           double width, std::vector<DecimatedPoint>& out) {
  if (!(width > 0.0) || !std::isfinite(width)) {
    throw std::invalid_argument("decimateMinMax: column width must be positive and finite, got " +
                                std::to_string(width));
  }
  const std::size_t before = out.size();
  const std::int64_t k0 = minMaxColumn(t0, width);
  const std::int64_t k1 = minMaxColumn(t1, width);
  bool open = false;
  std::int64_t k_open = 0;
  DecimatedPoint lo;
  DecimatedPoint hi;
  std::size_t i_lo = 0;
  std::size_t i_hi = 0;
  auto close = [&] {
    if (!open) return;
    if (i_lo == i_hi) {
      out.push_back(lo);
    } else if (i_lo < i_hi) {
      out.push_back(lo);
      out.push_back(hi);
    } else {
      out.push_back(hi);
      out.push_back(lo);
    }
    open = false;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i]) || !std::isfinite(t[i])) continue;
    const std::int64_t k = minMaxColumn(t[i], width);
    if (k < k0) continue;
    if (k > k1) break;
    if (!open || k != k_open) {
      close();
      open = true;
      k_open = k;
      lo = hi = {t[i], v[i]};
      i_lo = i_hi = i;
    } else if (v[i] < lo.v) {
      lo = {t[i], v[i]};
      i_lo = i;
    } else if (v[i] > hi.v) {
      hi = {t[i], v[i]};
      i_hi = i;
    }
  }
  close();
  return out.size() - before;
}

void StreamingMinMax::configure(double width, std::size_t capacity) {
  if (!(width > 0.0) || !std::isfinite(width)) {
    throw std::invalid_argument("StreamingMinMax: column width must be positive and finite, got " +
                                std::to_string(width));
  }
  if (capacity < 1) throw std::invalid_argument("StreamingMinMax: capacity must be at least 1");
  width_ = width;
  columns_.assign(capacity, Column{});
  clear();
}

void StreamingMinMax::clear() {
  head_ = 0;
  count_ = 0;
  last_t_ = -INFINITY;
}

}  // namespace hapticon::core
