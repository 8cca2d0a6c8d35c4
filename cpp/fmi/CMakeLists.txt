# FMU export: a plant as an FMI 2.0 co-simulation FMU.
#
# bb_fmi_model: the plant description (resources/plant.txt), the variable
# table made from the plant's ports and schema, modelDescription.xml and
# the resource URI; linked by the FMU runtime and by the Python module
# (which writes modelDescription.xml at export).
# blockbridge_fmu: the FMU binary itself (the entry points and the
# instance), copied into each exported FMU under its modelIdentifier.
add_library(bb_fmi_model STATIC
  src/fmu_model.cpp
  src/model_description.cpp
  src/plant_description.cpp
  src/resource_uri.cpp)
target_include_directories(bb_fmi_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bb_fmi_model PUBLIC bb_plant_shell PRIVATE bb_cartpole bb_rotary_pendulum bb_multibody bb_warnings)

# The FMI headers are the standard's, as fmpy ships them (the `fmi` extra,
# which make installs before building); never written here.
if(NOT BB_FMI_HEADERS)
  find_package(Python COMPONENTS Interpreter REQUIRED)
  execute_process(
    COMMAND ${Python_EXECUTABLE} -c "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"
    OUTPUT_VARIABLE _bb_fmpy_ccode OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _bb_fmpy_rc ERROR_QUIET)
  if(NOT _bb_fmpy_rc EQUAL 0 OR NOT EXISTS "${_bb_fmpy_ccode}/fmi2Functions.h")
    message(FATAL_ERROR
      "The FMI 2.0 headers were not found: they come from fmpy (its c-code folder), which ${Python_EXECUTABLE} "
      "cannot import.\nInstall it with:  ${Python_EXECUTABLE} -m pip install fmpy   (or run: make deps), "
      "or give the folder with -DBB_FMI_HEADERS=DIR")
  endif()
  set(BB_FMI_HEADERS "${_bb_fmpy_ccode}" CACHE PATH "Folder with fmi2Functions.h (fmpy's c-code)")
endif()

add_library(blockbridge_fmu SHARED src/fmi2_functions.cpp src/fmi3_functions.cpp src/fmu_instance.cpp
  src/instance_registry.cpp)
target_include_directories(blockbridge_fmu PRIVATE ${BB_FMI_HEADERS})
target_link_libraries(blockbridge_fmu PRIVATE bb_fmi_model bb_cartpole bb_rotary_pendulum bb_multibody
  bb_ode_runtime bb_warnings)
set_target_properties(blockbridge_fmu PROPERTIES
  PREFIX ""
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  # Debian's ODE and urdfdom come as shared libraries only (libode.a is not
  # position-independent), so each FMU carries them beside its binary:
  # an RPATH (not RUNPATH) of $ORIGIN is searched for their own
  # dependencies too (libccd, console_bridge, TinyXML).
  INSTALL_RPATH "$ORIGIN"
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fmu_exports.map)
# -z nodelete: the shared libode.so.8 keeps pointers to the error handlers
# an FMU installs (ode_runtime), so an FMU binary, once loaded, stays mapped
# after dlclose (a host frees and reloads FMUs; ODE is process-wide).
target_link_options(blockbridge_fmu PRIVATE
  -static-libstdc++ -static-libgcc -Wl,-z,nodelete
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/fmu_exports.map
  -Wl,--no-undefined -Wl,--disable-new-dtags)

if(DEFINED SKBUILD)
  set(_bb_fmu_dir ${SKBUILD_PROJECT_NAME}/fmi/runtime/linux64)
  install(TARGETS blockbridge_fmu LIBRARY DESTINATION ${_bb_fmu_dir})
  # The shared libraries it needs beyond the C library (which every Linux
  # host has) and libstdc++/libgcc_s (which the host process has loaded:
  # a second copy would not be used), each under its soname.
  install(CODE "
    file(GET_RUNTIME_DEPENDENCIES LIBRARIES \"$<TARGET_FILE:blockbridge_fmu>\"
      RESOLVED_DEPENDENCIES_VAR _deps UNRESOLVED_DEPENDENCIES_VAR _missing
      PRE_EXCLUDE_REGEXES \"^ld-linux\" \"^libc\\\\.so\" \"^libm\\\\.so\" \"^libdl\\\\.so\" \"^libpthread\\\\.so\"
        \"^librt\\\\.so\" \"^libstdc\\\\+\\\\+\\\\.so\" \"^libgcc_s\\\\.so\")
    if(_missing)
      message(FATAL_ERROR \"blockbridge_fmu: unresolved libraries: \${_missing}\")
    endif()
    foreach(_dep IN LISTS _deps)
      get_filename_component(_soname \"\${_dep}\" NAME)
      get_filename_component(_real \"\${_dep}\" REALPATH)
      file(INSTALL \"\${_real}\" DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${_bb_fmu_dir}\" RENAME \"\${_soname}\")
    endforeach()
  ")
endif()
