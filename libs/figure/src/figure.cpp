#include "formsim/figure/figure.h"

#include <cmath>

namespace formsim::figure {

namespace {

/// What is clipped to the panel's area: series, rules, segments,
/// circles, arrows, marks.
void drawClipped(const Panel& p, Axes& a, Canvas& c) {
  for (const Series& s : p.series)
    a.curve(s.x, s.y, s.stroke, s.marker, s.every, s.marker_size, s.first);
  for (const Rule& r : p.rules)
    r.vertical ? a.vline(r.at, r.stroke) : a.hline(r.at, r.stroke);
  a.clip();
  const double m_px = p.area.w() / (p.x.hi - p.x.lo);
  for (const Segment& s : p.segments)
    c.segment(a.at(s.x0, s.y0), a.at(s.x1, s.y1), s.stroke);
  for (const Circle& k : p.circles)
    c.circle(a.at(k.x, k.y), k.r * m_px, k.stroke);
  for (const Arrow& r : p.arrows)
    c.arrow(a.at(r.x0, r.y0), a.at(r.x1, r.y1), r.stroke, r.head);
  for (const Mark& m : p.marks)
    c.marker(a.at(m.x, m.y), m.marker, m.size, m.colour, m.lw);
  a.unclip();
}

void drawPanel(const Panel& p, Canvas& c) {
  Axes a(c, p.area, p.x, p.y, p.style);
  a.draw();
  if (p.map && !p.map->px.empty())
    c.greyImage(p.map->px, p.map->w, p.map->h, p.area.l, p.area.t, p.area.w(),
                p.area.h(), true);
  drawClipped(p, a, c);
  for (const Note& n : p.notes) {
    const double x = std::isnan(n.x) ? p.area.r : a.X(n.x);
    c.text(n.text, x + n.dx, a.Y(n.y) + n.dy, n.size, n.colour, n.h, n.v);
  }
  a.border();
}

}  // namespace

void draw(const Figure& f, Canvas& c) {
  for (const Panel& p : f.panels) drawPanel(p, c);
  for (const Text& t : f.texts)
    c.text(t.text, t.x, t.y, t.size, t.colour, t.h, t.v);
  if (!f.key.empty()) drawKey(c, f.key_at.x, f.key_at.y, f.key, f.key_style);
}

std::string render(const Figure& f, Format format) {
  Canvas c(format, f.w, f.h, f.dpi);
  draw(f, c);
  return c.finish();
}

}  // namespace formsim::figure
