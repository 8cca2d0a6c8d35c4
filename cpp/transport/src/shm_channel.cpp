#include "bb/transport/shm_channel.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <new>
#include <utility>

#include "bb/block_api/parameter_error.hpp"
#include "bb/transport/errors.hpp"

namespace bb::transport {

static_assert(sizeof(ShmLayout) == 1216, "the documented segment layout");
static_assert(offsetof(ShmLayout, state) == 12 && offsetof(ShmLayout, plant_pid) == 20, "layout");
static_assert(offsetof(ShmLayout, sensor_count) == 24 && offsetof(ShmLayout, actuator_count) == 28, "layout");
static_assert(offsetof(ShmLayout, req_begin) == 64 && offsetof(ShmLayout, req_seq) == 68, "layout");
static_assert(offsetof(ShmLayout, req_waiting) == 72 && offsetof(ShmLayout, req_kind) == 76, "layout");
static_assert(offsetof(ShmLayout, req_flags) == 80 && offsetof(ShmLayout, step) == 88, "layout");
static_assert(offsetof(ShmLayout, t) == 96 && offsetof(ShmLayout, dt) == 112, "layout");
static_assert(offsetof(ShmLayout, rep_seq) == 128 && offsetof(ShmLayout, rep_waiting) == 132, "layout");
static_assert(offsetof(ShmLayout, rep_flags) == 136 && offsetof(ShmLayout, rep_period) == 144, "layout");
static_assert(offsetof(ShmLayout, sensors) == 192 && offsetof(ShmLayout, actuators) == 704, "layout");

namespace {
ShmLayout* map_segment(int fd, const std::string& name) {
  void* p = ::mmap(nullptr, sizeof(ShmLayout), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  const int error = errno;
  ::close(fd);
  if (p == MAP_FAILED) throw TransportError(errno_message("shared memory '" + name + "': mmap", error));
  return static_cast<ShmLayout*>(p);
}

bool plant_alive(const void* context) {
  const ShmLayout& s = *static_cast<const ShmLayout*>(context);
  const std::int32_t pid = s.plant_pid.load(std::memory_order_relaxed);
  return pid == 0 || process_alive(pid);
}

bool controller_alive(const void* context) {
  const ShmLayout& s = *static_cast<const ShmLayout*>(context);
  return s.state.load(std::memory_order_acquire) == kShmReady && process_alive(s.controller_pid);
}
}  // namespace

bool process_alive(std::int32_t pid) {
  if (pid <= 0 || (::kill(pid, 0) != 0 && errno != EPERM)) return false;
  // A process that exited but was not reaped yet (a zombie) still answers
  // kill(); /proc says what it is: "PID (comm) STATE ...".
  // Plain syscalls, not stdio: this runs between sleep slices of a wait,
  // and fopen would allocate (the hot path allocates nothing).
  char path[32];
  std::snprintf(path, sizeof path, "/proc/%d/stat", static_cast<int>(pid));
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return true;
  char line[512] = {};
  const ssize_t n = ::read(fd, line, sizeof line - 1);
  ::close(fd);
  const char* close_paren = n > 0 ? std::strrchr(line, ')') : nullptr;
  if (close_paren == nullptr || close_paren[1] == '\0') return true;
  const char state = close_paren[2];
  return state != 'Z' && state != 'X';
}

std::string shm_name(const std::string& name, const std::string& owner, const std::string& parameter) {
  const std::string bare = !name.empty() && name[0] == '/' ? name.substr(1) : name;
  bool ok = !bare.empty() && bare.size() <= 200;
  for (char c : bare) {
    const bool allowed = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                         c == '_' || c == '-';
    ok = ok && allowed;
  }
  if (!ok || bare == "." || bare == "..") {
    throw ParameterError(owner, parameter,
                         "'" + name + "' is not a shared-memory name: 1..200 characters of A-Z a-z 0-9 . _ -");
  }
  return "/" + bare;
}

ShmSegment ShmSegment::create(const std::string& name, const Shape& shape) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    const int fd = ::shm_open(name.c_str(), O_CREAT | O_EXCL | O_RDWR | O_CLOEXEC, 0600);
    if (fd < 0 && errno == EEXIST && attempt == 0) {
      // A leftover of a controller that died is replaced; a live one, or a
      // segment that is not ours, is an error (open() says which).
      const std::optional<ShmSegment> old = open_if_exists(name);
      const ShmLayout* s = old ? &old->layout() : nullptr;
      if (s != nullptr && s->state.load() == kShmReady && process_alive(s->controller_pid)) {
        throw TransportError("shared memory '" + name + "' is in use by controller process " +
                             std::to_string(s->controller_pid));
      }
      ::shm_unlink(name.c_str());
      continue;
    }
    if (fd < 0) throw TransportError(errno_message("shared memory '" + name + "': shm_open (create)", errno));
    if (::ftruncate(fd, sizeof(ShmLayout)) != 0) {
      const int error = errno;
      ::close(fd);
      ::shm_unlink(name.c_str());
      throw TransportError(errno_message("shared memory '" + name + "': ftruncate", error));
    }
    ShmLayout* s = new (map_segment(fd, name)) ShmLayout{};  // zero-filled by ftruncate; value-initialized anyway
    s->magic = kShmMagic;
    s->version = kShmVersion;
    s->size = sizeof(ShmLayout);
    s->controller_pid = static_cast<std::int32_t>(::getpid());
    s->sensor_count = static_cast<std::uint32_t>(shape.sensors);
    s->actuator_count = static_cast<std::uint32_t>(shape.actuators);
    s->state.store(kShmReady, std::memory_order_release);
    return ShmSegment(name, s, true);
  }
  throw TransportError("shared memory '" + name + "': could not create it");
}

ShmSegment ShmSegment::open(const std::string& name) {
  std::optional<ShmSegment> seg = open_if_exists(name);
  if (!seg) throw TransportError(errno_message("shared memory '" + name + "': shm_open", ENOENT));
  return std::move(*seg);
}

std::optional<ShmSegment> ShmSegment::open_if_exists(const std::string& name) {
  const int fd = ::shm_open(name.c_str(), O_RDWR | O_CLOEXEC, 0);
  if (fd < 0 && errno == ENOENT) return std::nullopt;
  if (fd < 0) throw TransportError(errno_message("shared memory '" + name + "': shm_open", errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int error = errno;
    ::close(fd);
    throw TransportError(errno_message("shared memory '" + name + "': fstat", error));
  }
  // Whoever can write the segment can forge the controller's replies: only
  // one this user made, private to it, is trusted.
  const uid_t me = ::geteuid();
  if (st.st_uid != me || (st.st_mode & 077) != 0) {
    ::close(fd);
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    const std::string why = st.st_uid != me ? "it belongs to uid " + std::to_string(st.st_uid) +
                                                  ", not to this process's uid " + std::to_string(me)
                                            : std::string("its mode is ") + mode + ", so other users may open it";
    throw TransportError("shared memory '" + name + "' is refused: " + why +
                         " (a blockbridge controller makes it mode 0600, owned by the user that runs it)");
  }
  if (st.st_size == 0) {  // its controller is still creating it
    ::close(fd);
    return std::nullopt;
  }
  // Another version first: its size differs too, and the version says what is wrong.
  std::uint32_t head[2] = {0, 0};
  if (st.st_size >= static_cast<off_t>(sizeof head) && ::pread(fd, head, sizeof head, 0) == sizeof head &&
      head[0] == kShmMagic && head[1] != kShmVersion) {
    ::close(fd);
    throw TransportError("shared memory '" + name + "' is a blockbridge segment of version " +
                         std::to_string(head[1]) + "; this end speaks version " + std::to_string(kShmVersion) +
                         ": update blockbridge at both ends");
  }
  if (st.st_size != static_cast<off_t>(sizeof(ShmLayout))) {
    ::close(fd);
    throw TransportError("shared memory '" + name + "' is not a blockbridge segment (size " +
                         std::to_string(st.st_size) + ", expected " + std::to_string(sizeof(ShmLayout)) + ")");
  }
  ShmSegment seg(name, map_segment(fd, name), false);
  const ShmLayout& s = seg.layout();
  if (s.magic == 0) return std::nullopt;  // sized, not yet written
  if (s.magic != kShmMagic || s.version != kShmVersion) {
    throw TransportError("shared memory '" + name + "' is not a blockbridge segment of version " +
                         std::to_string(kShmVersion));
  }
  return std::optional<ShmSegment>(std::move(seg));
}

ShmSegment::ShmSegment(ShmSegment&& other) noexcept
    : name_(std::move(other.name_)), layout_(std::exchange(other.layout_, nullptr)), owner_(other.owner_) {}

ShmSegment& ShmSegment::operator=(ShmSegment&& other) noexcept {
  if (this != &other) {
    release();
    name_ = std::move(other.name_);
    layout_ = std::exchange(other.layout_, nullptr);
    owner_ = other.owner_;
  }
  return *this;
}

ShmSegment::~ShmSegment() { release(); }

void ShmSegment::release() {
  if (layout_ == nullptr) return;
  ::munmap(layout_, sizeof(ShmLayout));
  layout_ = nullptr;
  if (owner_) ::shm_unlink(name_.c_str());
}

// -- plant ------------------------------------------------------------------

ShmPlantEnd::ShmPlantEnd(ShmSegment segment) : segment_(std::move(segment)) {
  ShmLayout& s = segment_.layout();
  const std::int32_t me = static_cast<std::int32_t>(::getpid());
  std::int32_t other = s.plant_pid.load();
  if (other != 0 && other != me && process_alive(other)) {
    throw TransportError("shared memory '" + segment_.name() + "' already has a plant attached (process " +
                         std::to_string(other) + ")");
  }
  s.plant_pid.store(me);
  last_ = s.req_seq.load(std::memory_order_acquire);
  last_reply_ = s.rep_seq.load(std::memory_order_acquire);
}

ShmPlantEnd::~ShmPlantEnd() {
  ShmLayout& s = segment_.layout();
  std::int32_t me = static_cast<std::int32_t>(::getpid());
  s.plant_pid.compare_exchange_strong(me, 0);
}

std::uint32_t ShmPlantEnd::post(const Request& r) {
  ShmLayout& s = segment_.layout();
  const std::uint32_t n = last_ + 1;
  s.req_begin.store(n, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  s.req_kind = static_cast<std::uint32_t>(r.kind);
  s.req_flags = r.flags;
  s.step = r.step;
  s.t = r.t;
  s.period = r.period;
  s.dt = r.dt;
  for (std::size_t i = 0; i < r.shape.sensors; ++i) s.sensors[i] = r.sensors[i];
  store_and_wake(s.req_seq, n, s.req_waiting);
  last_ = n;
  return n;
}

ShmPlantEnd::Wait ShmPlantEnd::wait_reply(std::uint32_t n, Clock::time_point deadline, std::int64_t spin_ns,
                                          Reply& out, TransportCounters& counters) {
  ShmLayout& s = segment_.layout();
  // Any reply other than n's is to an earlier request, which has timed out
  // (the controller answers in order): late. Counted once, when first seen.
  auto look = [&](std::uint32_t seen) {
    if (seen != n && seen != last_reply_) {
      if (static_cast<std::int32_t>(n - seen) > 0) {
        ++counters.late;
      } else {
        ++counters.out_of_order;
      }
    }
    last_reply_ = seen;
  };
  std::uint32_t seen = s.rep_seq.load(std::memory_order_acquire);
  look(seen);
  if (seen != n && s.state.load(std::memory_order_acquire) != kShmReady) return Wait::ControllerGone;
  while (seen != n) {
    const WaitStatus w = wait_for_change(s.rep_seq, seen, s.rep_waiting, deadline, spin_ns, controller_alive, &s);
    if (w == WaitStatus::Timeout) return Wait::Timeout;
    if (w == WaitStatus::PeerGone) return Wait::ControllerGone;
    if (w == WaitStatus::Interrupted) return Wait::Interrupted;
    seen = s.rep_seq.load(std::memory_order_acquire);
    look(seen);
  }
  out.flags = static_cast<std::uint8_t>(s.rep_flags);
  out.seq = n;
  out.period = s.rep_period;
  out.shape = shape();
  for (std::size_t i = 0; i < out.shape.actuators; ++i) out.actuators[i] = s.actuators[i];
  return Wait::Reply;
}

// -- controller -------------------------------------------------------------

Shape ShmPlantEnd::shape() const {
  const ShmLayout& s = segment_.layout();
  return Shape{s.sensor_count, s.actuator_count};
}

ShmControllerEnd::ShmControllerEnd(const std::string& name, const Shape& shape)
    : segment_(ShmSegment::create(name, shape)), shape_(shape) {
  last_ = segment_.layout().req_seq.load();
}

ShmControllerEnd::~ShmControllerEnd() {
  ShmLayout& s = segment_.layout();
  s.state.store(kShmClosed, std::memory_order_seq_cst);
  futex_wake(&s.rep_seq);
}

ShmControllerEnd::Wait ShmControllerEnd::wait_request(Clock::time_point deadline, std::int64_t spin_ns, Request& out,
                                                      std::uint32_t& n) {
  ShmLayout& s = segment_.layout();
  for (;;) {
    const WaitStatus w = wait_for_change(s.req_seq, last_, s.req_waiting, deadline, spin_ns, plant_alive, &s);
    if (w == WaitStatus::Timeout) return Wait::Timeout;
    if (w == WaitStatus::PeerGone) return Wait::PlantGone;
    if (w == WaitStatus::Interrupted) return Wait::Interrupted;
    const std::uint32_t seq = s.req_seq.load(std::memory_order_acquire);
    out.kind = s.req_kind == static_cast<std::uint32_t>(MessageKind::Bye) ? MessageKind::Bye : MessageKind::Step;
    out.flags = static_cast<std::uint8_t>(s.req_flags);
    out.seq = seq;
    out.step = s.step;
    out.t = s.t;
    out.period = s.period;
    out.dt = s.dt;
    out.shape = shape_;
    for (std::size_t i = 0; i < shape_.sensors; ++i) out.sensors[i] = s.sensors[i];
    std::atomic_thread_fence(std::memory_order_acquire);
    if (s.req_begin.load(std::memory_order_relaxed) != seq) continue;  // overwritten while copied: take the newer one
    n = seq;
    last_ = seq;
    return Wait::Request;
  }
}

void ShmControllerEnd::reply(std::uint32_t n, const Reply& r) {
  ShmLayout& s = segment_.layout();
  s.rep_flags = r.flags;
  s.rep_period = r.period;
  for (std::size_t i = 0; i < shape_.actuators; ++i) s.actuators[i] = r.actuators[i];
  store_and_wake(s.rep_seq, n, s.rep_waiting);
}

}  // namespace bb::transport
