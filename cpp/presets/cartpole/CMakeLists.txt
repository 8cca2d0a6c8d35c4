# The cart-pole preset: its parameters, its spec on the plant shell, the
# hand-written ODE plant (world construction in cartpole_world.cpp), the
# model plants (nonlinear RK4, linear ZOH) and the numerical linearization.
add_library(bb_cartpole STATIC
  src/cartpole.cpp
  src/cartpole_equations.cpp
  src/cartpole_linear_model.cpp
  src/cartpole_linearize.cpp
  src/cartpole_nonlinear_model.cpp
  src/cartpole_params.cpp
  src/cartpole_plant.cpp
  src/cartpole_world.cpp)
target_include_directories(bb_cartpole PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bb_cartpole PUBLIC bb_plant_shell bb_ode_runtime PRIVATE PkgConfig::ODE bb_warnings)
