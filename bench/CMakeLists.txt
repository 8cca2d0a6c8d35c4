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
# The rotary pendulum and the double pendulum on a cart, each against the
# bare ODE world of its own URDF.
add_executable(bench_plants bench_plants.cpp)
target_link_libraries(bench_plants PRIVATE bb_rotary_pendulum bb_multibody bb_warnings)
target_compile_definitions(bench_plants PRIVATE
  BB_DOUBLE_PENDULUM_URDF="${PROJECT_SOURCE_DIR}/python/blockbridge/plants/double_pendulum_cart.urdf")
# fmi2DoStep of the FMU binary (dlopened, as a master does) against the
# bare bb::CartPole step it wraps.
add_executable(bench_fmu bench_fmu.cpp)
target_include_directories(bench_fmu PRIVATE ${BB_FMI_HEADERS})
target_link_libraries(bench_fmu PRIVATE bb_fmi_model bb_cartpole bb_block_api ${CMAKE_DL_LIBS} bb_warnings)
target_compile_definitions(bench_fmu PRIVATE BB_FMU_BINARY="$<TARGET_FILE:blockbridge_fmu>")
add_dependencies(bench_fmu blockbridge_fmu)

add_executable(bench_batch_threads bench_batch_threads.cpp)
target_link_libraries(bench_batch_threads PRIVATE bb_cartpole bb_blocks bb_block_api bb_warnings)
