// The FMI 2.0 co-simulation entry points: each checks its instance, turns
// its arguments into FmuInstance calls and never lets an exception out.
// These and the fmi3* functions (fmi3_functions.cpp) are the library's
// only exported symbols (fmu_exports.map).
#include <fmi2Functions.h>

#include <cstdarg>
#include <cstring>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>

#include "bb/fmi/fmu_model.hpp"
#include "bb/fmi/plant_description.hpp"
#include "bb/fmi/resource_uri.hpp"
#include "fmu_instance.hpp"
#include "instance_registry.hpp"

namespace {

using bb::fmi::FmuInstance;
using bb::fmi::Status;

fmi2Status to_fmi2(Status s) {
  switch (s) {
    case Status::Ok: return fmi2OK;
    case Status::Warning: return fmi2Warning;
    case Status::Discard: return fmi2Discard;
    case Status::Error: return fmi2Error;
    case Status::Fatal: return fmi2Fatal;
  }
  return fmi2Fatal;
}

// The logger takes a printf format: a literal '%' is written "%%".
std::string as_format(const std::string& message) {
  std::string out;
  for (const char c : message) {
    out += c;
    if (c == '%') out += '%';
  }
  return out;
}

// Runs `body` on a live instance; an unknown instance, or anything thrown,
// is an fmi2Error (logged when there is an instance to log through).
template <class Body>
fmi2Status guarded(fmi2Component c, const char* call, Body body) {
  FmuInstance* instance = bb::fmi::live_instance(c);
  if (instance == nullptr) return fmi2Error;  // NULL, freed or foreign: no logger to report through
  try {
    return to_fmi2(body(*instance));
  } catch (const std::exception& e) {
    return to_fmi2(instance->log(Status::Error, std::string(call) + ": " + e.what()));
  } catch (...) {
    return to_fmi2(instance->log(Status::Fatal, std::string(call) + ": unknown exception"));
  }
}

fmi2Status unsupported(fmi2Component c, const char* call, const char* why) {
  return guarded(c, call, [&](FmuInstance& i) { return i.log(Status::Error, std::string(call) + ": " + why); });
}

// The plants' state (q, qd) does not hold all of ODE's world (the bodies'
// poses drift off the joint constraints within ODE's error reduction), so
// restoring it would not replay a run exactly: canGetAndSetFMUstate is false.
constexpr const char* kNoFmuState =
    "canGetAndSetFMUstate is false: the plant's state (joint positions and rates) does not hold ODE's whole "
    "world, so a restored run would not replay exactly";

}  // namespace

extern "C" {

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t, const fmi2String[]) {
  return guarded(c, "fmi2SetDebugLogging", [&](FmuInstance& i) {
    i.set_logging(loggingOn != fmi2False);
    return Status::Ok;
  });
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                              fmi2Boolean /*visible*/, fmi2Boolean loggingOn) {
  if (functions == nullptr) return nullptr;  // no logger to say why
  const fmi2CallbackLogger logger_fn = functions->logger;
  const fmi2ComponentEnvironment env = functions->componentEnvironment;
  const std::string name = instanceName != nullptr ? instanceName : "";
  bb::fmi::Logger logger = [logger_fn, env, name](Status s, const char* category, const std::string& message) {
    if (logger_fn != nullptr) logger_fn(env, name.c_str(), to_fmi2(s), category, as_format(message).c_str());
  };
  try {
    if (instanceName == nullptr || instanceName[0] == '\0') throw std::invalid_argument("instanceName is empty");
    if (fmuType != fmi2CoSimulation) {
      throw std::invalid_argument("this FMU is for co-simulation only (fmuType = fmi2CoSimulation)");
    }
    if (fmuResourceLocation == nullptr) throw std::invalid_argument("fmuResourceLocation is NULL");
    bb::fmi::PlantDescription d = bb::fmi::read_plant_description(bb::fmi::resource_path(fmuResourceLocation));
    if (fmuGUID == nullptr || d.guid != fmuGUID) {
      throw std::invalid_argument(std::string("fmuGUID '") + (fmuGUID ? fmuGUID : "NULL") +
                                  "' is not this FMU's '" + d.guid + "' (a modelDescription.xml of another export?)");
    }
    auto model = std::make_unique<bb::fmi::FmuModel>(std::move(d));
    return bb::fmi::register_instance(
        std::make_unique<FmuInstance>(name, std::move(model), logger, loggingOn != fmi2False));
  } catch (const std::exception& e) {
    logger(Status::Error, "logStatusError", std::string("fmi2Instantiate: ") + e.what());
  } catch (...) {
    logger(Status::Fatal, "logStatusError", "fmi2Instantiate: unknown exception");
  }
  return nullptr;
}

// NULL, or an instance already freed: nothing to do (and no logger).
void fmi2FreeInstance(fmi2Component c) { bb::fmi::free_instance(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean, fmi2Real, fmi2Real startTime, fmi2Boolean, fmi2Real) {
  return guarded(c, "fmi2SetupExperiment", [&](FmuInstance& i) { return i.setup_experiment(startTime); });
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  return guarded(c, "fmi2EnterInitializationMode", [](FmuInstance& i) { return i.enter_initialization(); });
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  return guarded(c, "fmi2ExitInitializationMode", [](FmuInstance& i) { return i.exit_initialization(); });
}

fmi2Status fmi2Terminate(fmi2Component c) {
  return guarded(c, "fmi2Terminate", [](FmuInstance& i) { return i.terminate(); });
}

fmi2Status fmi2Reset(fmi2Component c) {
  return guarded(c, "fmi2Reset", [](FmuInstance& i) { return i.reset(); });
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
  return guarded(c, "fmi2GetReal", [&](FmuInstance& i) { return i.get_real(vr, nvr, value); });
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
  return guarded(c, "fmi2SetReal", [&](FmuInstance& i) { return i.set_real(vr, nvr, value); });
}

// Every variable is a Real: the other types have no value references.
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference[], size_t nvr, fmi2Integer[]) {
  if (nvr == 0) return guarded(c, "fmi2GetInteger", [](FmuInstance&) { return Status::Ok; });
  return unsupported(c, "fmi2GetInteger", "this FMU has no Integer variables (every variable is a Real)");
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference[], size_t nvr, fmi2Boolean[]) {
  if (nvr == 0) return guarded(c, "fmi2GetBoolean", [](FmuInstance&) { return Status::Ok; });
  return unsupported(c, "fmi2GetBoolean", "this FMU has no Boolean variables (every variable is a Real)");
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[], size_t nvr, fmi2String[]) {
  if (nvr == 0) return guarded(c, "fmi2GetString", [](FmuInstance&) { return Status::Ok; });
  return unsupported(c, "fmi2GetString", "this FMU has no String variables (every variable is a Real)");
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference[], size_t nvr, const fmi2Integer[]) {
  if (nvr == 0) return guarded(c, "fmi2SetInteger", [](FmuInstance&) { return Status::Ok; });
  return unsupported(c, "fmi2SetInteger", "this FMU has no Integer variables (every variable is a Real)");
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference[], size_t nvr, const fmi2Boolean[]) {
  if (nvr == 0) return guarded(c, "fmi2SetBoolean", [](FmuInstance&) { return Status::Ok; });
  return unsupported(c, "fmi2SetBoolean", "this FMU has no Boolean variables (every variable is a Real)");
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[], size_t nvr, const fmi2String[]) {
  if (nvr == 0) return guarded(c, "fmi2SetString", [](FmuInstance&) { return Status::Ok; });
  return unsupported(c, "fmi2SetString", "this FMU has no String variables (every variable is a Real)");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate*) { return unsupported(c, "fmi2GetFMUstate", kNoFmuState); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate) { return unsupported(c, "fmi2SetFMUstate", kNoFmuState); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate*) {
  return unsupported(c, "fmi2FreeFMUstate", kNoFmuState);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate, size_t*) {
  return unsupported(c, "fmi2SerializedFMUstateSize", kNoFmuState);
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate, fmi2Byte[], size_t) {
  return unsupported(c, "fmi2SerializeFMUstate", kNoFmuState);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte[], size_t, fmi2FMUstate*) {
  return unsupported(c, "fmi2DeSerializeFMUstate", kNoFmuState);
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference[], size_t,
                                        const fmi2ValueReference[], size_t, const fmi2Real[], fmi2Real[]) {
  return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t, const fmi2Integer[],
                                       const fmi2Real[]) {
  return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false (inputs are held over a step)");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t, const fmi2Integer[],
                                        fmi2Real[]) {
  return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean /*noSetFMUStatePriorToCurrentPoint*/) {
  return guarded(c, "fmi2DoStep",
                 [&](FmuInstance& i) { return i.do_step(currentCommunicationPoint, communicationStepSize); });
}

fmi2Status fmi2CancelStep(fmi2Component c) {
  return unsupported(c, "fmi2CancelStep", "doStep is synchronous (canRunAsynchronuously is false)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind, fmi2Status*) {
  return unsupported(c, "fmi2GetStatus", "doStep is synchronous: there is no pending status");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
  return guarded(c, "fmi2GetRealStatus", [&](FmuInstance& i) {
    if (s != fmi2LastSuccessfulTime || value == nullptr) {
      return i.log(Status::Discard, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is provided");
    }
    *value = i.time();
    return Status::Ok;
  });
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind, fmi2Integer*) {
  return unsupported(c, "fmi2GetIntegerStatus", "no integer status is provided");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
  return guarded(c, "fmi2GetBooleanStatus", [&](FmuInstance& i) {
    if (s != fmi2Terminated || value == nullptr) {
      return i.log(Status::Discard, "fmi2GetBooleanStatus: only fmi2Terminated is provided");
    }
    *value = fmi2False;  // the plant never ends a simulation by itself
    return Status::Ok;
  });
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind, fmi2String*) {
  return unsupported(c, "fmi2GetStringStatus", "no string status is provided");
}

}  // extern "C"
