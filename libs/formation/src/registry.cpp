// The registries: one line per component. To add one, write its .h/.cpp
// (a Params struct with visit(), a class constructed from it) and add its
// line here (docs/extending.md).
#include "formsim/formation/registry.h"

#include "formsim/formation/apf.h"
#include "formsim/formation/cbf.h"
#include "formsim/formation/controller.h"
#include "formsim/formation/estimator.h"
#include "formsim/formation/kanayama.h"
#include "formsim/formation/separation_separation.h"

namespace formsim::formation {

const Registry<Controller>& controllers() {
  static const Registry<Controller> r(
      "controller",
      {
          component<Controller, LyapunovController, LyapunovParams>(
              "lyapunov", "lyapunov",
              "Lyapunov direct-method law (thesis eq. 3-18, corrected)"),
          component<Controller, FeedbackLinearizationController,
                    FeedbackLinearizationParams>(
              "feedback_linearization", "feedback_linearization",
              "feedback linearisation (thesis eqs. 3-10...3-12, V = -alpha0 "
              "e)"),
          component<Controller, KanayamaController, KanayamaParams>(
              "kanayama", "kanayama",
              "Kanayama et al. 1990 pose tracking of the slot pose (heading "
              "= the leader's)"),
          component<Controller, SeparationSeparationController,
                    SeparationSeparationParams>(
              "separation_separation", "separation_separation",
              "Desai et al. 1998 l-l control: distances to leader and "
              "leader2",
              /*leaders=*/2),
      });
  return r;
}

const Registry<LeaderEstimator>& estimators() {
  static const Registry<LeaderEstimator> r(
      "estimator",
      {
          component<LeaderEstimator, SvsfEstimator, SvsfParams>(
              "svsf", "svsf",
              "Smooth Variable Structure Filter (thesis eqs. 3-19...3-27)"),
          component<LeaderEstimator, EkfEstimator, EkfParams>(
              "ekf", "ekf", "extended Kalman filter on the unicycle model"),
          component<LeaderEstimator, RawEstimator>(
              "raw", "the last message as received, held between messages"),
      });
  return r;
}

const Registry<CommandFilter>& commandFilters() {
  static const Registry<CommandFilter> r(
      "command filter",
      {
          component<CommandFilter, SaturationFilter, SaturationParams>(
              "saturation", "saturation",
              "Burger command limits; one common scale factor keeps the "
              "commanded curvature"),
          perceiving(withMake(
              component<CommandFilter, CbfFilter, CbfParams>(
                  "cbf", "cbf",
                  "control-barrier safety filter on the control point "
                  "(exact 2-D QP, the [saturation] limits inside it)"),
              [](const ParamBook& b) -> std::unique_ptr<CommandFilter> {
                return std::make_unique<CbfFilter>(
                    b.get<CbfParams>("cbf"),
                    b.get<SaturationParams>("saturation"));
              })),
          perceiving(component<CommandFilter, ApfFilter, ApfParams>(
              "apf", "apf",
              "Khatib potential field blended with the formation by a fuzzy "
              "weight")),
      });
  return r;
}

// ---------------------------------------------------------------- book ----

namespace {
template <class Product>
void addDefaults(const Registry<Product>& reg,
                 std::map<std::string, std::unique_ptr<ParamSet>>& sets,
                 std::vector<std::string>& order) {
  for (const auto& e : reg.entries()) {
    if (e.section.empty() || sets.count(e.section)) continue;
    sets[e.section] = e.defaults();
    order.push_back(e.section);
  }
}
}  // namespace

ParamBook::ParamBook() {
  addDefaults(controllers(), sets_, order_);
  addDefaults(commandFilters(), sets_, order_);
  addDefaults(estimators(), sets_, order_);
}

ParamBook::ParamBook(const ParamBook& o) : order_(o.order_) {
  for (const auto& [k, v] : o.sets_) sets_[k] = v->clone();
}

ParamBook& ParamBook::operator=(const ParamBook& o) {
  if (this != &o) *this = ParamBook(o);
  return *this;
}

ParamSet& ParamBook::at(const std::string& section) {
  const auto it = sets_.find(section);
  if (it == sets_.end())
    throw std::out_of_range("no registered section [" + section + "]");
  return *it->second;
}

const ParamSet& ParamBook::at(const std::string& section) const {
  return const_cast<ParamBook*>(this)->at(section);
}

}  // namespace formsim::formation
