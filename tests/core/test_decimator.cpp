// SPDX-License-Identifier: MIT
// Min/max plot decimation against a brute-force reference: for every grid column, the minimum
// and maximum sample (first occurrence), in time order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "hapticon/core/util/decimator.hpp"

namespace hapticon::core {
namespace {

struct Samples {
  std::vector<double> t;
  std::vector<double> v;
};

// Irregular times (gaps, bursts, repeated stamps) and a signal with spikes.
Samples makeSamples(std::uint32_t seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> step(0.0, 2e-3);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 99);
  Samples s;
  double t = -0.3;
  for (std::size_t i = 0; i < n; ++i) {
    const int p = pick(rng);
    if (p == 0) t += 0.05;      // a gap of many columns
    if (p > 2) t += step(rng);  // else a repeated time stamp
    double v = std::sin(7.0 * t) + 0.1 * noise(rng);
    if (p == 5) v += 20.0;  // spike
    if (p == 6) v = std::numeric_limits<double>::quiet_NaN();
    s.t.push_back(t);
    s.v.push_back(v);
  }
  return s;
}

// Brute force: group finite samples by column, pick first min and first max, order by index.
std::vector<DecimatedPoint> reference(const Samples& s, double t0, double t1, double width) {
  const auto k0 = static_cast<std::int64_t>(std::floor(t0 / width));
  const auto k1 = static_cast<std::int64_t>(std::floor(t1 / width));
  std::map<std::int64_t, std::vector<std::size_t>> columns;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (!std::isfinite(s.v[i])) continue;
    const auto k = static_cast<std::int64_t>(std::floor(s.t[i] / width));
    if (k >= k0 && k <= k1) columns[k].push_back(i);
  }
  std::vector<DecimatedPoint> out;
  for (const auto& [k, idx] : columns) {
    std::size_t lo = idx.front();
    std::size_t hi = idx.front();
    for (std::size_t i : idx) {
      if (s.v[i] < s.v[lo]) lo = i;
      if (s.v[i] > s.v[hi]) hi = i;
    }
    if (lo == hi) {
      out.push_back({s.t[lo], s.v[lo]});
    } else {
      const std::size_t a = std::min(lo, hi);
      const std::size_t b = std::max(lo, hi);
      out.push_back({s.t[a], s.v[a]});
      out.push_back({s.t[b], s.v[b]});
    }
  }
  return out;
}

void expectSame(const std::vector<DecimatedPoint>& got, const std::vector<DecimatedPoint>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].t, want[i].t) << "point " << i;
    EXPECT_EQ(got[i].v, want[i].v) << "point " << i;
  }
}

TEST(Decimator, BatchMatchesBruteForce) {
  const Samples s = makeSamples(7, 20000);
  const double t_end = s.t.back();
  for (const auto& [t0, t1, cols] : std::vector<std::tuple<double, double, int>>{
           {-0.3, t_end, 500}, {1.0, 3.0, 37}, {0.0, 0.5, 2000}, {t_end - 2.0, t_end, 1}}) {
    const double width = (t1 - t0) / cols;
    std::vector<DecimatedPoint> got;
    const std::size_t n = decimateMinMax(s.t.data(), s.v.data(), s.t.size(), t0, t1, width, got);
    EXPECT_EQ(n, got.size());
    expectSame(got, reference(s, t0, t1, width));
    EXPECT_LE(got.size(), 2u * static_cast<std::size_t>(cols + 1));
  }
}

TEST(Decimator, StreamingMatchesBruteForceAndBatch) {
  const Samples s = makeSamples(11, 30000);
  const double width = 0.004;
  StreamingMinMax d;
  d.configure(width, 100000);
  for (std::size_t i = 0; i < s.t.size(); ++i)
    d.add(s.t[i], s.v[i]);
  const double t1 = s.t.back();
  for (double t0 : {-1.0, 2.0, t1 - 1.0, t1 - 0.01}) {
    std::vector<DecimatedPoint> got;
    const std::size_t n = d.collect(t0, t1, [&](const DecimatedPoint& p) { got.push_back(p); });
    EXPECT_EQ(n, got.size());
    expectSame(got, reference(s, t0, t1, width));
    std::vector<DecimatedPoint> batch;
    decimateMinMax(s.t.data(), s.v.data(), s.t.size(), t0, t1, width, batch);
    expectSame(got, batch);
  }
}

TEST(Decimator, StreamingKeepsOnlyTheNewestColumns) {
  StreamingMinMax d;
  d.configure(0.1, 5);
  // One sample per column in columns 0..19, value = column.
  for (int k = 0; k < 20; ++k)
    d.add(0.1 * k + 0.05, double(k));
  EXPECT_EQ(d.size(), 5u);
  std::vector<DecimatedPoint> got;
  d.collect(-100.0, 100.0, [&](const DecimatedPoint& p) { got.push_back(p); });
  ASSERT_EQ(got.size(), 5u);
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(got[std::size_t(i)].v, double(15 + i));
  EXPECT_DOUBLE_EQ(d.lastTime(), 1.95);
}

TEST(Decimator, CostIsBoundedByColumnsNotRate) {
  // The same 2 s of a 3 Hz sine at 1 kHz and at 4 kHz over 400 columns: at most 2 points per
  // column, and the envelope (min, max of the points) is the signal's.
  for (double rate : {1000.0, 4000.0}) {
    StreamingMinMax d;
    d.configure(2.0 / 400, 410);
    const int n = int(2.0 * rate);
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i < n; ++i) {
      const double t = i / rate;
      const double v = std::sin(2.0 * 3.14159265358979 * 3.0 * t);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      d.add(t, v);
    }
    double plo = 1e9, phi = -1e9;
    const std::size_t points = d.collect(0.0, 2.0, [&](const DecimatedPoint& p) {
      plo = std::min(plo, p.v);
      phi = std::max(phi, p.v);
    });
    EXPECT_LE(points, 2u * 401u) << rate;
    EXPECT_GE(points, 400u) << rate;
    EXPECT_EQ(plo, lo);
    EXPECT_EQ(phi, hi);
  }
}

TEST(Decimator, BadConfigurationIsRefusedWithReason) {
  StreamingMinMax d;
  try {
    d.configure(0.0, 10);
    FAIL() << "zero width accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("width"), std::string::npos);
  }
  EXPECT_THROW(d.configure(1.0, 0), std::invalid_argument);
  std::vector<DecimatedPoint> out;
  const double t = 0.0, v = 0.0;
  EXPECT_THROW(decimateMinMax(&t, &v, 1, 0.0, 1.0, -1.0, out), std::invalid_argument);
}

}  // namespace
}  // namespace hapticon::core
