# A mechanism from its description (URDF) and its ODE world: the loader,
# the model checks, the bodies a model makes and the generic ODE multibody.
add_library(bb_multibody STATIC
  src/body_layout.cpp
  src/model_checks.cpp
  src/ode_multibody.cpp
  src/urdf_loader.cpp)
target_include_directories(bb_multibody PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/cpp/plant_shell/include)
# Until the shared ODE runtime lands (part "shell"): plant_ode's.
target_include_directories(bb_multibody PRIVATE ${PROJECT_SOURCE_DIR}/cpp/plant_ode/src)
target_link_libraries(bb_multibody PUBLIC bb_block_api PRIVATE bb_plant_ode PkgConfig::ODE PkgConfig::URDFDOM
  PkgConfig::TINYXML bb_warnings)
