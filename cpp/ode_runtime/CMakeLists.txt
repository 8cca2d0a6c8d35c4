# ODE's process-wide and per-thread set-up and the error its handlers raise:
# shared by every plant on ODE (the cart-pole preset, the multibody plant).
add_library(bb_ode_runtime STATIC src/ode_runtime.cpp)
target_include_directories(bb_ode_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bb_ode_runtime PRIVATE PkgConfig::ODE bb_warnings)
