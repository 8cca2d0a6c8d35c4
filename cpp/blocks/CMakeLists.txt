# Built-in C++ blocks: PID, state feedback, low-pass, rate limiter, saturation, gain, sum, sources.
add_library(bb_blocks STATIC
  src/gain.cpp
  src/low_pass.cpp
  src/pid.cpp
  src/rate_limiter.cpp
  src/saturation.cpp
  src/sources.cpp
  src/state_feedback.cpp
  src/state_space.cpp
  src/sum.cpp)
target_include_directories(bb_blocks PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bb_blocks PUBLIC bb_block_api PRIVATE bb_warnings)
