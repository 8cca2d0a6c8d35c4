# The rotary inverted pendulum preset (Quanser QUBE-Servo 2): its parameter
# schema, its linear model, its URDF generator, and the plant (the URDF on
# the generic ODE multibody plant, a DC motor on the arm).
add_library(bb_rotary_pendulum STATIC
  src/rotary_pendulum.cpp
  src/rotary_pendulum_params.cpp
  src/rotary_pendulum_model.cpp
  src/rotary_pendulum_urdf.cpp)
target_include_directories(bb_rotary_pendulum PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bb_rotary_pendulum PUBLIC bb_block_api bb_multibody PRIVATE bb_warnings)
