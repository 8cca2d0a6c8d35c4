# The block contract and the engine. No ODE, no Python.
add_library(bb_block_api STATIC
  src/batch.cpp
  src/batch_log_files.cpp
  src/batch_slot.cpp
  src/block.cpp
  src/block_error.cpp
  src/denormals.cpp
  src/diagram.cpp
  src/engine.cpp
  src/interrupt.cpp
  src/log.cpp
  src/log_csv.cpp
  src/log_npy.cpp
  src/log_sink.cpp
  src/pacer.cpp
  src/parameter_error.cpp
  src/sample_time.cpp)
target_include_directories(bb_block_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bb_block_api PRIVATE bb_warnings)
# bb::Batch steps its copies on std::threads.
find_package(Threads REQUIRED)
target_link_libraries(bb_block_api PUBLIC Threads::Threads)
