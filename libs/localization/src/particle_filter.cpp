#include "formsim/localization/particle_filter.h"

#include <mrpt/bayes/CParticleFilter.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/slam/CMonteCarloLocalization2D.h>

#include <cmath>
#include <utility>
#include <vector>

#include "formsim/core/error.h"
#include "formsim/sensors/mrpt_scan.h"
#include "formsim/world/world.h"

namespace formsim::localization {

namespace {
/// Frees every occupied cell whose four neighbours are occupied too, so
/// only the walls' surfaces remain. The likelihood field scores a hit by
/// its distance to the nearest occupied cell: inside a solid wall that is
/// 0 wherever the hit lies, so a pose shifted away from a wall (its hits
/// pushed into the wall) would cost nothing, and estimates drift away from
/// the walls they see by up to a wall's thickness. Against the surfaces a
/// hit inside a wall is scored by its depth.
void keepWallSurfaces(mrpt::maps::COccupancyGridMap2D& g) {
  const auto nx = static_cast<int>(g.getSizeX());
  const auto ny = static_cast<int>(g.getSizeY());
  const auto occ = [&g, nx, ny](int i, int j) {
    if (i < 0 || j < 0 || i >= nx || j >= ny) return true;
    return g.getCell(i, j) < 0.5f;
  };
  std::vector<std::pair<int, int>> inner;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (occ(i, j) && occ(i - 1, j) && occ(i + 1, j) && occ(i, j - 1) &&
          occ(i, j + 1))
        inner.emplace_back(i, j);
  for (const auto& [i, j] : inner) g.setCell(i, j, 0.984f);
}
}  // namespace

std::shared_ptr<mrpt::maps::COccupancyGridMap2D> likelihoodMap(
    const world::OccupancyWorld& w, const LocalizationParams& p,
    const sensors::LaserParams& laser) {
  auto map = std::make_shared<mrpt::maps::COccupancyGridMap2D>(w.grid());
  keepWallSurfaces(*map);
  // Set after the copy: a grid carries its own options (a .gridmap file's
  // replace whatever was set before loading).
  auto& o = map->likelihoodOptions;
  o.likelihoodMethod = mrpt::maps::COccupancyGridMap2D::lmLikelihoodField_Thrun;
  o.LF_stdHit = static_cast<float>(p.sigma_hit_m);
  o.LF_zHit = static_cast<float>(p.z_hit);
  o.LF_zRandom = static_cast<float>(1.0 - p.z_hit);
  o.LF_maxRange = static_cast<float>(laser.range_max_m);
  o.LF_decimation = static_cast<std::uint32_t>(p.beam_decimation);
  o.LF_maxCorrsDistance = static_cast<float>(p.max_corr_distance_m);
  o.LF_useSquareDist = false;
  o.enableLikelihoodCache = true;
  return map;
}

struct ParticleFilter::Impl {
  LocalizationParams p;
  sensors::LaserParams laser;
  std::shared_ptr<mrpt::maps::COccupancyGridMap2D> map;
  mrpt::slam::CMonteCarloLocalization2D pdf;
  mrpt::bayes::CParticleFilter pf;
  mrpt::obs::CActionRobotMovement2D::TMotionModelOptions motion;
  Rng rng;
  explicit Impl(Rng r) : rng(r) {}
};

ParticleFilter::ParticleFilter(
    const LocalizationParams& p,
    std::shared_ptr<mrpt::maps::COccupancyGridMap2D> map,
    const sensors::LaserParams& laser, const Pose2& guess,
    const Pose2& odometry, Rng rng)
    : impl_(std::make_unique<Impl>(rng)),
      mean_(guess),
      odometry_at_mean_(odometry) {
  Impl& m = *impl_;
  m.p = p;
  m.laser = laser;
  m.map = std::move(map);
  FORMSIM_CHECK(m.map != nullptr, "a particle filter needs a map");
  m.pdf.options.metricMap = m.map;
  auto& kld = m.pdf.options.KLD_params;
  kld.KLD_binSize_XY = p.kld_bin_xy_m;
  kld.KLD_binSize_PHI = p.kld_bin_theta_rad;
  kld.KLD_delta = p.kld_delta;
  kld.KLD_epsilon = p.kld_epsilon;
  kld.KLD_minSampleSize = static_cast<unsigned>(p.min_particles);
  kld.KLD_maxSampleSize = static_cast<unsigned>(p.max_particles);
  auto& o = m.pf.m_options;
  o.PF_algorithm = mrpt::bayes::CParticleFilter::pfStandardProposal;
  o.adaptiveSampleSize = true;
  o.resamplingMethod =
      mrpt::bayes::CParticleFilter::prMultinomial;  // KLD needs it
  o.BETA = 0.5;
  m.motion.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
  m.motion.gaussianModel.a1 = p.motion_std_xy_per_m;
  m.motion.gaussianModel.a2 = 0.0;
  m.motion.gaussianModel.a3 = 0.0;
  m.motion.gaussianModel.a4 = p.motion_std_theta_per_rad;
  m.motion.gaussianModel.minStdXY = p.motion_std_xy_m;
  m.motion.gaussianModel.minStdPHI = p.motion_std_theta_rad;
  // The initial particles, from the robot's own stream.
  const auto n = static_cast<std::size_t>(p.initial_particles);
  m.pdf.m_particles.resize(n);
  for (auto& part : m.pdf.m_particles) {
    part.d.x = m.rng.normal(guess.x, p.init_std_xy_m);
    part.d.y = m.rng.normal(guess.y, p.init_std_xy_m);
    part.d.phi = wrapToPi(m.rng.normal(guess.theta, p.init_std_theta_rad));
    part.log_w = 0.0;
  }
  summarise();
  mean_ = guess;  // the guess itself until the first update
}

ParticleFilter::~ParticleFilter() = default;
ParticleFilter::ParticleFilter(ParticleFilter&&) noexcept = default;
ParticleFilter& ParticleFilter::operator=(ParticleFilter&&) noexcept = default;

std::size_t ParticleFilter::particles() const {
  return impl_->pdf.m_particles.size();
}

Pose2 ParticleFilter::poseNow(const Pose2& odometry) const {
  return compose(mean_, relative(odometry_at_mean_, odometry));
}

bool ParticleFilter::update(const sensors::LaserScan& scan,
                            const Pose2& odometry) {
  Impl& m = *impl_;
  const Pose2 inc = relative(odometry_at_mean_, odometry);
  if (updates_ > 0 && std::hypot(inc.x, inc.y) < m.p.update_min_travel_m &&
      std::abs(inc.theta) < m.p.update_min_turn_rad)
    return false;
  mrpt::obs::CActionRobotMovement2D move;
  move.computeFromOdometry(mrpt::poses::CPose2D(inc.x, inc.y, inc.theta),
                           m.motion);
  mrpt::obs::CActionCollection actions;
  actions.insert(move);
  // A new observation each time: MRPT caches an observation's points (the
  // likelihood field reads them), so a reused one would keep its first scan.
  auto obs = std::make_shared<mrpt::obs::CObservation2DRangeScan>();
  sensors::fillMrptScan(scan, m.laser, *obs);
  mrpt::obs::CSensoryFrame sf;
  sf.insert(obs);
  mrpt::random::getRandomGenerator() = mrpt::random::CRandomGenerator(
      static_cast<std::uint32_t>(m.rng.nextU64() >> 32));
  m.pf.executeOn(m.pdf, &actions, &sf);
  odometry_at_mean_ = odometry;
  ++updates_;
  summarise();
  return true;
}

void ParticleFilter::summarise() {
  const auto [cov, mean] = impl_->pdf.getCovarianceAndMean();
  mean_ = {mean.x(), mean.y(), mean.phi()};
  // The larger axis of the xy covariance.
  const double a = cov(0, 0), b = cov(1, 1), c = cov(0, 1);
  const double half = 0.5 * (a + b);
  const double d = std::sqrt(std::max(0.0, 0.25 * (a - b) * (a - b) + c * c));
  spread_xy_ = std::sqrt(std::max(0.0, half + d));
  spread_th_ = std::sqrt(std::max(0.0, cov(2, 2)));
}

}  // namespace formsim::localization
