// FMU export's C++ side as seen from Python (blockbridge.fmi): the
// modelDescription.xml of a plant description, made by the same variable
// table the FMU runtime uses, so value references cannot disagree.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>
#include <string>

#include "bb/fmi/fmu_model.hpp"
#include "bb/fmi/model_description.hpp"
#include "bb/fmi/plant_description.hpp"
#include "bind_engine.hpp"

namespace py = pybind11;

namespace bbpy {

void bind_fmi(py::module_& m) {
  m.def(
      "fmi_model_description",
      [](const std::string& resources, int fmi_version, const std::string& model_identifier,
         const std::string& model_name, const std::string& generation_tool, double stop_time) {
        if (fmi_version != 2 && fmi_version != 3) {
          throw std::invalid_argument("fmi_version = " + std::to_string(fmi_version) + ": expected 2 or 3");
        }
        bb::fmi::FmuModel model(bb::fmi::read_plant_description(resources));
        bb::fmi::ModelDescriptionInfo info;
        info.model_identifier = model_identifier;
        info.model_name = model_name;
        info.guid = model.description().guid;
        info.generation_tool = generation_tool;
        info.stop_time = stop_time;
        return fmi_version == 2 ? bb::fmi::fmi2_model_description(model, info)
                                : bb::fmi::fmi3_model_description(model, info);
      },
      py::arg("resources"), py::arg("fmi_version"), py::arg("model_identifier"), py::arg("model_name"), py::arg("generation_tool"),
      py::arg("stop_time"),
      "modelDescription.xml (FMI 2.0 or 3.0 co-simulation) of the plant that `resources`/plant.txt describes: its "
      "outputs, inputs and parameters as the FMU runtime numbers them. Raises ValueError naming what in "
      "plant.txt is wrong, or the plant's own error.");
}

}  // namespace bbpy
