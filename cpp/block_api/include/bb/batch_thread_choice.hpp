// Whether bb::Batch's next job runs on all its threads or on the calling
// thread alone.
#pragma once

#include <cstddef>

namespace bb {

// A measured cost model: a second thread gains only when a job's work
// outweighs handing it over and waiting for it. With little work a step (64
// cart-poles: ~10 us) or a loaded machine (the other thread is not scheduled
// at once; each wake-up then costs ~30-100 us) it loses: measured beside one
// thread (bench_batch_threads), 0.44x at N = 64 and 0.79-1.00x at N = 1024.
//
// So both ways are timed, over windows of kWindow consecutive jobs (the same
// mix of a step's jobs): on all threads, then on the calling thread alone;
// the next kExploit jobs go the way that was faster (all threads only if
// clearly faster: kMargin, since it also takes a second core), then both are
// timed again, so a change in load or work is followed. At most 2 windows in
// 2 + kExploit / kWindow run the slower way. Which thread steps a copy never
// changes its results.
class BatchThreadChoice {
 public:
  static constexpr int kWindow = 32;
  static constexpr int kExploit = 32 * kWindow;
  static constexpr double kMargin = 0.9;  // all threads: at most 0.9x the time of one

  // Whether the next job runs on all threads.
  bool parallel() const { return phase_ == Phase::TimeParallel || (phase_ == Phase::Exploit && use_parallel_); }
  // Whether the next job is timed (record() then wants its seconds).
  bool timing() const { return phase_ != Phase::Exploit; }

  // After each job: its wall time, if timing() was true for it.
  void record(double seconds) {
    if (phase_ == Phase::Exploit) {
      if (++jobs_ >= kExploit) start(Phase::TimeParallel);
      return;
    }
    (phase_ == Phase::TimeParallel ? parallel_seconds_ : serial_seconds_) += seconds;
    if (++jobs_ < kWindow) return;
    if (phase_ == Phase::TimeParallel) {
      start(Phase::TimeSerial);
    } else {
      use_parallel_ = parallel_seconds_ < kMargin * serial_seconds_;
      start(Phase::Exploit);
    }
  }

  // The times of the last windows, s (for tests and benchmarks).
  double parallel_seconds() const { return parallel_seconds_; }
  double serial_seconds() const { return serial_seconds_; }

 private:
  enum class Phase { TimeParallel, TimeSerial, Exploit };
  void start(Phase p) {
    phase_ = p;
    jobs_ = 0;
    if (p == Phase::TimeParallel) parallel_seconds_ = serial_seconds_ = 0.0;
  }

  Phase phase_ = Phase::TimeParallel;
  int jobs_ = 0;
  bool use_parallel_ = true;
  double parallel_seconds_ = 0.0;
  double serial_seconds_ = 0.0;
};

}  // namespace bb
