# The plant shell: what every plant shares (ports, sensors, disturbances,
# stop conditions, state get/set), whatever integrates its physics. No ODE.
add_library(bb_plant_shell STATIC src/plant_shell.cpp)
target_include_directories(bb_plant_shell PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bb_plant_shell PUBLIC bb_block_api PRIVATE bb_warnings)
