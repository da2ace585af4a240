#include "observer_thread.h"

#include <utility>

namespace formsim::run::detail {

namespace {
/// dst = *src if src is set (reusing dst's storage); whether it was.
template <class T>
bool copyIf(const std::vector<T>* src, std::vector<T>& dst) {
  if (!src) return false;
  dst.assign(src->begin(), src->end());
  return true;
}
}  // namespace

ObserverThread::ObserverThread(std::vector<sim::Observer*> targets)
    : targets_(std::move(targets)),
      open_(std::make_unique<Batch>()),
      worker_([this] { work(); }) {}

ObserverThread::~ObserverThread() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    done_ = true;
    full_.clear();
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void ObserverThread::rethrowIfFailed() {
  if (!failed_.load(std::memory_order_acquire)) return;
  std::lock_guard<std::mutex> lock(mu_);
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

void ObserverThread::onTick(const sim::TickView& v) {
  rethrowIfFailed();
  Batch& b = *open_;
  if (b.ticks.size() <= b.n) b.ticks.emplace_back();
  Tick& t = b.ticks[b.n++];
  t.t_s = v.t_s;
  t.has_poses = copyIf(v.poses, t.poses);
  t.has_twists = copyIf(v.twists, t.twists);
  t.has_odometry = copyIf(v.odometry, t.odometry);
  t.has_followers = copyIf(v.followers, t.followers);
  t.has_scans = copyIf(v.scans, t.scans);
  t.has_odometry_state = copyIf(v.odometry_state, t.odometry_state);
  t.has_estimates = copyIf(v.estimates, t.estimates);
  t.has_gyro = copyIf(v.gyro_rate, t.gyro_rate);
  copyIf(v.gyro_yaw, t.gyro_yaw);
  if (b.n < kBatchTicks) return;
  std::unique_ptr<Batch> next;
  {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [this] { return full_.size() < kMaxBatches || failed_; });
    if (!spare_.empty()) {
      next = std::move(spare_.front());
      spare_.pop_front();
    }
  }
  hand(std::move(open_));
  open_ = next ? std::move(next) : std::make_unique<Batch>();
}

void ObserverThread::hand(std::unique_ptr<Batch> b) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    full_.push_back(std::move(b));
  }
  cv_.notify_all();
}

void ObserverThread::drain() {
  if (open_ && open_->n > 0) hand(std::move(open_));
  {
    std::lock_guard<std::mutex> lock(mu_);
    done_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

void ObserverThread::work() {
  for (;;) {
    std::unique_ptr<Batch> b;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return !full_.empty() || done_; });
      if (full_.empty()) return;  // done, and nothing left
      b = std::move(full_.front());
      full_.pop_front();
    }
    cv_.notify_all();  // room for the simulation thread
    try {
      for (std::size_t i = 0; i < b->n; ++i) {
        const Tick& t = b->ticks[i];
        sim::TickView v;
        v.t_s = t.t_s;
        v.poses = t.has_poses ? &t.poses : nullptr;
        v.twists = t.has_twists ? &t.twists : nullptr;
        v.odometry = t.has_odometry ? &t.odometry : nullptr;
        v.followers = t.has_followers ? &t.followers : nullptr;
        v.scans = t.has_scans ? &t.scans : nullptr;
        v.odometry_state = t.has_odometry_state ? &t.odometry_state : nullptr;
        v.estimates = t.has_estimates ? &t.estimates : nullptr;
        v.gyro_rate = t.has_gyro ? &t.gyro_rate : nullptr;
        v.gyro_yaw = t.has_gyro ? &t.gyro_yaw : nullptr;
        for (sim::Observer* o : targets_) o->onTick(v);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu_);
      error_ = std::current_exception();
      failed_.store(true, std::memory_order_release);
      full_.clear();
      done_ = true;
      cv_.notify_all();
      return;
    }
    b->n = 0;
    std::lock_guard<std::mutex> lock(mu_);
    spare_.push_back(std::move(b));
  }
}

}  // namespace formsim::run::detail
