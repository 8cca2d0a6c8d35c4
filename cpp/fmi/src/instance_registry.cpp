#include "instance_registry.hpp"

#include <mutex>
#include <unordered_set>

namespace bb::fmi {

namespace {

struct Registry {
  std::mutex mutex;
  std::unordered_set<const void*> live;
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

FmuInstance* register_instance(std::unique_ptr<FmuInstance> instance) {
  Registry& r = registry();
  const std::lock_guard<std::mutex> lock(r.mutex);
  r.live.insert(instance.get());
  return instance.release();
}

FmuInstance* live_instance(const void* handle) {
  if (handle == nullptr) return nullptr;
  Registry& r = registry();
  const std::lock_guard<std::mutex> lock(r.mutex);
  return r.live.count(handle) != 0 ? static_cast<FmuInstance*>(const_cast<void*>(handle)) : nullptr;
}

void free_instance(const void* handle) {
  if (handle == nullptr) return;
  Registry& r = registry();
  {
    const std::lock_guard<std::mutex> lock(r.mutex);
    if (r.live.erase(handle) == 0) return;
  }
  delete static_cast<const FmuInstance*>(handle);
}

}  // namespace bb::fmi
