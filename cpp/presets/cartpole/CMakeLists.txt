# The cart-pole preset: its parameters, its spec on the plant shell, its
# URDF (generated from the parameters) and the ODE plant on it, the model
# plants (nonlinear RK4, linear ZOH) and the numerical linearization.
add_library(bb_cartpole STATIC
  src/cartpole.cpp
  src/cartpole_equations.cpp
  src/cartpole_linear_model.cpp
  src/cartpole_linearize.cpp
  src/cartpole_nonlinear_model.cpp
  src/cartpole_params.cpp
  src/cartpole_plant.cpp
  src/cartpole_schema.cpp
  src/cartpole_urdf.cpp)
target_include_directories(bb_cartpole PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bb_cartpole PUBLIC bb_plant_shell bb_ode_runtime PRIVATE bb_multibody bb_warnings)
