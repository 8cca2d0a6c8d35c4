// The FMI 3.0 co-simulation entry points, on the same FmuInstance as FMI
// 2.0's: each checks its instance, turns its arguments into FmuInstance
// calls and never lets an exception out. Every variable is a Float64; the
// independent variable "time" has the value reference after the last
// variable (fmi3_model_description). Model exchange, scheduled execution,
// event mode, clocks and FMU states are not provided: those calls return
// fmi3Error with the reason logged.
#include <fmi3Functions.h>

#include <exception>
#include <memory>
#include <stdexcept>
#include <string>

#include "bb/fmi/fmu_model.hpp"
#include "bb/fmi/plant_description.hpp"
#include "fmu_instance.hpp"
#include "instance_registry.hpp"

namespace {

using bb::fmi::FmuInstance;
using bb::fmi::Status;

fmi3Status to_fmi3(Status s) {
  switch (s) {
    case Status::Ok: return fmi3OK;
    case Status::Warning: return fmi3Warning;
    case Status::Discard: return fmi3Discard;
    case Status::Error: return fmi3Error;
    case Status::Fatal: return fmi3Fatal;
  }
  return fmi3Fatal;
}

template <class Body>
fmi3Status guarded(fmi3Instance c, const char* call, Body body) {
  FmuInstance* instance = bb::fmi::live_instance(c);
  if (instance == nullptr) return fmi3Error;  // NULL, freed or foreign: no logger to report through
  try {
    return to_fmi3(body(*instance));
  } catch (const std::exception& e) {
    return to_fmi3(instance->log(Status::Error, std::string(call) + ": " + e.what()));
  } catch (...) {
    return to_fmi3(instance->log(Status::Fatal, std::string(call) + ": unknown exception"));
  }
}

fmi3Status unsupported(fmi3Instance c, const char* call, const char* why) {
  return guarded(c, call, [&](FmuInstance& i) { return i.log(Status::Error, std::string(call) + ": " + why); });
}

// A get or set of a type this FMU has no variables of: nothing to do for
// no value references, an error otherwise.
fmi3Status no_variables(fmi3Instance c, const char* call, size_t nvr) {
  if (nvr == 0) return guarded(c, call, [](FmuInstance&) { return Status::Ok; });
  return unsupported(c, call, "this FMU's variables are all Float64");
}

fmi3ValueReference time_reference(const FmuInstance& i) {
  return static_cast<fmi3ValueReference>(i.model().variables().size());
}

constexpr const char* kNoFmuState =
    "canGetAndSetFMUState is false: the plant's state (joint positions and rates) does not hold ODE's whole "
    "world, so a restored run would not replay exactly";
constexpr const char* kCoSimulationOnly = "this FMU provides co-simulation only";
constexpr const char* kNoEvents = "this FMU has no events, clocks or event mode";

}  // namespace

// The typed get/set of the types this FMU has none of, one line each.
#define BB_FMI3_NO_GET(Type, Name)                                                                           \
  fmi3Status fmi3Get##Name(fmi3Instance c, const fmi3ValueReference[], size_t nvr, fmi3##Type[], size_t) { \
    return no_variables(c, "fmi3Get" #Name, nvr);                                                          \
  }
#define BB_FMI3_NO_SET(Type, Name)                                                                                 \
  fmi3Status fmi3Set##Name(fmi3Instance c, const fmi3ValueReference[], size_t nvr, const fmi3##Type[], size_t) { \
    return no_variables(c, "fmi3Set" #Name, nvr);                                                                \
  }

extern "C" {

const char* fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t, const fmi3String[]) {
  return guarded(c, "fmi3SetDebugLogging", [&](FmuInstance& i) {
    i.set_logging(loggingOn);
    return Status::Ok;
  });
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean,
                                          fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage) {
  if (logMessage != nullptr) {
    logMessage(env, fmi3Error, "logStatusError",
               (std::string("fmi3InstantiateModelExchange (") + (instanceName ? instanceName : "") +
                "): " + kCoSimulationOnly)
                   .c_str());
  }
  return nullptr;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean /*visible*/, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean /*earlyReturnAllowed*/,
                                         const fmi3ValueReference[], size_t, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback) {
  const std::string name = instanceName != nullptr ? instanceName : "";
  bb::fmi::Logger logger = [logMessage, env, name](Status s, const char* category, const std::string& message) {
    if (logMessage != nullptr) logMessage(env, to_fmi3(s), category, ("[" + name + "] " + message).c_str());
  };
  try {
    if (name.empty()) throw std::invalid_argument("instanceName is empty");
    if (eventModeUsed) throw std::invalid_argument(std::string("eventModeUsed: ") + kNoEvents);
    if (resourcePath == nullptr) throw std::invalid_argument("resourcePath is NULL");
    std::string resources = resourcePath;
    while (resources.size() > 1 && resources.back() == '/') resources.pop_back();
    bb::fmi::PlantDescription d = bb::fmi::read_plant_description(resources);
    if (instantiationToken == nullptr || d.guid != instantiationToken) {
      throw std::invalid_argument(std::string("instantiationToken '") +
                                  (instantiationToken ? instantiationToken : "NULL") + "' is not this FMU's '" +
                                  d.guid + "' (a modelDescription.xml of another export?)");
    }
    auto model = std::make_unique<bb::fmi::FmuModel>(std::move(d));
    return bb::fmi::register_instance(std::make_unique<FmuInstance>(name, std::move(model), logger, loggingOn));
  } catch (const std::exception& e) {
    logger(Status::Error, "logStatusError", std::string("fmi3InstantiateCoSimulation: ") + e.what());
  } catch (...) {
    logger(Status::Fatal, "logStatusError", "fmi3InstantiateCoSimulation: unknown exception");
  }
  return nullptr;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String, fmi3String, fmi3Boolean,
                                               fmi3Boolean, fmi3InstanceEnvironment env,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback,
                                               fmi3LockPreemptionCallback, fmi3UnlockPreemptionCallback) {
  if (logMessage != nullptr) {
    logMessage(env, fmi3Error, "logStatusError",
               (std::string("fmi3InstantiateScheduledExecution (") + (instanceName ? instanceName : "") +
                "): " + kCoSimulationOnly)
                   .c_str());
  }
  return nullptr;
}

// NULL, or an instance already freed: nothing to do (and no logger).
void fmi3FreeInstance(fmi3Instance c) { bb::fmi::free_instance(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean, fmi3Float64, fmi3Float64 startTime, fmi3Boolean,
                                       fmi3Float64) {
  return guarded(c, "fmi3EnterInitializationMode", [&](FmuInstance& i) {
    const Status s = i.setup_experiment(startTime);
    return s == Status::Ok ? i.enter_initialization() : s;
  });
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
  return guarded(c, "fmi3ExitInitializationMode", [](FmuInstance& i) { return i.exit_initialization(); });
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) { return unsupported(c, "fmi3EnterEventMode", kNoEvents); }

fmi3Status fmi3Terminate(fmi3Instance c) {
  return guarded(c, "fmi3Terminate", [](FmuInstance& i) { return i.terminate(); });
}

fmi3Status fmi3Reset(fmi3Instance c) {
  return guarded(c, "fmi3Reset", [](FmuInstance& i) { return i.reset(); });
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
  return guarded(c, "fmi3GetFloat64", [&](FmuInstance& i) {
    if (nValues != nvr) return i.log(Status::Error, "fmi3GetFloat64: nValues != nValueReferences (all scalars)");
    for (size_t k = 0; k < nvr; ++k) {
      if (vr[k] == time_reference(i)) {
        values[k] = i.time();
      } else if (const Status s = i.get_real(&vr[k], 1, &values[k]); s != Status::Ok) {
        return s;
      }
    }
    return Status::Ok;
  });
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
  return guarded(c, "fmi3SetFloat64", [&](FmuInstance& i) {
    if (nValues != nvr) return i.log(Status::Error, "fmi3SetFloat64: nValues != nValueReferences (all scalars)");
    for (size_t k = 0; k < nvr; ++k) {
      if (vr[k] == time_reference(i)) return i.log(Status::Error, "fmi3SetFloat64: 'time' is not set by the host");
    }
    return i.set_real(vr, nvr, values);
  });
}

BB_FMI3_NO_GET(Float32, Float32)
BB_FMI3_NO_GET(Int8, Int8)
BB_FMI3_NO_GET(UInt8, UInt8)
BB_FMI3_NO_GET(Int16, Int16)
BB_FMI3_NO_GET(UInt16, UInt16)
BB_FMI3_NO_GET(Int32, Int32)
BB_FMI3_NO_GET(UInt32, UInt32)
BB_FMI3_NO_GET(Int64, Int64)
BB_FMI3_NO_GET(UInt64, UInt64)
BB_FMI3_NO_GET(Boolean, Boolean)
BB_FMI3_NO_GET(String, String)
BB_FMI3_NO_SET(Float32, Float32)
BB_FMI3_NO_SET(Int8, Int8)
BB_FMI3_NO_SET(UInt8, UInt8)
BB_FMI3_NO_SET(Int16, Int16)
BB_FMI3_NO_SET(UInt16, UInt16)
BB_FMI3_NO_SET(Int32, Int32)
BB_FMI3_NO_SET(UInt32, UInt32)
BB_FMI3_NO_SET(Int64, Int64)
BB_FMI3_NO_SET(UInt64, UInt64)
BB_FMI3_NO_SET(Boolean, Boolean)
BB_FMI3_NO_SET(String, String)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference[], size_t nvr, size_t[], fmi3Binary[], size_t) {
  return no_variables(c, "fmi3GetBinary", nvr);
}
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference[], size_t nvr, const size_t[], const fmi3Binary[],
                         size_t) {
  return no_variables(c, "fmi3SetBinary", nvr);
}
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference[], size_t nvr, fmi3Clock[]) {
  return no_variables(c, "fmi3GetClock", nvr);
}
fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference[], size_t nvr, const fmi3Clock[]) {
  return no_variables(c, "fmi3SetClock", nvr);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference, size_t*) {
  return unsupported(c, "fmi3GetNumberOfVariableDependencies", "the dependencies are in modelDescription.xml");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference, size_t[], fmi3ValueReference[], size_t[],
                                       fmi3DependencyKind[], size_t) {
  return unsupported(c, "fmi3GetVariableDependencies", "the dependencies are in modelDescription.xml");
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState*) { return unsupported(c, "fmi3GetFMUState", kNoFmuState); }
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState) { return unsupported(c, "fmi3SetFMUState", kNoFmuState); }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState*) { return unsupported(c, "fmi3FreeFMUState", kNoFmuState); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState, size_t*) {
  return unsupported(c, "fmi3SerializedFMUStateSize", kNoFmuState);
}
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState, fmi3Byte[], size_t) {
  return unsupported(c, "fmi3SerializeFMUState", kNoFmuState);
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte[], size_t, fmi3FMUState*) {
  return unsupported(c, "fmi3DeserializeFMUState", kNoFmuState);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference[], size_t, const fmi3ValueReference[],
                                        size_t, const fmi3Float64[], size_t, fmi3Float64[], size_t) {
  return unsupported(c, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives is false");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference[], size_t, const fmi3ValueReference[],
                                    size_t, const fmi3Float64[], size_t, fmi3Float64[], size_t) {
  return unsupported(c, "fmi3GetAdjointDerivative", "providesAdjointDerivatives is false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) {
  return unsupported(c, "fmi3EnterConfigurationMode", "this FMU has no structural parameters");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
  return unsupported(c, "fmi3ExitConfigurationMode", "this FMU has no structural parameters");
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference[], size_t, fmi3Float64[],
                                  fmi3IntervalQualifier[]) {
  return unsupported(c, "fmi3GetIntervalDecimal", kNoEvents);
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference[], size_t, fmi3UInt64[], fmi3UInt64[],
                                   fmi3IntervalQualifier[]) {
  return unsupported(c, "fmi3GetIntervalFraction", kNoEvents);
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference[], size_t, fmi3Float64[]) {
  return unsupported(c, "fmi3GetShiftDecimal", kNoEvents);
}
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference[], size_t, fmi3UInt64[], fmi3UInt64[]) {
  return unsupported(c, "fmi3GetShiftFraction", kNoEvents);
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference[], size_t, const fmi3Float64[]) {
  return unsupported(c, "fmi3SetIntervalDecimal", kNoEvents);
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference[], size_t, const fmi3UInt64[],
                                   const fmi3UInt64[]) {
  return unsupported(c, "fmi3SetIntervalFraction", kNoEvents);
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference[], size_t, const fmi3Float64[]) {
  return unsupported(c, "fmi3SetShiftDecimal", kNoEvents);
}
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference[], size_t, const fmi3UInt64[],
                                const fmi3UInt64[]) {
  return unsupported(c, "fmi3SetShiftFraction", kNoEvents);
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
  return unsupported(c, "fmi3EvaluateDiscreteStates", kNoEvents);
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean*, fmi3Boolean*, fmi3Boolean*, fmi3Boolean*,
                                    fmi3Boolean*, fmi3Float64*) {
  return unsupported(c, "fmi3UpdateDiscreteStates", kNoEvents);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
  return unsupported(c, "fmi3EnterContinuousTimeMode", kCoSimulationOnly);
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean, fmi3Boolean*, fmi3Boolean*) {
  return unsupported(c, "fmi3CompletedIntegratorStep", kCoSimulationOnly);
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64) { return unsupported(c, "fmi3SetTime", kCoSimulationOnly); }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64[], size_t) {
  return unsupported(c, "fmi3SetContinuousStates", kCoSimulationOnly);
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64[], size_t) {
  return unsupported(c, "fmi3GetContinuousStateDerivatives", kCoSimulationOnly);
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64[], size_t) {
  return unsupported(c, "fmi3GetEventIndicators", kCoSimulationOnly);
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64[], size_t) {
  return unsupported(c, "fmi3GetContinuousStates", kCoSimulationOnly);
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64[], size_t) {
  return unsupported(c, "fmi3GetNominalsOfContinuousStates", kCoSimulationOnly);
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t*) {
  return unsupported(c, "fmi3GetNumberOfEventIndicators", kCoSimulationOnly);
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t*) {
  return unsupported(c, "fmi3GetNumberOfContinuousStates", kCoSimulationOnly);
}

// Without event mode the instance is in step mode from exitInitializationMode on.
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return unsupported(c, "fmi3EnterStepMode", kNoEvents); }

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference[], size_t, const fmi3Int32[],
                                    fmi3Float64[], size_t) {
  return unsupported(c, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean, fmi3Boolean* eventHandlingNeeded, fmi3Boolean* terminateSimulation,
                      fmi3Boolean* earlyReturn, fmi3Float64* lastSuccessfulTime) {
  return guarded(c, "fmi3DoStep", [&](FmuInstance& i) {
    const Status s = i.do_step(currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded != nullptr) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != nullptr) *terminateSimulation = fmi3False;  // the plant never ends a run itself
    if (earlyReturn != nullptr) *earlyReturn = fmi3False;
    if (lastSuccessfulTime != nullptr) *lastSuccessfulTime = i.time();
    return s;
  });
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference, fmi3Float64) {
  return unsupported(c, "fmi3ActivateModelPartition", kCoSimulationOnly);
}

}  // extern "C"
