// Which copies each of bb::Batch's threads steps.
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <vector>

namespace bb {

// Contiguous shares of the copies, one per thread, moved toward equal time.
//
// Halves of equal size are not equal work: copies that stopped are skipped,
// and a thread's copies can cost more to reach (measured: on Python's
// fragmented heap the calling thread's copies, whose step memory ODE
// allocates in the gaps between everything else, took 1.4-1.9x as long as
// the other thread's (bench_batch_threads --fragmented), which ODE serves
// from that thread's own malloc arena;
// the faster thread then waited every step). Each worker times its share;
// every kEvery jobs the shares are resized halfway toward the sizes that
// would have taken equal time. A copy that moves is stepped by another
// thread from then on (its ODE world takes that thread's working memory):
// its results do not depend on which thread steps it.
class BatchShares {
 public:
  BatchShares(std::size_t copies, std::size_t threads)
      : copies_(copies), bounds_(threads + 1), busy_(new Slot[threads]), speed_(threads, 0.0) {
    for (std::size_t w = 0; w <= threads; ++w) bounds_[w] = copies * w / threads;
  }

  std::size_t threads() const { return bounds_.size() - 1; }
  std::size_t begin(std::size_t w) const { return bounds_[w]; }
  std::size_t end(std::size_t w) const { return bounds_[w + 1]; }
  // Worker w spent `seconds` on its share of one job (written by w only).
  void record(std::size_t w, double seconds) { busy_[w].seconds += seconds; }

  // Between jobs, on the calling thread: every kEvery jobs, resizes.
  void after_job() {
    if (++jobs_ < kEvery) return;
    jobs_ = 0;
    const std::size_t t = threads();
    if (t < 2) return;
    double speed_sum = 0.0;  // copies per second, summed
    std::vector<double>& speed = speed_;
    for (std::size_t w = 0; w < t; ++w) {
      const double copies = static_cast<double>(end(w) - begin(w));
      if (copies <= 0.0 || busy_[w].seconds <= 0.0) return reset();
      speed[w] = copies / busy_[w].seconds;
      speed_sum += speed[w];
    }
    std::size_t at = 0;
    for (std::size_t w = 0; w + 1 < t; ++w) {
      const double now = static_cast<double>(end(w) - begin(w));
      const double ideal = static_cast<double>(copies_) * speed[w] / speed_sum;
      const auto size = static_cast<std::size_t>(std::max(1.0, now + 0.5 * (ideal - now) + 0.5));
      // leave at least one copy to each thread after this one
      at = std::min(at + size, copies_ - (t - 1 - w));
      bounds_[w + 1] = at;
    }
    reset();
  }

 private:
  static constexpr int kEvery = 16;
  struct alignas(64) Slot {  // a cache line each: two threads never write one line
    double seconds = 0.0;
  };
  void reset() {
    for (std::size_t w = 0; w < threads(); ++w) busy_[w].seconds = 0.0;
  }

  std::size_t copies_;
  std::vector<std::size_t> bounds_;  // thread w steps copies [bounds_[w], bounds_[w + 1])
  std::unique_ptr<Slot[]> busy_;
  std::vector<double> speed_;  // scratch, sized once
  int jobs_ = 0;
};

}  // namespace bb
