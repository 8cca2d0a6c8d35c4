// Whether bb::Batch's next job runs on all its threads or on the calling
// thread alone.
#pragma once

#include <algorithm>

namespace bb {

// A measured cost model: a second thread gains only when a job's work
// outweighs handing it over and waiting for it. With little work a step (64
// cart-poles: ~10 us) or a loaded machine (the other thread is not scheduled
// at once; each wake-up then costs ~30-100 us) it loses: measured beside one
// thread (bench_batch_threads), 0.44x at N = 64 and 0.79-1.00x at N = 1024.
//
// So both ways are timed, over windows of kWindow consecutive jobs (the same
// mix of a step's jobs): on the calling thread alone, then on all threads,
// a window on all threads ending as soon as it took longer than the one on
// a thread (a probe of a losing way costs about one window). The next jobs
// go the way that was faster (all threads only if clearly faster: kMargin,
// since it also takes a second core): kExploit of them, twice as many each
// time the choice is the same again (up to kExploit << kMaxBackoff), then
// both are timed again, so a change in load or work is followed. Which
// thread steps a copy never changes its results.
class BatchThreadChoice {
 public:
  static constexpr int kWindow = 32;
  static constexpr int kExploit = 32 * kWindow;
  static constexpr int kMaxBackoff = 3;
  static constexpr double kMargin = 0.9;  // all threads: at most 0.9x the time of one

  // Whether the next job runs on all threads.
  bool parallel() const { return phase_ == Phase::TimeParallel || (phase_ == Phase::Exploit && use_parallel_); }
  // Whether the next job is timed (record() then wants its seconds).
  bool timing() const { return phase_ != Phase::Exploit; }

  // After each job: its wall time, if timing() was true for it.
  void record(double seconds) {
    ++jobs_;
    switch (phase_) {
      case Phase::Exploit:
        if (jobs_ >= (kExploit << backoff_)) start(Phase::TimeSerial);
        return;
      case Phase::TimeSerial:
        serial_seconds_ += seconds;
        if (jobs_ >= kWindow) start(Phase::TimeParallel);
        return;
      case Phase::TimeParallel:
        parallel_seconds_ += seconds;
        if (parallel_seconds_ >= kMargin * serial_seconds_) return choose(false);  // cannot win clearly now
        if (jobs_ >= kWindow) choose(true);
        return;
    }
  }

  // The times of the last windows, s (for tests and benchmarks).
  double parallel_seconds() const { return parallel_seconds_; }
  double serial_seconds() const { return serial_seconds_; }

 private:
  enum class Phase { TimeSerial, TimeParallel, Exploit };
  void start(Phase p) {
    phase_ = p;
    jobs_ = 0;
    if (p == Phase::TimeSerial) parallel_seconds_ = serial_seconds_ = 0.0;
  }
  void choose(bool parallel) {
    backoff_ = parallel == use_parallel_ ? std::min(backoff_ + 1, kMaxBackoff) : 0;
    use_parallel_ = parallel;
    start(Phase::Exploit);
  }

  Phase phase_ = Phase::TimeSerial;
  int jobs_ = 0;
  int backoff_ = 0;
  bool use_parallel_ = false;
  double parallel_seconds_ = 0.0;
  double serial_seconds_ = 0.0;
};

}  // namespace bb
