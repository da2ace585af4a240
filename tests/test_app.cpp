// End to end: the formsim app on the shipped configs, its outputs, its exit
// codes, its error messages and its determinism.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "test_util.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kApp = FORMSIM_APP;
const std::string kSrc = FORMSIM_SOURCE_DIR;

using formsim::test::scratch;
using formsim::test::slurp;
using AppRun = formsim::test::Run;

/// Runs the app with an argument vector (no shell).
AppRun runApp(const std::vector<std::string>& args, const std::string& tag) {
  std::vector<std::string> argv{kApp};
  argv.insert(argv.end(), args.begin(), args.end());
  return formsim::test::run(argv, tag);
}

/// The same with the arguments split at spaces (none of them has one).
AppRun runApp(const std::string& args, const std::string& tag) {
  std::vector<std::string> v;
  std::istringstream is(args);
  for (std::string a; is >> a;) v.push_back(a);
  return runApp(v, tag);
}

json summaryOf(const fs::path& dir) {
  return json::parse(slurp(dir / "summary.json"));
}

fs::path writeConfig(const std::string& name, const std::string& text) {
  const fs::path p = scratch(name + ".ini");
  std::ofstream(p) << text;
  return p;
}

}  // namespace

TEST(App, HelpAndVersion) {
  AppRun r = runApp("--help", "help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--set"), std::string::npos);
  EXPECT_NE(r.out.find("--seed"), std::string::npos);
  r = runApp("--version", "version");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("0.1.0"), std::string::npos);
}

TEST(App, MatlabLyapunovReproducesTheThesis) {
  const fs::path out = scratch("matlab_lyapunov");
  const AppRun r = runApp(
      kSrc + "/config/seed_matlab_lyapunov.ini --quiet --out " + out.string(),
      "matlab_lyap");
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = summaryOf(out);
  const json& f = s["followers"][0];
  EXPECT_EQ(f["controller"], "lyapunov");
  // docs/control_laws.md: initial error 4.51 m, < 2 cm from about 0.54 s
  // (thesis 0.53).
  EXPECT_NEAR(f["max_error_m"].get<double>(), 4.51, 0.01);
  EXPECT_NEAR(f["settle_time_s"].get<double>(), 0.54, 0.04);
  EXPECT_LT(f["final_error_m"].get<double>(), 1e-6);
  for (const char* key :
       {"config", "seed", "backend", "sim_time_s", "wall_time_s",
        "real_time_factor", "collisions", "followers"})
    EXPECT_TRUE(s.contains(key)) << key;
  for (const char* key :
       {"name", "controller", "estimator", "settle_threshold_m",
        "settle_time_s", "rms_error_m", "max_error_m", "final_error_m"})
    EXPECT_TRUE(f.contains(key)) << key;
  // The animation: a GIF with one graphic-control block per frame.
  const std::string gif = slurp(out / "formation.gif");
  ASSERT_GT(gif.size(), 1000u);
  EXPECT_EQ(gif.substr(0, 6), "GIF89a");
  std::size_t frames = 0;
  for (auto p = gif.find("\x21\xf9\x04"); p != std::string::npos;
       p = gif.find("\x21\xf9\x04", p + 3))
    ++frames;
  EXPECT_EQ(frames, 51u);  // t = 0 and [output] animation_frames more
  for (const char* png :
       {"trajectories.png", "tracking_errors.png", "linear_velocity.png",
        "angular_velocity.png", "overview.png"}) {
    EXPECT_TRUE(fs::exists(out / png)) << png;
    EXPECT_GT(fs::file_size(out / png), 5000u) << png;
  }
}

TEST(App, MatlabFeedbackLinearizationReproducesTheThesis) {
  const fs::path out = scratch("matlab_fl");
  const AppRun r = runApp(kSrc + "/config/seed_matlab_fl.ini --quiet --out " +
                              out.string() + " --set output.plots=false",
                          "matlab_fl");
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = summaryOf(out);
  const json& f = s["followers"][0];
  // docs/control_laws.md: < 1 cm from about 6.1 s (thesis: "after 6 s").
  EXPECT_NEAR(f["settle_time_s"].get<double>(), 6.1, 0.2);
  EXPECT_NEAR(f["max_error_m"].get<double>(), 4.51, 0.01);
}

// The two laws added through the registry, on the MATLAB case's leader.
TEST(App, MatlabKanayamaSettlesOnAnAbeamSlot) {
  const fs::path out = scratch("matlab_kanayama");
  const AppRun r = runApp(kSrc +
                              "/config/seed_matlab_kanayama.ini --quiet "
                              "--set output.plots=false --out " +
                              out.string(),
                          "matlab_kanayama");
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = summaryOf(out);
  const json& f = s["followers"][0];
  EXPECT_EQ(f["controller"], "kanayama");
  EXPECT_NEAR(f["settle_time_s"].get<double>(), 0.86, 0.05);
  EXPECT_LT(f["final_error_m"].get<double>(), 1e-5);
  EXPECT_LT(f["steady_rms_heading_error_rad"].get<double>(), 0.05);
  // On the thesis's slot (7 pi / 6) the slot pose is not a unicycle path:
  // a residual stays (docs/control_laws.md).
  const fs::path out2 = scratch("matlab_kanayama_behind");
  ASSERT_EQ(runApp(kSrc +
                       "/config/seed_matlab_kanayama.ini --quiet --set "
                       "output.plots=false --set "
                       "follower.bearing_rad=3.665191429188092 --out " +
                       out2.string(),
                   "matlab_kanayama_behind")
                .code,
            0);
  const json s2 = summaryOf(out2);
  const json& g = s2["followers"][0];
  EXPECT_TRUE(g["settle_time_s"].is_null());
  EXPECT_NEAR(g["final_error_m"].get<double>(), 0.073, 0.005);
}

TEST(App, MatlabTriangleWithAFollowerOnTwoLeaders) {
  const fs::path out = scratch("matlab_ll");
  const AppRun r = runApp(kSrc +
                              "/config/seed_matlab_ll.ini --quiet --set "
                              "output.plots=false --out " +
                              out.string(),
                          "matlab_ll");
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = summaryOf(out);
  ASSERT_EQ(s["followers"].size(), 2u);
  const json& ll = s["followers"][1];
  EXPECT_EQ(ll["controller"], "separation_separation");
  ASSERT_FALSE(ll["settle_time_s"].is_null());
  EXPECT_LT(ll["settle_time_s"].get<double>(), 2.0);
  EXPECT_LT(ll["final_error_m"].get<double>(), 1e-5);
  // The distances themselves, from the trajectories at the end.
  std::ifstream f(out / "trajectories.csv");
  std::string line, last_leader, last_f1, last_f2;
  while (std::getline(f, line)) {
    if (line.find(",leader,") != std::string::npos) last_leader = line;
    if (line.find(",fol1,") != std::string::npos) last_f1 = line;
    if (line.find(",fol2,") != std::string::npos) last_f2 = line;
  }
  const auto pose = [](const std::string& l) {
    std::stringstream ss(l);
    std::string t, name, x, y, th;
    std::getline(ss, t, ',');
    std::getline(ss, name, ',');
    std::getline(ss, x, ',');
    std::getline(ss, y, ',');
    std::getline(ss, th, ',');
    return std::array<double, 3>{std::stod(x), std::stod(y), std::stod(th)};
  };
  const auto L = pose(last_leader), A = pose(last_f1), B = pose(last_f2);
  const double px = B[0] + 0.2 * std::cos(B[2]),
               py = B[1] + 0.2 * std::sin(B[2]);
  EXPECT_NEAR(std::hypot(px - L[0], py - L[1]), 1.5, 1e-4);
  EXPECT_NEAR(std::hypot(px - A[0], py - A[1]), 1.5, 1e-4);
}

// Collisions say who hit what: a leader driving at the corridor's end wall
// and a follower driving into the leader.
TEST(App, CollisionsSayWhoAndWhat) {
  const fs::path dir = scratch("collide");
  fs::create_directories(dir);
  const fs::path cfg = dir / "c.ini";
  std::ofstream(cfg) << "[scenario]\nbackend = ode\nduration_s = 20\n"
                        "world = "
                     << kSrc
                     << "/worlds/corridor.ini\n"
                        "followers = f\n"
                        "[leader]\nx_m = 31\ny_m = 0\ntheta_rad = 0\n"
                        "driver = constant\nv_mps = 0.2\nw_radps = 0\n"
                        "[f]\nx_m = 29.5\ny_m = 0\nseparation_m = 0\n"
                        "bearing_rad = 3.14159\npose_source = ground_truth\n";
  const fs::path out = dir / "out";
  const AppRun r = runApp({cfg.string(), "--quiet", "--out", out.string(),
                           "--set", "output.plots=false"},
                          "collide");
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = summaryOf(out);
  ASSERT_GE(s["collisions"].get<int>(), 2);
  EXPECT_GE(s["leader"]["collisions"].get<int>(), 2);  // the wall, then f
  const json& f = s["followers"][0];
  EXPECT_GE(f["collisions"].get<int>(), 1);
  EXPECT_LT(f["min_robot_clearance_m"].get<double>(), 0.0);
  EXPECT_GT(f["min_wall_clearance_m"].get<double>(), 0.0);
  const std::string csv = slurp(out / "collisions.csv");
  EXPECT_EQ(csv.rfind("t_s,robot,other,duration_s\n", 0), 0u) << csv;
  EXPECT_NE(csv.find(",leader,wall,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",f,leader,"), std::string::npos) << csv;
  // One row per collision in the summary's count.
  std::size_t rows = 0;
  for (char c : csv) rows += c == '\n';
  EXPECT_EQ(rows - 1, s["collisions"].get<std::size_t>());
}

// A formation changing shape on a schedule: a wedge, then a column; the
// slots move smoothly over transition_s and the switches are logged.
TEST(App, FormationChangesShapeOnItsSchedule) {
  const fs::path dir = scratch("shapes");
  fs::create_directories(dir);
  const fs::path cfg = dir / "c.ini";
  std::ofstream(cfg)
      << "[scenario]\nduration_s = 40\nfollowers = a b\n"
         "[leader]\ndriver = constant\nv_mps = 0.1\nw_radps = 0\n"
         "[a]\nx_m = -0.9\ny_m = 0.7\nseparation_m = 1\n"
         "bearing_rad = 2.356\npose_source = ground_truth\n"
         "[b]\nx_m = -0.9\ny_m = -0.7\nseparation_m = 1\n"
         "bearing_rad = 3.927\npose_source = ground_truth\n"
         "[formation]\nshapes = column\nschedule = 10:column\n"
         "transition_s = 5\n"
         "[column]\na = 0.8 3.14159265\nb = 1.6 3.14159265\n"
         // the 1 cm final error below: on the leader's noise-free odometry
         "[odometry]\nnoise_model = none\n";
  const fs::path out = dir / "out";
  const AppRun r = runApp(
      {cfg.string(), "--out", out.string(), "--set", "output.plots=false"},
      "shapes");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("formation: (own slots) -> column (schedule)"),
            std::string::npos)
      << r.err;
  const std::string ev = slurp(out / "formation_events.csv");
  EXPECT_NE(ev.find("10.000000,schedule,,column,0\n"), std::string::npos) << ev;
  // Separation of b from metrics.csv: 1 m before the switch, 1.6 m after
  // the transition, in between and monotone during it.
  std::ifstream f(out / "metrics.csv");
  std::string line;
  std::getline(f, line);
  double prev = 0.0, at9 = 0, at12 = 0, at30 = 0;
  bool monotone = true;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    if (c[1] != "b") continue;
    const double t = std::stod(c[0]), sep = std::stod(c[7]);
    if (t > 10.0 && t < 15.0) monotone = monotone && sep >= prev - 1e-3;
    prev = sep;
    if (std::abs(t - 9.0) < 1e-9) at9 = sep;
    if (std::abs(t - 12.5) < 1e-9) at12 = sep;
    if (std::abs(t - 30.0) < 1e-9) at30 = sep;
  }
  EXPECT_NEAR(at9, 1.0, 0.02);
  EXPECT_GT(at12, 1.05);
  EXPECT_LT(at12, 1.55);
  EXPECT_NEAR(at30, 1.6, 0.02);
  EXPECT_TRUE(monotone);
  const json s = summaryOf(out);
  EXPECT_LT(s["followers"][1]["final_error_m"].get<double>(), 0.01);
}

// Optimal assignment: two followers whose slots in the new shape are each
// other's old ones swap nothing: each goes to the slot nearest it.
TEST(App, OptimalAssignmentAvoidsCrossingSlots) {
  const fs::path dir = scratch("assign");
  fs::create_directories(dir);
  const fs::path cfg = dir / "c.ini";
  // a behind-left, b behind-right; the shape "mirror" names them the other
  // way round. keep: they cross; optimal: they stay.
  std::ofstream(cfg)
      << "[scenario]\nduration_s = 20\nfollowers = a b\n"
         "[leader]\ndriver = constant\nv_mps = 0.1\nw_radps = 0\n"
         "[a]\nx_m = -0.9\ny_m = 0.7\nseparation_m = 1\n"
         "bearing_rad = 2.356\npose_source = ground_truth\n"
         "[b]\nx_m = -0.9\ny_m = -0.7\nseparation_m = 1\n"
         "bearing_rad = 3.927\npose_source = ground_truth\n"
         "[formation]\nshapes = mirror\nschedule = 5:mirror\n"
         "[mirror]\na = 1 3.927\nb = 1 2.356\n";
  for (const std::string mode : {"keep", "optimal"}) {
    const fs::path out = dir / mode;
    const AppRun r =
        runApp({cfg.string(), "--quiet", "--out", out.string(), "--set",
                "output.plots=false", "--set", "formation.assignment=" + mode},
               "assign_" + mode);
    ASSERT_EQ(r.code, 0) << r.err;
    // a's bearing at the end: crossed over (keep) or still behind-left.
    std::ifstream f(out / "metrics.csv");
    std::string line, last_a;
    while (std::getline(f, line))
      if (line.find(",a,") != std::string::npos) last_a = line;
    std::stringstream ss(last_a);
    std::vector<std::string> c;
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    const double bearing = std::stod(c[8]);
    if (mode == "keep")
      EXPECT_LT(bearing, 0.0) << last_a;  // now behind-right (-2.356)
    else
      EXPECT_GT(bearing, 0.0) << last_a;  // still behind-left
  }
}

TEST(App, ShapeErrorsNameTheirKey) {
  const fs::path dir = scratch("shape_err");
  fs::create_directories(dir);
  const fs::path cfg = dir / "c.ini";
  std::ofstream(cfg) << "[scenario]\nfollowers = a\n[a]\n"
                        "[formation]\nshapes = column\nschedule = 5:wedge\n"
                        "[column]\na = 1 3.14\n";
  AppRun r = runApp({cfg.string(), "--quiet", "--out", (dir / "out").string()},
                    "shape_err");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("[formation] schedule"), std::string::npos) << r.err;
  std::ofstream(cfg) << "[scenario]\nfollowers = a\n[a]\n"
                        "[formation]\nshapes = column\n[column]\nz = 1 3\n";
  r = runApp({cfg.string(), "--quiet", "--out", (dir / "out").string()},
             "shape_err2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("[column] z"), std::string::npos) << r.err;
  std::ofstream(cfg) << "[scenario]\nfollowers = a\n[a]\n"
                        "[formation]\nshapes = column\nnarrow_shape = col\n"
                        "[column]\na = 1 3\n";
  r = runApp({cfg.string(), "--quiet", "--out", (dir / "out").string()},
             "shape_err3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("[formation] narrow_shape = 'col'"), std::string::npos)
      << r.err;
  std::ofstream(cfg) << "[scenario]\nfollowers = a\n[a]\n"
                        "[formation]\nshapes = column\nnarrow_shape = column\n"
                        "narrow_width_m = 2\nwide_width_m = 1.5\n"
                        "[column]\na = 1 3\n";
  r = runApp({cfg.string(), "--quiet", "--out", (dir / "out").string()},
             "shape_err4");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("[formation] wide_width_m"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(App, MetricsCsvHasOneRowPerFollowerPerTick) {
  const fs::path out = scratch("rows");
  const AppRun r = runApp(kSrc +
                              "/config/seed_rounded_lyapunov.ini --quiet "
                              "--set scenario.duration_s=5 --set "
                              "output.plots=false --out " +
                              out.string(),
                          "rows");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream f(out / "metrics.csv");
  std::string header, line;
  std::getline(f, header);
  for (const char* col :
       {"t_s", "robot", "x_e_m", "y_e_m", "error_m", "separation_m",
        "bearing_rad", "v_mps", "w_radps", "x_m", "y_m", "theta_rad", "est_x_m",
        "est_y_m", "est_theta_rad", "est_v_mps", "est_w_radps"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  std::size_t rows = 0;
  while (std::getline(f, line)) ++rows;
  EXPECT_EQ(rows, 3u * 501u);  // 3 followers, 5 s at 100 Hz, both ends
  EXPECT_EQ(summaryOf(out)["followers"].size(), 3u);
}

class RosScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(RosScenario, AllFollowersConverge) {
  const std::string name = GetParam();
  const fs::path out = scratch(name);
  const AppRun r =
      runApp(kSrc + "/config/" + name +
                 ".ini --quiet --set output.plots=false --out " + out.string(),
             name);
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = summaryOf(out);
  ASSERT_EQ(s["followers"].size(), 3u);
  // On ODE, in the empty arena: physical contacts are modelled and none
  // happens; every follower keeps a positive clearance.
  EXPECT_EQ(s["backend"], "ode");
  EXPECT_EQ(s["collisions_modelled"], true);
  EXPECT_EQ(s["collisions"], 0);
  for (const json& f : s["followers"]) {
    EXPECT_GT(f["min_clearance_m"].get<double>(), 0.1) << f.dump();
    ASSERT_FALSE(f["settle_time_s"].is_null()) << f.dump();
    // Settled well before the end, and steady error a fraction of the
    // threshold (0.05 m).
    EXPECT_LT(f["settle_time_s"].get<double>(),
              0.8 * s["sim_time_s"].get<double>())
        << f.dump();
    EXPECT_LT(f["steady_rms_error_m"].get<double>(), 0.02) << f.dump();
  }
}

INSTANTIATE_TEST_SUITE_P(Thesis, RosScenario,
                         ::testing::Values("seed_rounded_lyapunov",
                                           "seed_s_lyapunov", "seed_rounded_fl",
                                           "seed_s_fl"));

TEST(App, ReferenceConfigRuns) {
  const fs::path out = scratch("reference");
  const AppRun r = runApp(kSrc + "/config/reference.ini --quiet --out " +
                              out.string() + " --set output.plots=false",
                          "reference");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}

TEST(App, SameConfigAndSeedGiveIdenticalMetricsBytes) {
  const std::string base = kSrc +
                           "/config/seed_s_lyapunov.ini --quiet --set "
                           "scenario.duration_s=30 --set output.plots=false "
                           "--set link.position_noise_m=0.05 ";
  const fs::path a = scratch("det_a"), b = scratch("det_b"),
                 c = scratch("det_c");
  ASSERT_EQ(runApp(base + "--seed 3 --out " + a.string(), "det_a").code, 0);
  ASSERT_EQ(runApp(base + "--seed 3 --out " + b.string(), "det_b").code, 0);
  ASSERT_EQ(runApp(base + "--seed 4 --out " + c.string(), "det_c").code, 0);
  const std::string ma = slurp(a / "metrics.csv");
  EXPECT_GT(ma.size(), 10000u);
  EXPECT_EQ(ma, slurp(b / "metrics.csv"));
  EXPECT_EQ(slurp(a / "trajectories.csv"), slurp(b / "trajectories.csv"));
  EXPECT_NE(ma, slurp(c / "metrics.csv"));
  EXPECT_EQ(summaryOf(a)["seed"], 3);
}

// The leader on MRPT's reactive navigator through the office: every
// waypoint reached, no collision, every follower settled on its slot at
// the end (the figures are in the README).
TEST(App, OfficeNavReachesEveryWaypointWithoutCollision) {
  const fs::path out = scratch("office_nav");
  const AppRun r =
      runApp(kSrc + "/config/office_nav.ini --out " + out.string() +
                 " --set output.rawlog=false --set output.plots=false"
                 " --set output.simplemap=false --set output.gridmap=false"
                 " --set output.octomap=false",
             "office_nav");
  ASSERT_EQ(r.code, 0) << r.err;
  const json s = summaryOf(out);
  const json& lead = s["leader"];
  EXPECT_EQ(lead["driver"], "reactive_nav");
  EXPECT_EQ(lead["waypoints_total"], 12);
  EXPECT_EQ(lead["waypoints_reached"], 12);
  EXPECT_EQ(lead["navigation_finished"], true);
  EXPECT_EQ(lead["navigation_failed"], false);
  EXPECT_EQ(lead["events"]["apparent_collision"], 0);
  EXPECT_EQ(lead["events"]["way_seems_blocked"], 0);
  EXPECT_GT(lead["path_length_m"].get<double>(), 28.0);
  EXPECT_EQ(s["collisions_modelled"], true);
  EXPECT_EQ(s["collisions"], 0);
  ASSERT_EQ(s["followers"].size(), 3u);
  for (const auto& f : s["followers"]) {
    EXPECT_FALSE(f["settle_time_s"].is_null()) << f["name"];
    EXPECT_LT(f["final_error_m"].get<double>(), 0.05) << f["name"];
    EXPECT_GT(f["min_clearance_m"].get<double>(), 0.0) << f["name"];
  }
  // The events are logged, in time order, and on stderr.
  const std::string ev = slurp(out / "nav_events.csv");
  EXPECT_EQ(ev.rfind("t_s,event,waypoint\n", 0), 0u);
  EXPECT_NE(ev.find(",waypoint_reached,11\n"), std::string::npos);
  EXPECT_NE(r.err.find("leader: waypoint_reached (waypoint 11 of 12"),
            std::string::npos)
      << r.err;
}

TEST(App, LossyLinkAndFaultsAreDeterministicToo) {
  // Every channel and fault knob on: the same seed gives the same bytes,
  // another seed other losses.
  const std::string base =
      kSrc +
      "/config/seed_rounded_lyapunov.ini --quiet --set scenario.duration_s=20 "
      "--set scenario.backend=kinematic --set output.plots=false "
      "--set link.position_noise_m=0.05 --set link.latency_s=0.1 "
      "--set link.jitter_s=0.2 --set link.drop_probability=0.3 "
      "--set link.burst_probability=0.05 --set link.blackouts=5:1 "
      "--set odometry.noise_model=gaussian --set fol1.pose_source=odometry "
      "--set faults.wheel_radius_error=0.02 --set faults.stall_robots=fol2 "
      "--set faults.stall_start_s=3 --set faults.stall_duration_s=2 ";
  const fs::path a = scratch("lossy_a"), b = scratch("lossy_b"),
                 c = scratch("lossy_c");
  ASSERT_EQ(runApp(base + "--seed 5 --out " + a.string(), "lossy_a").code, 0);
  ASSERT_EQ(runApp(base + "--seed 5 --out " + b.string(), "lossy_b").code, 0);
  ASSERT_EQ(runApp(base + "--seed 6 --out " + c.string(), "lossy_c").code, 0);
  const std::string ma = slurp(a / "metrics.csv");
  EXPECT_GT(ma.size(), 10000u);
  EXPECT_EQ(ma, slurp(b / "metrics.csv"));
  EXPECT_EQ(slurp(a / "trajectories.csv"), slurp(b / "trajectories.csv"));
  EXPECT_NE(ma, slurp(c / "metrics.csv"));
}

// ---------------------------------------------------------- bad input ----

struct BadInput {
  const char* name;
  const char* ini;         // config text ("" = use a missing file)
  const char* extra_args;  // more command-line arguments
  std::vector<const char*> must_mention;
};

// Shown in test listings instead of the struct's bytes.
void PrintTo(const BadInput& b, std::ostream* os) { *os << b.name; }

class AppBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(AppBadInput, ExitsWithCode2AndWritesNothing) {
  const BadInput& b = GetParam();
  const fs::path cfg = std::string(b.ini).empty()
                           ? fs::path("/nonexistent/dir/none.ini")
                           : writeConfig(b.name, b.ini);
  const fs::path out = scratch(std::string("bad_") + b.name);
  const AppRun r = runApp(
      cfg.string() + " --quiet --out " + out.string() + " " + b.extra_args,
      std::string("bad_") + b.name);
  EXPECT_EQ(r.code, 2) << r.err;
  for (const char* m : b.must_mention)
    EXPECT_NE(r.err.find(m), std::string::npos)
        << "stderr should mention '" << m << "':\n"
        << r.err;
  EXPECT_FALSE(fs::exists(out)) << "nothing may be written on bad input";
}

INSTANTIATE_TEST_SUITE_P(
    Configs, AppBadInput,
    ::testing::Values(
        BadInput{"missing_file", "", "", {"none.ini", "cannot open"}},
        BadInput{"negative_gain",
                 "[scenario]\nfollowers = f\n[f]\n[lyapunov]\nk1 = -2\n",
                 "",
                 {"[lyapunov]", "k1", "'-2'", "> 0"}},
        BadInput{"gamma_one",
                 "[scenario]\nfollowers = f\n[f]\n[svsf]\ngamma = 1\n",
                 "",
                 {"[svsf]", "gamma", "'1'", "(0, 1)"}},
        BadInput{"negative_separation",
                 "[scenario]\nfollowers = f\n[f]\nseparation_m = -1.5\n",
                 "",
                 {"[f]", "separation_m", "'-1.5'", ">= 0"}},
        BadInput{"unknown_section",
                 "[scenario]\nfollowers = f\n[f]\n[lypunov]\n"
                 "k1 = 2\n",
                 "",
                 {"lypunov", "unknown section"}},
        BadInput{"unknown_key",
                 "[scenario]\nfollowers = f\n[f]\nspeed = 3\n",
                 "",
                 {"[f]", "speed", "unknown key"}},
        BadInput{"wrong_type",
                 "[scenario]\nfollowers = f\nduration_s = long\n[f]\n",
                 "",
                 {"[scenario]", "duration_s", "'long'", "a number"}},
        BadInput{"bad_choice",
                 "[scenario]\nfollowers = f\n[f]\ncontroller = pid\n",
                 "",
                 {"controller", "'pid'", "lyapunov"}},
        BadInput{"missing_follower_section",
                 "[scenario]\nfollowers = f g\n[f]\n",
                 "",
                 {"[g]"}},
        BadInput{"bad_set",
                 "[scenario]\nfollowers = f\n[f]\n",
                 "--set lyapunov.k2=zero",
                 {"--set", "k2", "'zero'"}},
        BadInput{"bad_set_syntax",
                 "[scenario]\nfollowers = f\n[f]\n",
                 "--set k2",
                 {"--set", "SECTION.KEY=VALUE"}},
        BadInput{"bad_seed_cli",
                 "[scenario]\nfollowers = f\n[f]\n",
                 "--seed notanumber",
                 {"seed"}},
        BadInput{"unknown_option",
                 "[scenario]\nfollowers = f\n[f]\n",
                 "--frobnicate",
                 {"frobnicate"}},
        BadInput{"binary_garbage",
                 "\x83\x8a\x01\xb3=\xcb\x16?\n\xa8\xdd\x00\xc6",
                 "",
                 {"garbage.ini:1", "UTF-8"}},
        BadInput{"missing_world",
                 "[scenario]\nfollowers = f\nworld = no_such_world.ini\n"
                 "[f]\n",
                 "",
                 {"[scenario]", "world", "no_such_world.ini"}},
        BadInput{"bad_world_image",
                 "[scenario]\nfollowers = f\nbackend = ode\n[f]\n",
                 "--set scenario.world=" FORMSIM_SOURCE_DIR
                 "/tests/data/bad_world.ini",
                 {"bad_world.ini", "[world]", "file"}},
        BadInput{"laser_carrier",
                 "[scenario]\nfollowers = f\n[f]\n[laser]\ncarriers = g\n",
                 "",
                 {"[laser]", "carriers", "'g'"}},
        BadInput{"nav_odd_waypoints",
                 "[scenario]\nfollowers = f\n[f]\n[leader]\ndriver = "
                 "reactive_nav\nnav_waypoints_m = 1 2 3\n",
                 "",
                 {"[leader]", "nav_waypoints_m", "x y pairs"}},
        BadInput{
            "nav_no_waypoints",
            "[scenario]\nfollowers = f\n[f]\n[leader]\ndriver = reactive_nav\n",
            "",
            {"[leader]", "nav_waypoints_m", "at least one"}},
        BadInput{"nav_rate_above_control",
                 "[scenario]\nfollowers = f\n[f]\n[leader]\ndriver = "
                 "reactive_nav\nnav_waypoints_m = 1 0\nnav_rate_hz = 500\n",
                 "",
                 {"[leader]", "nav_rate_hz", "control_rate_hz"}},
        BadInput{"nav_without_laser",
                 "[scenario]\nfollowers = f\n[f]\n[leader]\ndriver = "
                 "reactive_nav\nnav_waypoints_m = 1 0\n[laser]\ncarriers = f\n",
                 "",
                 {"[laser]", "carriers", "leader"}},
        BadInput{"nav_missing_config",
                 "[scenario]\nfollowers = f\n[f]\n[leader]\ndriver = "
                 "reactive_nav\nnav_waypoints_m = 1 0\nnav_config = nope.ini\n",
                 "",
                 {"[leader]", "nav_config", "nope.ini"}},
        BadInput{"nav_bad_mrpt_config",
                 "[scenario]\nfollowers = f\n[f]\n[leader]\ndriver = "
                 "reactive_nav\nnav_waypoints_m = 1 0\nnav_config "
                 "= " FORMSIM_SOURCE_DIR "/tests/data/bad_nav.ini\n",
                 "",
                 {"bad_nav.ini", "MRPT"}},
        BadInput{"unfinished_continuation",
                 "[scenario]\nfollowers = f \\\n",
                 "",
                 {"continued", "file ends"}},
        BadInput{"burger_mass",
                 "[scenario]\nfollowers = f\n[f]\n[burger]\nmass_kg = 0.05\n",
                 "",
                 {"[burger]", "mass_kg"}},
        BadInput{"link_blackout_syntax",
                 "[scenario]\nfollowers = f\n[f]\n[link]\n"
                 "blackouts = 10:2, 30\n",
                 "",
                 {"[link]", "blackouts", "'10:2, 30'", "start_s:duration_s",
                  "'30' is not"}},
        BadInput{"link_blackout_negative",
                 "[scenario]\nfollowers = f\n[f]\n",
                 "--set link.blackouts=5:-1",
                 {"--set", "[link]", "blackouts", "duration > 0"}},
        BadInput{"link_drop_probability",
                 "[scenario]\nfollowers = f\n[f]\n[link]\n"
                 "drop_probability = 1.5\n",
                 "",
                 {"[link]", "drop_probability", "'1.5'", "[0, 1]"}},
        BadInput{"link_burst_length",
                 "[scenario]\nfollowers = f\n[f]\n",
                 "--set link.burst_mean_length=0.5",
                 {"[link]", "burst_mean_length", "'0.5'", ">= 1"}},
        BadInput{"link_latency",
                 "[scenario]\nfollowers = f\n[f]\n[link]\nlatency_s = -0.1\n",
                 "",
                 {"[link]", "latency_s", "'-0.1'", ">= 0"}},
        BadInput{"link_state_source",
                 "[scenario]\nfollowers = f\n[f]\n[link]\n"
                 "state_source = gps\n",
                 "",
                 {"[link]", "state_source", "'gps'", "odometry"}},
        BadInput{"pose_source",
                 "[scenario]\nfollowers = f\n[f]\npose_source = gps\n",
                 "",
                 {"[f]", "pose_source", "'gps'", "ground_truth"}},
        BadInput{"faults_stall_robot",
                 "[scenario]\nfollowers = f\n[f]\n[faults]\n"
                 "stall_robots = g\nstall_duration_s = 2\n",
                 "",
                 {"[faults]", "stall_robots", "'g'",
                  "listed in [scenario] followers"}},
        BadInput{"faults_slip_on_kinematic",
                 "[scenario]\nfollowers = f\n[f]\n[faults]\n"
                 "slip_robots = f\n",
                 "",
                 {"[faults]", "slip_robots", "'f'", "backend = ode"}},
        BadInput{"faults_radius_error",
                 "[scenario]\nfollowers = f\n[f]\n",
                 "--set faults.wheel_radius_error=0.9",
                 {"[faults]", "wheel_radius_error", "'0.9'", "(-0.5, 0.5)"}},
        BadInput{"faults_slip_mu",
                 "[scenario]\nfollowers = f\nbackend = ode\n[f]\n[faults]\n"
                 "slip_mu = -0.2\n",
                 "",
                 {"[faults]", "slip_mu", "'-0.2'", ">= 0"}}),
    [](const ::testing::TestParamInfo<BadInput>& i) {
      return std::string(i.param.name);
    });

TEST(App, MissingConfigArgumentIsExit2) {
  const AppRun r = runApp("", "noargs");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("CONFIG.ini"), std::string::npos) << r.err;
}

// ------------------------------------------------------ hostile input ----

// Names and paths are data, never code: an output path or a robot name
// that would close a shell or gnuplot quote (formsim-sweep and
// formsim-compare run gnuplot) runs nothing.
TEST(App, OutputPathWithQuotesRunsNoCommandAndKeepsThePlots) {
  const fs::path root = scratch("inject_out");
  fs::create_directories(root);
  const fs::path out = root / "x'; touch PWNED; echo '";
  const AppRun r =
      runApp({kSrc + "/config/seed_matlab_fl.ini", "--quiet", "--out",
              out.string(), "--set", "scenario.duration_s=2", "--set",
              "output.animation=false", "--set", "plots.formats=png pdf svg"},
             "inject_out");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(root / "PWNED"));
  EXPECT_FALSE(fs::exists("PWNED"));
  for (const char* f :
       {"tracking_errors.png", "tracking_errors.pdf", "tracking_errors.svg"})
    EXPECT_TRUE(fs::exists(out / f)) << f << r.err;
}

TEST(App, RobotNameThatWouldEscapeAGnuplotStringIsRejected) {
  const fs::path root = scratch("inject_name");
  fs::create_directories(root);
  const fs::path cfg = root / "c.ini";
  std::ofstream(cfg) << "[scenario]\nfollowers = x';system\"touch PWNED\";#\n"
                        "[x';system\"touch PWNED\";#]\n";
  const AppRun r =
      runApp({cfg.string(), "--quiet", "--out", (root / "out").string()},
             "inject_name");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("[scenario]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("followers"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("a letter, then letters, digits"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(root / "out"));
  EXPECT_FALSE(fs::exists("PWNED"));
}

TEST(App, ScenarioNameOutsideItsCharacterSetIsRejected) {
  const fs::path root = scratch("bad_scenario_name");
  fs::create_directories(root);
  const fs::path cfg = root / "c.ini";
  std::ofstream(cfg) << "[scenario]\nname = caf\xe9\nfollowers = f\n[f]\n";
  const AppRun r =
      runApp({cfg.string(), "--quiet", "--out", (root / "out").string()},
             "bad_scenario_name");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("name"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(root / "out"));
}
