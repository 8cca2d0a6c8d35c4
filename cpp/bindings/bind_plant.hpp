// What the preset plants' bindings take from the generic plant bindings
// (bind_plant.cpp): the conversions of their sensors and disturbances, the
// state and step calls.
#pragma once

#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "bb/plant_shell/disturbance.hpp"
#include "bb/plant_shell/plant_shell.hpp"
#include "bb/plant_shell/plant_signals.hpp"
#include "loose_arg.hpp"

namespace bbpy {

// None or a list of bb.Disturbance; ParameterErrors name `owner` and the item.
std::vector<bb::Disturbance> disturbances_from(const std::string& owner, const pybind11::handle& value);
// None or a dict output name -> bb.Sensor, one per `outputs` (those not
// named are exact); a name that is not an output is a ParameterError
// listing them.
std::vector<bb::SensorModel> sensors_from(const std::string& owner, const pybind11::handle& value,
                                          const std::vector<std::string>& outputs);

// bb.Plant.set_state and .step, for presets that document them in their
// own units: a state of one value per state signal; `u` a number (one
// input) or one per input.
void set_plant_state(bb::PlantShell& plant, Loose<AsFloats> state);
void step_plant(bb::PlantShell& plant, const pybind11::object& u);

}  // namespace bbpy
