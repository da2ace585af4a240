// libs/figure's encoders and a page's drawing, on one core (Google
// Benchmark): a GIF frame of the animation's kind (640 x 480: axes, grid,
// key, trails, footprints) LZW-coded; a 1000 x 750 plot page drawn (axes
// and 8 noisy 1 400-point curves, as the velocity figures) and PNG-encoded.
//   ./build/bench/bench_figure
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "formsim/figure/axes.h"
#include "formsim/figure/canvas.h"
#include "formsim/figure/gif.h"

namespace fg = formsim::figure;

namespace {

const std::vector<fg::Rgb> kColours{{1, 1, 1},          {0, 0, 0},
                                    {0.84, 0.15, 0.16}, {0.17, 0.63, 0.17},
                                    {0.12, 0.47, 0.71}, {0.58, 0.4, 0.74}};

void drawFrame(fg::Canvas& c) {
  fg::Axes a(c, {62, 29, 520, 436}, {-2, 12, false, "x [m]"},
             {-6, 8, false, "y [m]"}, {13, 1, 6, 5});
  a.draw();
  a.border();
  for (int i = 0; i < 4; ++i) {
    std::vector<double> x, y;
    for (int k = 0; k < 300; ++k) {
      x.push_back(4 + (3 + i) * std::cos(k * 0.02));
      y.push_back(1 + (2 + i) * std::sin(k * 0.02));
    }
    a.curve(x, y, {kColours[2 + i], 1, fg::Dash::solid});
    const fg::Pt p = a.at(x.back(), y.back());
    c.circle(p, 5, {kColours[2 + i], 2, fg::Dash::solid});
    c.arrow(p, {p.x + 12, p.y - 6}, {kColours[2 + i], 2, fg::Dash::solid}, 8);
  }
  c.text("t = 100.0 s", 291, 15, 13, {}, fg::HAlign::centre,
         fg::VAlign::middle);
  for (int k = 0; k < 6; ++k)
    c.text("fol" + std::to_string(k), 560, 40 + 20 * k, 13, {},
           fg::HAlign::left, fg::VAlign::middle);
}

void drawPlot(fg::Canvas& c) {
  fg::Axes a(c, {80, 60, 740, 680}, {0, 200, false, "t [s]"},
             {-0.3, 0.3, false, "v [m/s]"}, {16, 1, 8, 6});
  a.draw();
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.01);
  for (int i = 0; i < 8; ++i) {
    std::vector<double> t, v;
    for (int k = 0; k < 1400; ++k) {
      t.push_back(200.0 * k / 1399);
      v.push_back(0.15 * std::sin(k * 0.01 + i) + noise(rng));
    }
    a.curve(
        t, v,
        {kColours[2 + i % 4], 1, i < 4 ? fg::Dash::solid : fg::Dash::dashed});
  }
  a.border();
}

void BM_GifFrameToPalette(benchmark::State& st) {
  fg::Canvas c(fg::Format::pixels, 640, 480);
  drawFrame(c);
  const fg::GifWriter g(640, 480, 8, kColours);
  (void)g.encode(c);  // the colour table met once
  for (auto _ : st) benchmark::DoNotOptimize(g.encode(c));
}
BENCHMARK(BM_GifFrameToPalette)->Unit(benchmark::kMillisecond);

void BM_GifFileOf40Frames(benchmark::State& st) {
  // giflib's LZW writing 40 frames.
  fg::Canvas c(fg::Format::pixels, 640, 480);
  drawFrame(c);
  const fg::GifWriter g(640, 480, 8, kColours);
  const std::vector<std::string> frames(40, g.encode(c));
  for (auto _ : st) benchmark::DoNotOptimize(g.file(frames));
}
BENCHMARK(BM_GifFileOf40Frames)->Unit(benchmark::kMillisecond);

void BM_GifFrameDraw(benchmark::State& st) {
  fg::Canvas back(fg::Format::pixels, 640, 480),
      c(fg::Format::pixels, 640, 480);
  for (auto _ : st) {
    c.paint(back);
    drawFrame(c);
    benchmark::DoNotOptimize(c.data());
  }
}
BENCHMARK(BM_GifFrameDraw)->Unit(benchmark::kMillisecond);

void BM_PlotPageDraw(benchmark::State& st) {
  for (auto _ : st) {
    fg::Canvas c(fg::Format::png, 1000, 750);
    drawPlot(c);
    benchmark::DoNotOptimize(c.data());
  }
}
BENCHMARK(BM_PlotPageDraw)->Unit(benchmark::kMillisecond);

void BM_PlotPagePng(benchmark::State& st) {
  // Drawn and written by cairo (its PNG writer is libpng's).
  for (auto _ : st) {
    fg::Canvas c(fg::Format::png, 1000, 750);
    drawPlot(c);
    benchmark::DoNotOptimize(c.finish());
  }
}
BENCHMARK(BM_PlotPagePng)->Unit(benchmark::kMillisecond);

void BM_PlotPageSvg(benchmark::State& st) {
  for (auto _ : st) {
    fg::Canvas c(fg::Format::svg, 1000, 750);
    drawPlot(c);
    benchmark::DoNotOptimize(c.finish());
  }
}
BENCHMARK(BM_PlotPageSvg)->Unit(benchmark::kMillisecond);

void BM_PlotPagePdf(benchmark::State& st) {
  for (auto _ : st) {
    fg::Canvas c(fg::Format::pdf, 1000, 750);
    drawPlot(c);
    benchmark::DoNotOptimize(c.finish());
  }
}
BENCHMARK(BM_PlotPagePdf)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {
void BM_MapOverPage(benchmark::State& st) {
  // A 256 x 256-cell map (white left out) over a 1000 x 1047 overview's
  // area.
  std::vector<std::uint8_t> map(256 * 256, 255);
  for (std::size_t k = 0; k < map.size(); k += 7) map[k] = k % 3 ? 0 : 205;
  fg::Canvas c(fg::Format::png, 1000, 1047);
  for (auto _ : st) {
    c.greyImage(map, 256, 256, 88.3, 41.7, 887.4, 946.2, true);
    benchmark::DoNotOptimize(c.data());
  }
}
BENCHMARK(BM_MapOverPage)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
