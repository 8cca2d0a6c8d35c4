// What an exported FMU simulates, as its resources/plant.txt states it:
// the plant kind, its period and sub-steps, the URDF (kind "urdf"), the
// actuated joints, parameter values that replace the kind's defaults, and
// the GUID the FMU was exported with. blockbridge.fmi.export_fmu writes the
// file; the FMU runtime and the modelDescription.xml generator read it, so
// both see the same plant.
//
// Format: one "key = value" per line; '#' starts a comment; blank lines
// are skipped. Keys: kind (cartpole | furuta | urdf), dt (s), substeps,
// urdf (a file name in resources/), actuated (space-separated joint
// names; absent: the URDF's <transmission> joints), guid, and
// "param.<name> = <number>" for each parameter whose start value is not
// the kind's default.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace bb::fmi {

struct PlantDescription {
  std::string kind;        // "cartpole", "furuta" or "urdf"
  // Plant period (the FMU's base step, s) and physics steps per period;
  // not given: the kind's defaults (CartPoleOptions, RotaryPendulumOptions,
  // PlantShellOptions).
  std::optional<double> dt;
  std::optional<int> substeps;
  std::string urdf;        // kind "urdf": the URDF file, an absolute path once resolved
  std::optional<std::vector<std::string>> actuated;  // kind "urdf"
  std::map<std::string, double> parameters;  // start values replacing the defaults
  std::string guid;                          // what fmi2Instantiate must be given
};

// Parses the text of plant.txt; `where` names it in errors. Throws
// std::invalid_argument naming the line, the key and what was expected.
PlantDescription parse_plant_description(const std::string& text, const std::string& where);

// Reads <resources>/plant.txt (a regular file of at most 1 MiB) and
// resolves `urdf` against `resources`: it must name a regular file inside
// that folder (after ".." and symbolic links), else std::invalid_argument.
PlantDescription read_plant_description(const std::string& resources);

}  // namespace bb::fmi
