// SPDX-License-Identifier: MIT
#pragma once
// Axis helpers shared by the console's live charts (Live plots, Tuning): a round tick step and
// the vertical autoscale with hysteresis.
//
// Threads: GUI thread.

class QValueAxis;

namespace hapticon::ui {

// A round step (1, 2 or 5 x 10^k), at least span / ticks, so that span takes about `ticks`
// intervals.
double plotStep(double span, int ticks);

// Fits `y` to the data range [lo, hi], widened to at least min_span around its middle: 8 %
// padding, limits on whole steps of plotStep(.., ticks), labels with as many decimals as the
// step needs. Hysteresis: the axis is left alone while it holds the data and is at most 2.5
// times the data's span.
void fitValueAxis(QValueAxis* y, double lo, double hi, double min_span, int ticks);

}  // namespace hapticon::ui
