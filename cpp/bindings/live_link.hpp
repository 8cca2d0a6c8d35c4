// The live link between a running engine and a viewer (blockbridge.view):
// a StepMonitor on the engine's thread that
//   - every `publish_every` steps copies the watched signals (t, then each
//     signal) into a ring the viewer thread reads; single producer, single
//     consumer, no lock: the engine never waits for the viewer;
//   - applies the changes the viewer queued (a tunable parameter, a kick)
//     at a step boundary, and records each with the step and time from which
//     it holds, so the run can be replayed exactly (schedule());
//   - paces the loop to the wall clock at a factor the viewer may change,
//     and pauses, resets or stops the run when asked.
// A run with a link and no changes is bit-identical to one without: nothing
// here writes a signal or a block unless a change was queued or scheduled.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "bb/block_api/block.hpp"
#include "bb/block_api/engine.hpp"
#include "pacing.hpp"
#include "bb/plant_shell/plant_shell.hpp"

namespace bbpy {

// One change of a run: a tunable parameter of `block`, or a kick of a plant.
struct LiveChange {
  enum class Kind { Tune, Kick };
  Kind kind = Kind::Tune;
  std::int64_t step = 0;  // the first step it holds in (applied after step - 1)
  std::shared_ptr<bb::Block> block;
  std::string key;  // the parameter, or the kicked place
  double value = 0.0;  // the parameter's value, or the impulse in N s
  std::array<double, 3> direction{1.0, 0.0, 0.0};  // a kick's, world frame
};

// A watched signal: `width` doubles at `data` (an output buffer or a probe).
struct LiveSource {
  const double* data = nullptr;
  std::size_t width = 0;
};

class LiveLink : public bb::StepMonitor {
 public:
  // `sources` stay valid while the engine lives; `capacity` rows of ring.
  LiveLink(std::vector<LiveSource> sources, std::int64_t publish_every, std::size_t capacity, double dt);

  bool after_step(std::int64_t step, double t) override;
  // Called before a run: rewinds the ring's clock, the schedule and the
  // pacing; keeps what the viewer set (factor, pause).
  void begin_run();

  // -- from the viewer's thread ------------------------------------------
  std::size_t row_width() const { return width_; }
  // The rows published since the last call (at most `capacity`), appended
  // to `out` (row_width() doubles each); returns how many.
  std::size_t read(std::vector<double>& out);
  void queue(LiveChange change);
  // Changes that land together, at the same step boundary (an LQR's gains).
  void queue(std::vector<LiveChange> changes);
  // Replay: changes to apply at their steps (sorted here), this run only.
  void schedule(std::vector<LiveChange> changes);
  void set_realtime(double factor);  // 0: as fast as possible
  double realtime() const { return factor_.load(); }
  void set_paused(bool paused) { paused_.store(paused); }
  bool paused() const { return paused_.load(); }
  void request_reset() { reset_.store(true); }
  void request_stop() { stop_.store(true); }
  // Why the link ended the run ("" if it did not); clears the request.
  std::string take_stop_reason();
  // The changes applied in this run, in order; errors of refused ones.
  std::vector<LiveChange> applied() const;
  std::vector<std::string> take_errors();
  // This run's pacing: late steps, wake-up lateness, the loop's wall time.
  const bb::PacingStats& pacing() const { return pacing_; }

 private:
  using Clock = std::chrono::steady_clock;
  void publish(double t);
  void apply(LiveChange& change);
  void apply_due(std::int64_t next_step, double t_next);
  void pace(double t);
  // A pacing wait's give_up (sleep_until_interruptible): the viewer changed the run meanwhile.
  static bool wait_is_over(const void* self);

  std::vector<LiveSource> sources_;
  std::size_t width_;
  std::int64_t every_;
  std::size_t capacity_;
  double dt_;
  // The ring: row r at ring_[(r % capacity_) * width_]; written_ rows so far.
  std::vector<double> ring_;
  std::atomic<std::uint64_t> written_{0};
  std::uint64_t read_ = 0;  // the viewer's position

  std::mutex queue_mutex_;  // guards queue_ (held for a push or a swap)
  std::vector<LiveChange> queue_;
  std::vector<LiveChange> taking_;  // the engine's side of the swap
  std::atomic<bool> pending_{false};
  std::vector<LiveChange> schedule_;
  std::size_t next_scheduled_ = 0;
  mutable std::mutex applied_mutex_;  // guards applied_ and errors_ (rare: only when a change lands)
  std::vector<LiveChange> applied_;
  std::vector<std::string> errors_;

  std::atomic<double> factor_{0.0};
  std::atomic<bool> paused_{false};
  std::atomic<bool> reset_{false};
  std::atomic<bool> stop_{false};
  // Pacing: simulated t_anchor_ was due at wall_anchor_ at factor anchor_factor_.
  Clock::time_point wall_anchor_;
  double t_anchor_ = 0.0;
  double anchor_factor_ = 0.0;
  bb::PacingStats pacing_;
};

}  // namespace bbpy
