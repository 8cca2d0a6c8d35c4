#include "live_link.hpp"

#include <algorithm>
#include <exception>

#include "bb/block_api/interrupt.hpp"
#include "bb/block_api/parameter_error.hpp"

namespace bbpy {

namespace {
std::size_t total_width(const std::vector<LiveSource>& sources) {
  std::size_t width = 1;  // t
  for (const LiveSource& s : sources) width += s.width;
  return width;
}
}  // namespace

LiveLink::LiveLink(std::vector<LiveSource> sources, std::int64_t publish_every, std::size_t capacity, double dt)
    : sources_(std::move(sources)), width_(total_width(sources_)), every_(publish_every), capacity_(capacity), dt_(dt) {
  if (every_ < 1) throw bb::ParameterError("LiveLink", "publish_every", static_cast<double>(every_), "steps >= 1");
  if (capacity_ < 2) throw bb::ParameterError("LiveLink", "capacity", static_cast<double>(capacity_), "rows >= 2");
  ring_.assign(capacity_ * width_, 0.0);
  queue_.reserve(64);
  taking_.reserve(64);
}

void LiveLink::begin_run() {
  next_scheduled_ = 0;
  {
    const std::lock_guard<std::mutex> lock(applied_mutex_);
    applied_.clear();
  }
  reset_.store(false);
  stop_.store(false);
  pacing_.reset();
  wall_anchor_ = Clock::now();
  t_anchor_ = 0.0;
  anchor_factor_ = factor_.load();
}

void LiveLink::set_realtime(double factor) {
  bb::check_realtime_factor("viewer", factor);
  factor_.store(factor);
}

bool LiveLink::after_step(std::int64_t step, double t) {
  if (step % every_ == 0) publish(t);
  // Changes land between this step and the next: they hold from step + 1.
  apply_due(step + 1, t + dt_);
  while (paused_.load(std::memory_order_relaxed) && !stop_.load() && !reset_.load()) {
    if (!sleep_until_interruptible(Clock::now() + std::chrono::milliseconds(5))) break;  // Ctrl-C while paused
    apply_due(step + 1, t + dt_);  // tune while paused
    anchor_factor_ = -1.0;  // re-anchor the pacing on resume
  }
  if (!bb::interrupt_requested()) pace(t);
  return stop_.load(std::memory_order_relaxed) || reset_.load(std::memory_order_relaxed) || bb::interrupt_requested();
}

bool LiveLink::wait_is_over(const void* self) {
  // The viewer stopped, reset, paused or re-paced the run: the wait it was
  // in no longer holds (a new factor re-anchors at the next step).
  const auto& link = *static_cast<const LiveLink*>(self);
  return link.stop_.load(std::memory_order_relaxed) || link.reset_.load(std::memory_order_relaxed) ||
         link.paused_.load(std::memory_order_relaxed) ||
         link.factor_.load(std::memory_order_relaxed) != link.anchor_factor_;
}

void LiveLink::publish(double t) {
  const std::uint64_t row = written_.load(std::memory_order_relaxed);
  double* out = &ring_[(row % capacity_) * width_];
  *out++ = t;
  for (const LiveSource& s : sources_) out = std::copy(s.data, s.data + s.width, out);
  written_.store(row + 1, std::memory_order_release);
}

std::size_t LiveLink::read(std::vector<double>& out) {
  const std::uint64_t end = written_.load(std::memory_order_acquire);
  std::uint64_t begin = std::max(read_, end > capacity_ ? end - capacity_ : 0);
  const std::size_t old_size = out.size();
  for (std::uint64_t r = begin; r < end; ++r) {
    const double* row = &ring_[(r % capacity_) * width_];
    out.insert(out.end(), row, row + width_);
  }
  // Rows the engine overwrote while they were copied are dropped: keep
  // those at least a whole ring behind what it has written since.
  const std::uint64_t now = written_.load(std::memory_order_acquire);
  const std::uint64_t safe = now + 1 > capacity_ ? now + 1 - capacity_ : 0;
  if (safe > begin) {
    const std::uint64_t drop = std::min(safe, end) - begin;
    out.erase(out.begin() + static_cast<std::ptrdiff_t>(old_size),
              out.begin() + static_cast<std::ptrdiff_t>(old_size + drop * width_));
    begin += drop;
  }
  read_ = end;
  return static_cast<std::size_t>(end - begin);
}

void LiveLink::queue(LiveChange change) {
  const std::lock_guard<std::mutex> lock(queue_mutex_);
  queue_.push_back(std::move(change));
  pending_.store(true, std::memory_order_release);
}

void LiveLink::queue(std::vector<LiveChange> changes) {
  const std::lock_guard<std::mutex> lock(queue_mutex_);
  for (LiveChange& change : changes) queue_.push_back(std::move(change));
  pending_.store(true, std::memory_order_release);
}

void LiveLink::schedule(std::vector<LiveChange> changes) {
  std::stable_sort(changes.begin(), changes.end(),
                   [](const LiveChange& a, const LiveChange& b) { return a.step < b.step; });
  schedule_ = std::move(changes);
  next_scheduled_ = 0;
}

void LiveLink::apply(LiveChange& change) {
  try {
    if (change.kind == LiveChange::Kind::Tune) {
      change.block->tune(change.key, change.value);
    } else {
      auto* plant = dynamic_cast<bb::PlantShell*>(change.block.get());
      if (plant == nullptr) throw bb::ParameterError(change.block->name(), "kick", "only a plant can be kicked");
      plant->kick(change.key, change.value, change.direction);
    }
    const std::lock_guard<std::mutex> lock(applied_mutex_);
    applied_.push_back(change);
  } catch (const std::exception& e) {
    const std::lock_guard<std::mutex> lock(applied_mutex_);
    errors_.emplace_back(e.what());
  }
}

void LiveLink::apply_due(std::int64_t next_step, double /*t_next*/) {
  while (next_scheduled_ < schedule_.size() && schedule_[next_scheduled_].step <= next_step) {
    LiveChange change = schedule_[next_scheduled_++];
    change.step = next_step;
    apply(change);
  }
  if (!pending_.load(std::memory_order_acquire)) return;
  {
    // Held by the viewer only for a push_back: if it is busy, the changes
    // land one step later rather than the engine waiting.
    std::unique_lock<std::mutex> lock(queue_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    taking_.swap(queue_);
    pending_.store(false, std::memory_order_relaxed);
  }
  for (LiveChange& change : taking_) {
    change.step = next_step;
    apply(change);
  }
  taking_.clear();
}

void LiveLink::pace(double t) {
  const double factor = factor_.load(std::memory_order_relaxed);
  if (!(factor > 0.0)) {
    anchor_factor_ = factor;
    return;
  }
  const Clock::time_point now = Clock::now();
  if (factor != anchor_factor_) {  // the viewer changed the factor (or resumed): pace from here
    wall_anchor_ = now;
    t_anchor_ = t;
    anchor_factor_ = factor;
  }
  const auto deadline =
      wall_anchor_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>((t + dt_ - t_anchor_) / factor));
  pacing_.pace(now, deadline, t + dt_, [this](Clock::time_point d) { return sleep_until_interruptible(d, wait_is_over, this); });
}

std::string LiveLink::take_stop_reason() {
  if (reset_.exchange(false)) return "reset from the viewer";
  if (stop_.exchange(false)) return "stopped from the viewer";
  return "";
}

std::vector<LiveChange> LiveLink::applied() const {
  const std::lock_guard<std::mutex> lock(applied_mutex_);
  return applied_;
}

std::vector<std::string> LiveLink::take_errors() {
  const std::lock_guard<std::mutex> lock(applied_mutex_);
  std::vector<std::string> out;
  out.swap(errors_);
  return out;
}

}  // namespace bbpy
