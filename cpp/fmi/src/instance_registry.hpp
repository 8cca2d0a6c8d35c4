// The set of live FMU instances, for the FMI 2.0 and 3.0 entry points alike.
//
// The one process-wide object of the FMU binary: FMI leaves a call on a
// freed (or never created) instance undefined, and only a registry can tell
// it apart from a live one without reading freed memory. It holds no
// simulation state; each instance has its own plant and ODE world.
#pragma once

#include <memory>

#include "fmu_instance.hpp"

namespace bb::fmi {

// Takes ownership; the pointer is the FMI instance handle.
FmuInstance* register_instance(std::unique_ptr<FmuInstance> instance);
// The live instance behind a handle; nullptr for NULL, freed or foreign.
FmuInstance* live_instance(const void* handle);
// Deletes a live instance; does nothing for NULL, freed or foreign.
void free_instance(const void* handle);

}  // namespace bb::fmi
