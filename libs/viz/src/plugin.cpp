// formsim-gui.so: the live view for the formsim app, loaded with dlopen
// only for --gui (formsim/viz/options.h).
#include "formsim/viz/live.h"
#include "formsim/viz/options.h"
#include "formsim/viz/viewer.h"

namespace {

std::unique_ptr<formsim::sim::Observer> makeLiveView(
    const formsim::sim::Simulation& simu, const formsim::sim::Scenario& sc,
    const formsim::viz::LiveOptions& opt) {
  return std::make_unique<formsim::viz::LiveView>(simu, sc, opt);
}

void finish(formsim::sim::Observer& view, const formsim::sim::Result& r) {
  static_cast<formsim::viz::LiveView&>(view).finish(r);
}

const formsim::viz::GuiPlugin kPlugin{&formsim::viz::requireDisplay,
                                      &makeLiveView, &finish};

}  // namespace

extern "C" __attribute__((visibility("default"))) const formsim::viz::GuiPlugin*
formsim_gui_plugin() {
  return &kPlugin;
}
