# Benchmarks print figures and ratios to the bare ODE step; they are not tests.
if(BB_SANITIZE)
  return()  # the sanitizers replace malloc; the counter cannot interpose
endif()
add_executable(bench_engine bench_engine.cpp alloc_counter.cpp)
target_link_libraries(bench_engine PRIVATE bb_cartpole bb_blocks bb_warnings)
# The generated cart-pole (multibody world, bb::CartPole) against a bare
# hand-written ODE cart-pole loop, the floor.
add_executable(bench_multibody bench_multibody.cpp alloc_counter.cpp)
target_link_libraries(bench_multibody PRIVATE bb_cartpole bb_multibody bb_ode_runtime PkgConfig::ODE bb_warnings)
