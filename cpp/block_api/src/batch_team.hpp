// bb::Batch's threads (private to batch.cpp).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "bb/block_api/batch.hpp"
#include "bb/block_api/batch_thread_choice.hpp"
#include "bb/block_api/denormals.hpp"

namespace bb {

// `threads` workers, the calling thread being worker 0: run(job) calls
// job(w) on each and returns when all returned. A job is passed by pointer
// (no std::function): a step allocates nothing.
//
// Between jobs a thread spins for up to kSpin before it sleeps on a
// condition variable. A batch hands off every step, and sleeping each time
// cost more than the ~30 us a wake-up takes on a virtual machine: measured
// here (bench_batch_threads, 64 to 1024 cart-poles), 2 threads were 0.5-1.3x
// as fast as 1 with the condition variable alone, 1.15-1.8x with the spin.
// A batch paused for longer (a Gymnasium loop between steps) sleeps. The
// calling thread never waits for a worker that has not started its share:
// it runs that share itself. Where the workers lose even so (little work a
// step, or a loaded machine), the calling thread runs every share itself
// without handing any over: BatchThreadChoice.
class Batch::Team {
 public:
  Team(std::size_t threads, bool flush) : flush_(flush), shares_(new Share[threads]) {
    for (std::size_t w = 1; w < threads; ++w) workers_.emplace_back([this, w] { work(w); });
  }
  ~Team() {
    quit_.store(true);
    wake_sleepers();
    for (std::thread& t : workers_) t.join();
  }
  Team(const Team&) = delete;
  Team& operator=(const Team&) = delete;

  // Runs job(w) for every w: on the workers, or on the calling thread alone
  // where that was measured to be faster (BatchThreadChoice).
  template <class Job>
  void run(const Job& job) {
    if (workers_.empty()) {
      job(std::size_t{0});
      return;
    }
    const bool timing = choice_.timing();
    const auto started = timing ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
    if (choice_.parallel()) {
      run_on_workers(job);
    } else {
      job(std::size_t{0});
      // as on a worker, whose floating-point environment this is
      const ScopedFlushDenormals flush(flush_);
      for (std::size_t w = 1; w <= workers_.size(); ++w) job(w);
    }
    choice_.record(timing ? std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() : 0.0);
  }

  const BatchThreadChoice& choice() const { return choice_; }

 private:
  // Each share w >= 1 goes to whichever thread claims it first for this
  // job: its worker, or the calling thread once done with its own share. A
  // worker that is asleep or not scheduled (a loaded machine: the wait for a
  // core can be milliseconds) then delays nothing: its share is run here
  // rather than waited for.
  template <class Job>
  void run_on_workers(const Job& job) {
    call_ = [](const void* j, std::size_t w) { (*static_cast<const Job*>(j))(w); };
    job_ = &job;
    const std::uint64_t g = generation_.fetch_add(1) + 1;  // publishes job_ and call_ to the workers
    wake_sleepers();
    job(std::size_t{0});
    // The first job on the workers is theirs: a worker's first share makes
    // its thread's one-time state (an ODE arena: allocations) then, early,
    // not whenever a share of it first happens not to be taken from it.
    for (std::size_t w = 1; w <= workers_.size() && workers_ran_; ++w) {
      if (claim(w, g)) {
        const ScopedFlushDenormals flush(flush_);  // as on the worker
        job(w);
        shares_[w].done.store(g);
      }
    }
    wait_until(
        [this, g] {
          for (std::size_t w = 1; w <= workers_.size(); ++w) {
            if (shares_[w].done.load() != g) return false;
          }
          return true;
        },
        done_);
    job_ = nullptr;
    workers_ran_ = true;
  }

  // Claims share w of job g: true for the first thread to ask. Every share
  // of job g - 1 was claimed before job g began.
  bool claim(std::size_t w, std::uint64_t g) {
    std::uint64_t previous = g - 1;
    return shares_[w].claimed.compare_exchange_strong(previous, g);
  }

  static constexpr std::chrono::microseconds kSpin{200};

  static void pause() noexcept {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#else
    std::this_thread::yield();
#endif
  }

  // Spins until ready(), for up to kSpin, then sleeps on `cv` until it.
  // A sleeper counts itself under the mutex before its last check, and a
  // waker changes the condition before it reads the count (both
  // sequentially consistent): either the sleeper sees the change, or the
  // waker sees the sleeper and notifies under the mutex.
  template <class Ready>
  void wait_until(const Ready& ready, std::condition_variable& cv) {
    const auto give_up = std::chrono::steady_clock::now() + kSpin;
    for (unsigned i = 1; !ready(); ++i) {
      pause();
      if (i % 64 != 0) continue;
      // On a loaded machine the thread this one waits for may be queued
      // behind it on this core: let it (or another process) run.
      std::this_thread::yield();
      if (std::chrono::steady_clock::now() > give_up) {
        std::unique_lock<std::mutex> lock(mutex_);
        sleepers_.fetch_add(1);
        cv.wait(lock, ready);
        sleepers_.fetch_sub(1);
        return;
      }
    }
  }

  void wake_sleepers() {
    if (sleepers_.load() == 0) return;
    { const std::lock_guard<std::mutex> lock(mutex_); }
    wake_.notify_all();
    done_.notify_all();
  }

  void work(std::size_t w) {
    const ScopedFlushDenormals flush(flush_);
    std::uint64_t seen = 0;
    for (;;) {
      wait_until([&] { return quit_.load() || generation_.load() != seen; }, wake_);
      if (quit_.load()) return;
      seen = generation_.load();
      if (!claim(w, seen)) continue;  // the calling thread ran it
      call_(job_, w);  // the batch's jobs catch everything per copy
      shares_[w].done.store(seen);
      wake_sleepers();
    }
  }

  bool flush_;
  BatchThreadChoice choice_;  // the calling thread's only
  bool workers_ran_ = false;   // every worker has run a share
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;  // workers wait on wake_, the caller on done_
  const void* job_ = nullptr;
  void (*call_)(const void*, std::size_t) = nullptr;
  struct alignas(64) Share {  // a cache line each: two workers never write one line
    std::atomic<std::uint64_t> claimed{0};  // the last job whose share w a thread took
    std::atomic<std::uint64_t> done{0};     // the last job whose share w is done
  };
  std::unique_ptr<Share[]> shares_;           // [w] for w >= 1
  std::atomic<std::uint64_t> generation_{0};  // jobs started
  std::atomic<std::size_t> sleepers_{0};
  std::atomic<bool> quit_{false};
};

}  // namespace bb
