// Scoped flush-to-zero / denormals-are-zero for the calling thread.
#pragma once

namespace bb {

class ScopedFlushDenormals {
 public:
  explicit ScopedFlushDenormals(bool enable = true);
  ~ScopedFlushDenormals();
  ScopedFlushDenormals(const ScopedFlushDenormals&) = delete;
  ScopedFlushDenormals& operator=(const ScopedFlushDenormals&) = delete;

 private:
  bool active_;
  unsigned long long saved_ = 0;
};

}  // namespace bb
