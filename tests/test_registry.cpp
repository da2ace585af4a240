// The registries drive the config: every registered component's section is
// loaded, documented in reference.ini and listed in the unknown-section
// error; robot names may not shadow any section; per-follower component
// names are checked against the registries.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/formation/kanayama.h"
#include "formsim/formation/registry.h"
#include "formsim/run/run.h"
#include "test_util.h"

namespace {

using formsim::InputError;
namespace formation = formsim::formation;

std::vector<std::string> registeredSections() {
  std::vector<std::string> s;
  const auto add = [&s](const auto& reg) {
    for (const auto& e : reg.entries())
      if (!e.section.empty()) s.push_back(e.section);
  };
  add(formation::controllers());
  add(formation::commandFilters());
  add(formation::estimators());
  return s;
}

std::string errorOf(const std::string& ini) {
  const auto path = formsim::test::scratch("c.ini");
  std::ofstream(path) << ini;
  try {
    formsim::run::loadRunConfig(path.string(), {}, nullptr);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Registry, EveryRegisteredSectionIsInReferenceIni) {
  std::ostringstream os;
  formsim::run::writeReferenceConfig(os);
  const std::string ref = os.str();
  for (const auto& s : registeredSections())
    EXPECT_NE(ref.find("\n[" + s + "]\n"), std::string::npos) << s;
  for (const auto& s : formsim::run::runSections())
    EXPECT_NE(ref.find("\n[" + s + "]\n"), std::string::npos) << s;
  // And the committed file is that text (regenerate it with
  // formsim --write-reference config/reference.ini).
  EXPECT_EQ(formsim::test::slurp(std::string(FORMSIM_SOURCE_DIR) +
                                 "/config/reference.ini"),
            ref);
}

TEST(Registry, RunSectionsAreTheFixedOnesPlusTheRegistries) {
  const auto run = formsim::run::runSections();
  for (const auto& s : registeredSections())
    EXPECT_NE(std::find(run.begin(), run.end(), s), run.end()) << s;
  for (const char* s : {"scenario", "leader", "link", "faults", "metrics",
                        "burger", "ode", "odometry", "laser", "output"})
    EXPECT_NE(std::find(run.begin(), run.end(), s), run.end()) << s;
}

TEST(Registry, UnknownSectionErrorListsEverySection) {
  const std::string err =
      errorOf("[scenario]\nfollowers = f\n[f]\n[lypunov]\nk1 = 2\n");
  ASSERT_NE(err.find("unknown section [lypunov]"), std::string::npos) << err;
  for (const auto& s : formsim::run::runSections())
    EXPECT_NE(err.find(s), std::string::npos) << s << " missing in: " << err;
}

TEST(Registry, ARobotNamedLikeAnySectionIsRejected) {
  for (const auto& s : formsim::run::runSections()) {
    // (A follower section [scenario] would be a duplicate section, an
    // error of its own.)
    const std::string err = errorOf("[scenario]\nfollowers = " + s + "\n" +
                                    (s == "scenario" ? "" : "[" + s + "]\n"));
    EXPECT_NE(err.find("[scenario] followers = '" + s + "'"), std::string::npos)
        << s << ": " << err;
    EXPECT_NE(err.find("not 'leader' nor a section name"), std::string::npos)
        << s << ": " << err;
  }
}

TEST(Registry, RegisteredSectionsAreLoaded) {
  const auto path = formsim::test::scratch("k.ini");
  std::ofstream(path) << "[scenario]\nfollowers = f\n[f]\ncontroller = "
                         "kanayama\n[kanayama]\nk_x = 2.5\n";
  const auto cfg = formsim::run::loadRunConfig(path.string(), {}, nullptr);
  EXPECT_EQ(
      cfg.scenario.components.get<formation::KanayamaParams>("kanayama").k_x,
      2.5);
  EXPECT_EQ(cfg.scenario.followers[0].controller, "kanayama");
  EXPECT_EQ(cfg.scenario.followers[0].filters,
            std::vector<std::string>{"saturation"});
}

TEST(Registry, PerFollowerNamesAreCheckedAgainstTheRegistries) {
  std::string err =
      errorOf("[scenario]\nfollowers = f\n[f]\nfilters = saturation pid\n");
  EXPECT_NE(err.find("[f] filters = 'pid'"), std::string::npos) << err;
  EXPECT_NE(err.find("registered command filters (saturation, cbf, apf)"),
            std::string::npos)
      << err;
  // An avoidance filter needs its follower's own laser.
  err = errorOf("[scenario]\nfollowers = f\n[f]\nfilters = cbf\n");
  EXPECT_NE(err.find("[laser] carriers = 'leader'"), std::string::npos) << err;
  EXPECT_NE(err.find("'f' among the carriers"), std::string::npos) << err;
  err = errorOf("[scenario]\nfollowers = f\n[f]\ncontroller = pid\n");
  for (const auto& n : formation::controllers().names())
    EXPECT_NE(err.find(n), std::string::npos) << n << ": " << err;
  // A two-leader law needs its second robot; others reject one.
  err = errorOf(
      "[scenario]\nfollowers = f g\n[f]\n[g]\ncontroller = "
      "separation_separation\nseparation2_m = 1\n");
  EXPECT_NE(err.find("[g] leader2"), std::string::npos) << err;
  err = errorOf(
      "[scenario]\nfollowers = f g\n[f]\n[g]\ncontroller = "
      "separation_separation\nleader2 = f\n");
  EXPECT_NE(err.find("[g] separation2_m"), std::string::npos) << err;
  err = errorOf("[scenario]\nfollowers = f g\n[f]\n[g]\nleader2 = f\n");
  EXPECT_NE(err.find("no effect with controller = lyapunov"), std::string::npos)
      << err;
  err = errorOf(
      "[scenario]\nfollowers = f g\n[f]\nleader = g\n[g]\ncontroller = "
      "separation_separation\nleader2 = f\nseparation2_m = 1\n");
  EXPECT_NE(err.find("cycle"), std::string::npos) << err;
}

}  // namespace
