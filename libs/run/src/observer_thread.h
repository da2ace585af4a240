// formsim run: the outputs' observers fed from a thread of their own.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "formsim/sim/simulation.h"

namespace formsim::run::detail {

/// An observer that hands every tick to `targets` on a second thread: the
/// simulation thread copies the tick (poses, twists, odometry, follower
/// samples: a few hundred bytes; the scans on the ticks that have some) into
/// a batch, the writer thread replays the batches to the targets in order.
/// The targets see the same ticks in the same order as if they observed the
/// simulation directly, so they write the same bytes; on two cores their
/// work (CSV formatting, the rawlogs' serialisation and compression, the
/// maps' scan insertion) no longer adds to the simulation loop.
///
/// Back-pressure: at most kMaxBatches batches wait; the simulation thread
/// blocks if the writers fall that far behind. An exception thrown by a
/// target stops the replay; it is rethrown on the simulation thread by the
/// next onTick() (so it leaves Simulation::run() as before) or by drain().
class ObserverThread final : public sim::Observer {
 public:
  static constexpr std::size_t kBatchTicks = 64;
  static constexpr std::size_t kMaxBatches = 32;

  explicit ObserverThread(std::vector<sim::Observer*> targets);
  /// Stops the thread (what is queued is dropped unless drain() ran).
  ~ObserverThread() override;
  ObserverThread(const ObserverThread&) = delete;
  ObserverThread& operator=(const ObserverThread&) = delete;

  void onTick(const sim::TickView& tick) override;
  /// Hands over the last partial batch, waits until every tick has been
  /// replayed and stops the thread; rethrows a target's exception.
  void drain();

 private:
  /// One tick, owned.
  struct Tick {
    double t_s = 0.0;
    std::vector<Pose2> poses, odometry, estimates;
    std::vector<double> gyro_rate, gyro_yaw;
    std::vector<Twist2> twists;
    std::vector<sim::FollowerSample> followers;
    std::vector<sensors::LaserScan> scans;
    std::vector<sensors::WheelOdometry> odometry_state;
    bool has_poses = false, has_twists = false, has_odometry = false,
         has_followers = false, has_scans = false, has_odometry_state = false,
         has_estimates = false, has_gyro = false;
  };
  struct Batch {
    std::vector<Tick> ticks;
    std::size_t n = 0;
  };
  void work();
  void hand(std::unique_ptr<Batch> b);
  void rethrowIfFailed();

  std::vector<sim::Observer*> targets_;
  std::unique_ptr<Batch> open_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::unique_ptr<Batch>> full_, spare_;
  bool done_ = false;  // no more batches will come
  std::atomic<bool> failed_{false};
  std::exception_ptr error_;
  std::thread worker_;
};

}  // namespace formsim::run::detail
