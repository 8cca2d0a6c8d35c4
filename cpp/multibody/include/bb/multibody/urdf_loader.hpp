// Reads a URDF (a file or the XML text itself) into a MultibodyModel.
//
// Parsed by urdfdom (Debian's liburdfdom-dev); <transmission> elements, which
// urdfdom skips, and the document order of links and joints (urdfdom keeps
// them in maps by name) are read with TinyXML, which urdfdom parses with.
// Everything that makes the mechanism impossible to simulate is a
// bb::UrdfError whose message names the file (or "<URDF text>"), the link or
// joint, and why: see validate_model() for the checks on the model itself.
#pragma once

#include <string>

#include "bb/multibody/multibody_model.hpp"

namespace bb {

// `path_or_xml`: text whose first non-blank character is '<' is URDF XML,
// anything else a file path.
MultibodyModel load_urdf(const std::string& path_or_xml);

}  // namespace bb
