#include "formsim/figure/axes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace formsim::figure {

namespace {

double niceStep(double span, int n) {
  const double raw = span / std::max(1, n);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

/// A tick's label: as many decimals as the step needs, no "-0".
std::string tickLabel(double v, double step) {
  if (std::abs(v) < 1e-9 * step) v = 0;
  const int decimals =
      std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

const Rgb kGrid = Rgb::hex("#d9d9d9");
const Rgb kBlack{0, 0, 0};

}  // namespace

std::vector<double> niceTicks(double lo, double hi, int n, double* step) {
  std::vector<double> t;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return t;
  const double s = niceStep(hi - lo, n);
  if (step) *step = s;
  for (double k = std::ceil(lo / s - 1e-9); k * s <= hi + 1e-9 * s; k += 1)
    t.push_back(k * s);
  return t;
}

void niceRange(double& lo, double& hi, int n) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    lo = 0;
    hi = 1;
    return;
  }
  if (!(hi > lo)) {
    const double d = std::max(std::abs(lo) * 0.1, 1e-3);
    lo -= d;
    hi += d;
  }
  const double s = niceStep(hi - lo, n);
  lo = std::floor(lo / s + 1e-9) * s;
  hi = std::ceil(hi / s - 1e-9) * s;
}

void equalScale(const Area& a, Axis& x, Axis& y) {
  const double sx = (x.hi - x.lo) / a.w(), sy = (y.hi - y.lo) / a.h();
  if (sx > sy) {
    const double c = 0.5 * (y.lo + y.hi), half = 0.5 * sx * a.h();
    y.lo = c - half;
    y.hi = c + half;
  } else {
    const double c = 0.5 * (x.lo + x.hi), half = 0.5 * sy * a.w();
    x.lo = c - half;
    x.hi = c + half;
  }
}

Axes::Axes(Canvas& c, const Area& a, const Axis& x, const Axis& y,
           const AxesStyle& s)
    : c_(c), a_(a), x_(x), y_(y), s_(s) {}

double Axes::X(double x) const {
  if (x_.log)
    return a_.l + (std::log10(x) - std::log10(x_.lo)) /
                      (std::log10(x_.hi) - std::log10(x_.lo)) * a_.w();
  return a_.l + (x - x_.lo) / (x_.hi - x_.lo) * a_.w();
}

double Axes::Y(double y) const {
  if (y_.log)
    return a_.b - (std::log10(y) - std::log10(y_.lo)) /
                      (std::log10(y_.hi) - std::log10(y_.lo)) * a_.h();
  return a_.b - (y - y_.lo) / (y_.hi - y_.lo) * a_.h();
}

void Axes::draw() {
  const double thin = std::max(0.5, 0.5 * s_.lw);
  // Ticks: major ones with the grid; minor: the log decades' 2..9.
  const auto xt = ticks(x_, xTicks()), yt = ticks(y_, yTicks());
  for (const Tick& t : xt)
    if (t.major)
      c_.segment({X(t.v), a_.t}, {X(t.v), a_.b}, {kGrid, thin, Dash::solid});
  for (const Tick& t : yt)
    if (t.major)
      c_.segment({a_.l, Y(t.v)}, {a_.r, Y(t.v)}, {kGrid, thin, Dash::solid});
  border();
  const double gap = 0.5 * s_.font;
  double ylab_w = 0;
  if (x_.tick_labels)
    for (const Tick& t : xt)
      if (!t.label.empty())
        c_.text(t.label, X(t.v), a_.b + gap, s_.font, kBlack, HAlign::centre,
                VAlign::top, false, x_.log);
  if (y_.tick_labels)
    for (const Tick& t : yt)
      if (!t.label.empty() && (s_.top_label || Y(t.v) > a_.t + 0.6 * s_.font)) {
        ylab_w = std::max(ylab_w, c_.textWidth(t.label, s_.font, y_.log));
        c_.text(t.label, a_.l - gap, Y(t.v), s_.font, kBlack, HAlign::right,
                VAlign::middle, false, y_.log);
      }
  if (!x_.label.empty())
    c_.text(x_.label, 0.5 * (a_.l + a_.r),
            a_.b + gap + (x_.tick_labels ? 1.25 * s_.font : 0), s_.font, kBlack,
            HAlign::centre, VAlign::top, false, true);
  if (!y_.label.empty())
    c_.text(y_.label, a_.l - 2 * gap - std::max(ylab_w, 2.0 * s_.font),
            0.5 * (a_.t + a_.b), s_.font, kBlack, HAlign::centre,
            VAlign::bottom, true, true);
}

std::vector<Axes::Tick> Axes::ticks(const Axis& ax, int n) {
  std::vector<Tick> out;
  if (ax.log) {
    const int k0 = static_cast<int>(std::floor(std::log10(ax.lo) + 1e-9)),
              k1 = static_cast<int>(std::ceil(std::log10(ax.hi) - 1e-9));
    const int every = std::max(1, (k1 - k0 + n - 1) / std::max(1, n));
    for (int k = k0; k <= k1; ++k) {
      const double d = std::pow(10.0, k);
      const bool major = (k - k0) % every == 0;
      if (d >= ax.lo * (1 - 1e-9) && d <= ax.hi * (1 + 1e-9))
        out.push_back(
            {d, major,
             major ? "10^{" + std::to_string(k) + "}" : std::string()});
      if (every == 1)
        for (int m = 2; m <= 9; ++m) {
          const double v = m * d;
          if (v > ax.lo && v < ax.hi) out.push_back({v, false, ""});
        }
    }
    return out;
  }
  double step = 1;
  for (double v : niceTicks(ax.lo, ax.hi, n, &step))
    out.push_back({v, true, tickLabel(v, step)});
  return out;
}

void Axes::border() {
  const double tick = 0.45 * s_.font, thin = std::max(0.5, 0.5 * s_.lw);
  const Stroke ts{kBlack, thin, Dash::solid};
  const auto xt = ticks(x_, xTicks()), yt = ticks(y_, yTicks());
  for (const Tick& t : xt) {
    const double x = X(t.v), l = t.major ? tick : 0.5 * tick;
    c_.segment({x, a_.b}, {x, a_.b - l}, ts);
    c_.segment({x, a_.t}, {x, a_.t + l}, ts);
  }
  for (const Tick& t : yt) {
    const double y = Y(t.v), l = t.major ? tick : 0.5 * tick;
    c_.segment({a_.l, y}, {a_.l + l, y}, ts);
    c_.segment({a_.r, y}, {a_.r - l, y}, ts);
  }
  c_.strokeRect(a_.l, a_.t, a_.w(), a_.h(), {kBlack, thin * 1.4, Dash::solid});
}

// As many ticks as asked, but no closer than their labels need.
int Axes::xTicks() const {
  return std::max(2, std::min(s_.x_ticks, int(a_.w() / (4.5 * s_.font))));
}
int Axes::yTicks() const {
  return std::max(2, std::min(s_.y_ticks, int(a_.h() / (2.2 * s_.font))));
}

void Axes::clip() { c_.clip(a_.l, a_.t, a_.w(), a_.h()); }
void Axes::unclip() { c_.unclip(); }

void Axes::curve(const std::vector<double>& x, const std::vector<double>& y,
                 const Stroke& s, Marker m, std::size_t every, double size,
                 std::size_t first) {
  const std::size_t n = std::min(x.size(), y.size());
  std::vector<Pt> p(n);
  for (std::size_t k = 0; k < n; ++k) {
    const bool ok = std::isfinite(x[k]) && std::isfinite(y[k]) &&
                    (!x_.log || x[k] > 0) && (!y_.log || y[k] > 0);
    p[k] = ok ? at(x[k], y[k]) : Pt{NAN, NAN};
  }
  clip();
  c_.curve(p, s);
  if (m != Marker::none && every > 0)
    for (std::size_t k = first; k < n; k += every)
      c_.marker(p[k], m, size, s.colour, s.width);
  unclip();
}

void Axes::hline(double y, const Stroke& s) {
  clip();
  c_.segment({a_.l, Y(y)}, {a_.r, Y(y)}, s);
  unclip();
}

void Axes::vline(double x, const Stroke& s) {
  clip();
  c_.segment({X(x), a_.t}, {X(x), a_.b}, s);
  unclip();
}

// ---------------------------------------------------------------- keys --

Pt keySize(Canvas& c, const std::vector<KeyEntry>& e, const KeyStyle& s) {
  const int cols = std::max(1, s.columns);
  const std::size_t rows = (e.size() + cols - 1) / cols;
  double text_w = 0;
  for (const KeyEntry& k : e)
    text_w = std::max(text_w, c.textWidth(k.text, s.font));
  const double pad = 0.5 * s.font, line = 1.3 * s.font;
  const double col_w = s.sample + pad + text_w + pad;
  return {2 * pad + cols * col_w - pad,
          2 * pad + double(rows) * line - 0.3 * s.font};
}

int fitKeyColumns(Canvas& c, const std::vector<KeyEntry>& e, KeyStyle s,
                  double max_w) {
  for (int cols = std::max(1, s.columns); cols > 1; --cols) {
    s.columns = cols;
    if (keySize(c, e, s).x <= max_w) return cols;
  }
  return 1;
}

void drawKey(Canvas& c, double x, double y, const std::vector<KeyEntry>& e,
             const KeyStyle& s) {
  const Pt size = keySize(c, e, s);
  const int cols = std::max(1, s.columns);
  const std::size_t rows = (e.size() + cols - 1) / cols;
  if (s.boxed) {
    c.fillRect(x, y, size.x, size.y, {1, 1, 1});
    c.strokeRect(x, y, size.x, size.y,
                 {kBlack, std::max(0.5, 0.06 * s.font), Dash::solid});
  }
  double text_w = 0;
  for (const KeyEntry& k : e)
    text_w = std::max(text_w, c.textWidth(k.text, s.font));
  const double pad = 0.5 * s.font, line = 1.3 * s.font;
  const double col_w = s.sample + pad + text_w + pad;
  for (std::size_t i = 0; i < e.size(); ++i) {
    const KeyEntry& k = e[i];
    const std::size_t col = i / rows, row = i % rows;
    const double x0 = x + pad + double(col) * col_w;
    const double cy = y + pad + (double(row) + 0.5) * line - 0.15 * s.font;
    if (k.box) {
      c.fillRect(x0 + 0.2 * s.sample, cy - 0.3 * s.font, 0.6 * s.sample,
                 0.6 * s.font, k.fill);
    } else if (k.circle) {
      c.circle({x0 + 0.5 * s.sample, cy}, 0.35 * s.font, k.stroke);
    } else if (k.vertical) {
      c.segment({x0 + 0.5 * s.sample, cy - 0.55 * s.font},
                {x0 + 0.5 * s.sample, cy + 0.55 * s.font}, k.stroke);
    } else if (k.line) {
      c.segment({x0, cy}, {x0 + s.sample, cy}, k.stroke);
    }
    if (k.marker != Marker::none)
      c.marker({x0 + 0.5 * s.sample, cy}, k.marker, k.marker_size,
               k.marker_colour, k.stroke.width);
    c.text(k.text, x0 + s.sample + pad, cy, s.font, kBlack, HAlign::left,
           VAlign::middle);
  }
}

}  // namespace formsim::figure
