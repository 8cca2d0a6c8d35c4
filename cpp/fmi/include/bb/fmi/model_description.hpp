// modelDescription.xml of a co-simulation FMU of an FmuModel (FMI 2.0 or
// 3.0),
// made from its variable table: the outputs (the plant's state, initial
// "calculated" from the "<signal>0" parameters), the inputs (start 0),
// the parameters (variability "fixed": set before initialization, from
// the plant's schema with its units and descriptions).
#pragma once

#include <string>

#include "bb/fmi/fmu_model.hpp"

namespace bb::fmi {

// What the generated XML says about itself besides the variables.
struct ModelDescriptionInfo {
  std::string model_identifier;  // the binary's file name without .so
  std::string model_name;        // e.g. "blockbridge cartpole"
  std::string guid;              // "{...}", checked by fmi2Instantiate
  std::string generation_tool;   // e.g. "blockbridge 0.1.0"
  double stop_time = 10.0;       // the default experiment's, s
};

std::string fmi2_model_description(const FmuModel& model, const ModelDescriptionInfo& info);
// FMI 3.0: the same variables as Float64 (value references alike), plus
// the independent variable "time" after them; `info.guid` is the
// instantiationToken.
std::string fmi3_model_description(const FmuModel& model, const ModelDescriptionInfo& info);

}  // namespace bb::fmi
