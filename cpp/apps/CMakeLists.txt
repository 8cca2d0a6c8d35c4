# cartpole_sim: the plant with C++ blocks, no Python.
add_executable(cartpole_sim cartpole_sim/main.cpp cartpole_sim/sim_config.cpp cartpole_sim/summary_sink.cpp
               cartpole_sim/transport_flags.cpp)
target_link_libraries(cartpole_sim PRIVATE bb_cartpole bb_blocks bb_transport CLI11::CLI11 bb_warnings)
# realtime_flag.hpp: the --realtime flag both executables share.
target_include_directories(cartpole_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# urdf_sim: any mechanism from a URDF with C++ blocks, no Python.
add_executable(urdf_sim urdf_sim/main.cpp)
target_link_libraries(urdf_sim PRIVATE bb_multibody bb_blocks CLI11::CLI11 bb_warnings)
target_include_directories(urdf_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(DEFINED SKBUILD)
  install(TARGETS cartpole_sim urdf_sim DESTINATION ${SKBUILD_SCRIPTS_DIR})
else()
  install(TARGETS cartpole_sim urdf_sim DESTINATION bin)
endif()
