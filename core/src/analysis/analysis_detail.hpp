// SPDX-License-Identifier: MIT
#pragma once
// Internals shared by analysis_*.cpp: the seeded per-block random numbers, the block scheduler
// and order-independent statistics. Not public API.

#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <exception>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hapticon/core/analysis/analysis.hpp"

namespace hapticon::core::detail {

// Uniform doubles in [0, 1) from a per-block std::mt19937_64 (53-bit mantissa: the same numbers on
// every standard library, unlike std::uniform_real_distribution).
class BlockRandom {
 public:
  explicit BlockRandom(std::uint64_t seed, std::uint64_t block)
      : engine_(splitMix64(seed, block)) {}
  double uniform() { return double(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::mt19937_64 engine_;
};

// CPU time consumed by the calling thread [s].
inline double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

inline unsigned resolveThreads(unsigned requested, std::uint64_t blocks) {
  unsigned t = requested != 0 ? requested : std::max(1U, std::thread::hardware_concurrency());
  if (blocks < t) t = unsigned(std::max<std::uint64_t>(1, blocks));
  return t;
}

inline std::uint64_t blockCount(std::uint64_t samples) {
  return (samples + kAnalysisBlock - 1) / kAnalysisBlock;
}

// Runs fn(worker, block, begin, end) for every block of `samples`, on `threads` workers that take
// blocks in turn from a shared counter. Stops taking blocks once control->cancel is set. Returns
// the number of samples evaluated. The first exception thrown by fn is rethrown after the join.
// With cpu_seconds, adds the CPU time the workers' threads spent in the loop (each thread's own
// clock, so it does not count the time a busy machine gave to other processes).
template <typename Fn>
std::uint64_t runBlocks(std::uint64_t samples, unsigned threads, AnalysisControl* control,
                        std::uint64_t progress_offset, std::uint64_t progress_total, Fn&& fn,
                        double* cpu_seconds = nullptr) {
  const std::uint64_t blocks = blockCount(samples);
  std::atomic<std::uint64_t> next{0};
  std::atomic<std::uint64_t> done{0};
  std::mutex progress_mutex;
  std::exception_ptr error;
  std::mutex error_mutex;
  std::atomic<bool> failed{false};
  std::mutex cpu_mutex;
  auto loop = [&](unsigned worker) {
    try {
      for (;;) {
        if (failed.load(std::memory_order_relaxed)) return;
        if (control && control->cancel.load(std::memory_order_relaxed)) return;
        const std::uint64_t b = next.fetch_add(1, std::memory_order_relaxed);
        if (b >= blocks) return;
        const std::uint64_t begin = b * kAnalysisBlock;
        const std::uint64_t end = std::min(samples, begin + kAnalysisBlock);
        fn(worker, b, begin, end);
        const std::uint64_t d =
            done.fetch_add(end - begin, std::memory_order_relaxed) + (end - begin);
        if (control) {
          control->done.store(progress_offset + d, std::memory_order_relaxed);
          if (control->on_progress) {
            std::lock_guard lock(progress_mutex);
            control->on_progress(progress_offset + d, progress_total);
          }
        }
      }
    } catch (...) {
      std::lock_guard lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  auto work = [&](unsigned worker) {
    const double cpu0 = threadCpuSeconds();
    loop(worker);
    if (cpu_seconds) {
      const double used = threadCpuSeconds() - cpu0;
      std::lock_guard lock(cpu_mutex);
      *cpu_seconds += used;
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads > 0 ? threads - 1 : 0);
  for (unsigned w = 1; w < threads; ++w)
    pool.emplace_back(work, w);
  work(0);
  for (auto& t : pool)
    t.join();
  if (error) std::rethrow_exception(error);
  return done.load();
}

inline bool cancelled(const AnalysisControl* control) {
  return control && control->cancel.load(std::memory_order_relaxed);
}

// Count, mean, sum of squared deviations and max of a non-negative quantity; merged (Chan et al.)
// in block order so the result does not depend on the thread count.
struct Moments {
  std::uint64_t n = 0;
  double mean = 0.0;
  double m2 = 0.0;
  double max = 0.0;
  void add(double x) {
    ++n;
    const double d = x - mean;
    mean += d / double(n);
    m2 += d * (x - mean);
    max = std::max(max, x);
  }
  void merge(const Moments& o) {
    if (o.n == 0) return;
    if (n == 0) {
      *this = o;
      return;
    }
    const double nt = double(n + o.n);
    const double d = o.mean - mean;
    mean += d * double(o.n) / nt;
    m2 += o.m2 + d * d * double(n) * double(o.n) / nt;
    n += o.n;
    max = std::max(max, o.max);
  }
  double stddev() const { return n > 0 ? std::sqrt(std::max(0.0, m2 / double(n))) : 0.0; }
};

inline void requirePositive(double v, const char* name, const char* unit) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string(name) + ": expected a positive finite number [" + unit +
                                "], got " + std::to_string(v));
  }
}

// Uniform q over the joint-limit box of joints 1-6.
inline Vec6 drawJoints(const DeviceModel& m, BlockRandom& rng) {
  Vec6 q;
  for (int i = 0; i < 6; ++i)
    q[i] = rng.uniform(m.limits.lower[i], m.limits.upper[i]);
  return q;
}

// Strided subsample bookkeeping: sample i is a keep candidate when i % stride == 0.
inline std::uint64_t keepStride(std::uint64_t samples, std::size_t keep) {
  if (keep == 0) return 0;
  return std::max<std::uint64_t>(1, (samples + keep - 1) / keep);
}

// The workspace's reach estimates (analysis_reach.cpp): the placement of the required workspace
// on the classified voxel centres and the hit-or-miss volume and coverage of both sets.
struct ReachResults {
  Coverage platform_placement;
  Coverage handle_placement;
  ReachEstimate platform;
  ReachEstimate handle;
  double wrist_step = 0.0;      // of the handle classifier's wrist grid [rad]
  std::size_t wrist_poses = 0;  // poses of that grid
};
// Points estimateReach evaluates (for the progress total): platform voxel centres + 2 passes.
std::uint64_t reachWork(const DeviceModel& m, const WorkspaceSettings& s);
ReachResults estimateReach(const DeviceModel& m, const WorkspaceSettings& s,
                           AnalysisControl* control, std::uint64_t progress_offset,
                           std::uint64_t progress_total);

}  // namespace hapticon::core::detail
