// SPDX-License-Identifier: MIT
// The Z-width bench's sweep (zwidth.hpp): sources, settings, the boundary searches by bisection
// and their distribution over worker threads.
#include "hapticon/core/haptics/zwidth.hpp"

#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "hapticon/core/estimation/estimator.hpp"
#include "haptics/zwidth_detail.hpp"

namespace hapticon::core {

const char* toString(HandCondition h) {
  return h == HandCondition::Released ? "released" : "grasping";
}

namespace {

const char* const kSourceForms =
    "window, window:W_S, fd-lpf:CUTOFF_HZ, levant, ti-kf, ekf, nmkf (self-tuned), with "
    "\":fixed\" or \":tuned\" after a Kalman filter's name, or backward (1-DoF only)";

double parsePositive(std::string_view spec, std::string_view text) {
  const std::string s(text);
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || s.empty() || !std::isfinite(v) || !(v > 0.0)) {
    throw std::invalid_argument("velocity source '" + std::string(spec) + "': '" + s +
                                "' is not a positive number");
  }
  return v;
}

}  // namespace

VelocitySource parseVelocitySource(std::string_view spec) {
  VelocitySource src;
  src.spec = std::string(spec);
  const std::size_t colon = spec.find(':');
  const std::string_view name = spec.substr(0, colon);
  const std::string_view arg = colon == std::string_view::npos ? "" : spec.substr(colon + 1);
  const bool kalman = name == "nmkf" || name == "ekf" || name == "ti-kf";
  if (name == "backward" && arg.empty()) return src;
  if (name == "window") {
    src.estimator = "window";
    src.parameters.emplace_back("window_s", arg.empty() ? 0.02 : parsePositive(spec, arg));
  } else if (name == "fd-lpf" && !arg.empty()) {
    src.estimator = "fd-lpf";
    src.parameters.emplace_back("cutoff_hz", parsePositive(spec, arg));
  } else if (name == "levant" && arg.empty()) {
    src.estimator = "levant";
  } else if (kalman && (arg.empty() || arg == "fixed" || arg == "tuned")) {
    src.estimator = std::string(name);
    src.self_tuned = arg == "tuned" || (arg.empty() && name == "nmkf");
  } else {
    throw std::invalid_argument("unknown velocity source '" + std::string(spec) +
                                "' (expected one of: " + kSourceForms + ")");
  }
  return src;
}

const char* validate(const ZWidthSettings& s) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (s.sources.empty() || s.sources.size() > 64) return "sources: expected 1 to 64";
  if (s.rates_hz.empty() || s.rates_hz.size() > 16) return "rates: expected 1 to 16";
  for (double r : s.rates_hz)
    if (!(positive(r) && r >= 100.0 && r <= 20000.0)) return "rates: expected 100 to 20000 Hz";
  if (s.hands.empty() || s.hands.size() > 2) return "hands: expected released and/or grasping";
  if (!(positive(s.k_min) && positive(s.k_max) && s.k_max > s.k_min && s.k_max <= 1e7))
    return "stiffness range: expected 0 < k_min < k_max <= 1e7 N/m";
  if (!(positive(s.b_min) && positive(s.b_max) && s.b_max > s.b_min && s.b_max <= 1e4))
    return "damping range: expected 0 < b_min < b_max <= 1e4 N·s/m";
  if (s.damping_points < 2 || s.damping_points > 64) return "damping points: expected 2 to 64";
  if (s.bisection_steps < 1 || s.bisection_steps > 40) return "bisection steps: expected 1 to 40";
  if (!(std::isfinite(s.damping_search_stiffness) && s.damping_search_stiffness >= 0.0))
    return "damping search stiffness: expected a number >= 0 N/m";
  if (!(std::isfinite(s.duration_s) && s.duration_s >= 2.0 && s.duration_s <= 60.0))
    return "duration: expected 2 to 60 s (the last two seconds are judged)";
  if (!(std::isfinite(s.start_depth) && s.start_depth >= 0.0 && s.start_depth <= 0.02))
    return "start depth: expected 0 to 0.02 m";
  if (!(std::isfinite(s.preload_n) && s.preload_n >= 0.0 && s.preload_n <= 10.0))
    return "preload: expected 0 to 10 N";
  if (!(positive(s.oscillation_counts) && s.oscillation_counts <= 1000.0))
    return "oscillation threshold: expected 0 to 1000 counts";
  if (!(std::isfinite(s.decay_ratio) && s.decay_ratio >= 0.0 && s.decay_ratio <= 1.0))
    return "decay ratio: expected 0 (automatic) to 1";
  const HandModel& h = s.hand;
  if (!(positive(h.mass) && h.mass <= 5.0)) return "hand mass: expected (0, 5] kg";
  if (!(positive(h.stiffness) && h.stiffness <= 1e5))
    return "hand stiffness: expected (0, 1e5] N/m";
  if (!(std::isfinite(h.damping) && h.damping >= 0.0 && h.damping <= 1e3))
    return "hand damping: expected 0 to 1000 N·s/m";
  if (!(positive(h.push_speed) && h.push_speed <= 1.0)) return "push speed: expected (0, 1] m/s";
  if (!(positive(h.hold_force) && h.hold_force <= 10.0)) return "hold force: expected (0, 10] N";
  if (!(std::isfinite(h.start_gap) && h.start_gap >= 0.0 && h.start_gap <= 0.02))
    return "start gap: expected 0 to 0.02 m";
  if (!(positive(s.substep_hz) && s.substep_hz <= 1e6))
    return "sub-step rate: expected (0, 1e6] Hz";
  if (s.threads < 0 || s.threads > 256) return "threads: expected 0 (the cores) to 256";
  if (s.plant == ZWidthPlant::OneDof) {
    OneDofPlant p = s.one_dof;
    p.period = 1e-3;
    if (const char* why = validate(p)) return why;
  }
  return nullptr;
}

std::vector<double> dampingGrid(const ZWidthSettings& s) {
  std::vector<double> grid;
  const int n = s.damping_points;
  for (int i = 0; i < n; ++i)
    grid.push_back(s.b_min * std::pow(s.b_max / s.b_min, double(i) / (n - 1)));
  return grid;
}

double stableArea(const std::vector<ZWidthBoundaryPoint>& boundary, double k_min) {
  double area = 0.0;
  const auto height = [&](const ZWidthBoundaryPoint& p) {
    return p.max_stiffness > k_min ? std::log10(p.max_stiffness / k_min) : 0.0;
  };
  for (std::size_t i = 1; i < boundary.size(); ++i) {
    const double w = std::log10(boundary[i].damping / boundary[i - 1].damping);
    area += 0.5 * w * (height(boundary[i]) + height(boundary[i - 1]));
  }
  return area;
}

WallTestContext makeWallTestContext(const DeviceModel& model, const ZWidthSettings& s,
                                    const VelocitySource& source, double rate_hz,
                                    HandCondition hand) {
  WallTestContext c;
  c.plant = s.plant;
  c.source = source;
  c.rate_hz = rate_hz;
  c.hand = hand;
  if (s.plant == ZWidthPlant::OneDof && !source.estimator.empty()) {
    throw std::invalid_argument("velocity source '" + source.spec +
                                "': the 1-DoF plant takes only 'backward'");
  }
  if (s.plant == ZWidthPlant::Device && source.estimator.empty()) {
    throw std::invalid_argument("velocity source 'backward' is for the 1-DoF plant only");
  }
  if (source.self_tuned) c.tuned = detail::selfTuneOnWarmup(model, s, source, rate_hz);
  return c;
}

namespace {

// Counts wall tests for the progress callback and answers "cancelled?".
class Ticker {
 public:
  Ticker(const ZWidthProgress& progress, const std::atomic<bool>* cancel, std::size_t total)
      : progress_(progress), cancel_(cancel), total_(total) {}
  bool cancelled() const { return cancel_ != nullptr && cancel_->load(std::memory_order_relaxed); }
  void tick() {
    const std::lock_guard lock(mutex_);
    ++done_;
    if (progress_) progress_(done_, total_);
  }
  std::size_t done() const { return done_; }

 private:
  const ZWidthProgress& progress_;
  const std::atomic<bool>* cancel_;
  std::size_t total_;
  std::size_t done_ = 0;
  std::mutex mutex_;
};

struct Search {
  const DeviceModel& model;
  const ZWidthSettings& s;
  Ticker& ticker;

  // false: cancelled before the test ran.
  bool stable(const WallTestContext& c, double k, double b, bool& ran) {
    ran = !ticker.cancelled();
    if (!ran) return false;
    const bool ok = runWallTest(model, s, c, WallTestPoint{k, b}).stable;
    ticker.tick();
    return ok;
  }

  // The largest stable K at B: k_max, k_min, then bisection in log K.
  ZWidthBoundaryPoint stiffness(const WallTestContext& c, double b) {
    ZWidthBoundaryPoint p;
    p.damping = b;
    bool ran = false;
    if (stable(c, s.k_max, b, ran)) {
      p.max_stiffness = s.k_max;
      p.done = ran;
      return p;
    }
    if (!ran) return p;
    if (!stable(c, s.k_min, b, ran)) {
      p.unstable_above = s.k_min;
      p.done = ran;
      return p;
    }
    double lo = s.k_min, hi = s.k_max;
    for (int i = 0; i < s.bisection_steps; ++i) {
      const double mid = std::sqrt(lo * hi);
      const bool ok = stable(c, mid, b, ran);
      if (!ran) return p;
      (ok ? lo : hi) = mid;
    }
    p.max_stiffness = lo;
    p.unstable_above = hi;
    p.done = true;
    return p;
  }

  // The largest stable B at K: every grid value, then bisection above the highest stable one.
  double damping(const WallTestContext& c, double k, const std::vector<double>& grid, bool& done) {
    done = false;
    int top = -1;
    bool ran = false;
    for (int i = 0; i < int(grid.size()); ++i) {
      if (stable(c, k, grid[std::size_t(i)], ran)) top = i;
      if (!ran) return 0.0;
    }
    if (top < 0 || top + 1 == int(grid.size())) {
      done = true;
      return top < 0 ? 0.0 : grid.back();
    }
    double lo = grid[std::size_t(top)], hi = grid[std::size_t(top + 1)];
    for (int i = 0; i < s.bisection_steps; ++i) {
      const double mid = std::sqrt(lo * hi);
      const bool ok = stable(c, k, mid, ran);
      if (!ran) return lo;
      (ok ? lo : hi) = mid;
    }
    done = true;
    return lo;
  }
};

// Runs job(i) for i in [0, n) on `threads` threads; rethrows the first exception.
void parallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& job) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto worker = [&] {
    for (std::size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) {
      try {
        job(i);
      } catch (...) {
        const std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads && std::size_t(t) < n; ++t)
    pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool)
    t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace

ZWidthResult runZWidth(const DeviceModel& model, const ZWidthSettings& s,
                       const ZWidthProgress& progress, const std::atomic<bool>* cancel) {
  if (const char* why = validate(s)) throw std::invalid_argument(std::string("zwidth: ") + why);
  std::vector<VelocitySource> sources;
  for (const std::string& spec : s.sources)
    sources.push_back(parseVelocitySource(spec));
  const auto t0 = std::chrono::steady_clock::now();
  ZWidthResult r;
  r.threads = s.threads > 0 ? s.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  r.damping_grid = dampingGrid(s);
  const std::size_t points = r.damping_grid.size();

  struct CurveKey {
    std::size_t source;
    double rate;
    HandCondition hand;
  };
  std::vector<CurveKey> keys;
  for (std::size_t i = 0; i < sources.size(); ++i)
    for (double rate : s.rates_hz)
      for (HandCondition h : s.hands)
        keys.push_back({i, rate, h});

  // Phase 1: the self-tuning warm-ups, once per (source, rate) and shared by the hands, in
  // parallel; then the contexts.
  std::vector<std::pair<std::size_t, double>> tunings;
  for (std::size_t i = 0; i < sources.size(); ++i)
    if (sources[i].self_tuned && s.plant == ZWidthPlant::Device)
      for (double rate : s.rates_hz)
        tunings.emplace_back(i, rate);
  std::vector<std::vector<std::pair<std::string, double>>> tuned(tunings.size());
  parallelFor(tunings.size(), r.threads, [&](std::size_t i) {
    if (cancel != nullptr && cancel->load()) return;
    tuned[i] = detail::selfTuneOnWarmup(model, s, sources[tunings[i].first], tunings[i].second);
  });
  std::vector<WallTestContext> contexts;
  for (const CurveKey& key : keys) {
    VelocitySource source = sources[key.source];
    source.self_tuned = false;  // tuned above
    contexts.push_back(makeWallTestContext(model, s, source, key.rate, key.hand));
    contexts.back().source.self_tuned = sources[key.source].self_tuned;
    for (std::size_t t = 0; t < tunings.size(); ++t)
      if (tunings[t].first == key.source && tunings[t].second == key.rate)
        contexts.back().tuned = tuned[t];
  }

  // Phase 2: one search per (curve, B), and one damping search per curve when asked.
  const bool damping_search = s.damping_search_stiffness > 0.0;
  const std::size_t per_curve = points + (damping_search ? 1 : 0);
  const std::size_t per_point = std::size_t(2 + s.bisection_steps);
  const std::size_t per_damping_search = points + std::size_t(s.bisection_steps);
  const std::size_t total =
      keys.size() * (points * per_point + (damping_search ? per_damping_search : 0));
  Ticker ticker(progress, cancel, total);
  Search search{model, s, ticker};
  r.curves.resize(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    ZWidthSweepCurve& c = r.curves[i];
    c.source = sources[keys[i].source].spec;
    c.rate_hz = keys[i].rate;
    c.hand = keys[i].hand;
    c.tuned = contexts[i].tuned;
    c.boundary.resize(points);
    for (std::size_t j = 0; j < points; ++j)
      c.boundary[j].damping = r.damping_grid[j];
  }
  const bool cancelled_early = cancel != nullptr && cancel->load();
  if (!cancelled_early) {
    parallelFor(keys.size() * per_curve, r.threads, [&](std::size_t task) {
      const std::size_t ci = task / per_curve, j = task % per_curve;
      ZWidthSweepCurve& c = r.curves[ci];
      if (j < points) {
        c.boundary[j] = search.stiffness(contexts[ci], r.damping_grid[j]);
      } else {
        c.max_damping = search.damping(contexts[ci], s.damping_search_stiffness, r.damping_grid,
                                       c.max_damping_done);
      }
    });
  }
  for (ZWidthSweepCurve& c : r.curves) {
    c.area = stableArea(c.boundary, s.k_min);
    c.complete = std::all_of(c.boundary.begin(), c.boundary.end(),
                             [](const ZWidthBoundaryPoint& p) { return p.done; }) &&
                 (!damping_search || c.max_damping_done);
    if (!c.complete) r.cancelled = true;
  }
  r.wall_tests = ticker.done();
  // The damping search skips its bisection when the grid decides; the bar still ends full.
  if (!r.cancelled && progress && r.wall_tests < total) progress(total, total);
  r.wall_clock_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace hapticon::core
