// Reads a URDF (a file or the XML text itself) into a MultibodyModel.
//
// Parsed by urdfdom (Debian's liburdfdom-dev); <transmission> elements, which
// urdfdom skips, and the document order of links and joints (urdfdom keeps
// them in maps by name) are read with TinyXML, which urdfdom parses with.
// Everything that makes the mechanism impossible to simulate is a
// bb::UrdfError whose message names the file (or "<URDF text>"), the link or
// joint, and why: see validate_model() for the checks on the model itself.
#pragma once

#include <cstddef>
#include <string>

#include "bb/multibody/multibody_model.hpp"

namespace bb {

// The largest URDF read, file or text (a robot's URDF is kilobytes; 10^5
// links take ~30 MiB): a file is read from a regular file only, so a device
// (/dev/zero) or a FIFO is refused rather than read until memory runs out.
constexpr std::size_t kMaxUrdfBytes = std::size_t{64} << 20;

// A URDF's text and where it came from (the path, or "<URDF text>").
struct UrdfDocument {
  std::string source;
  std::string xml;
};

// `path_or_xml`: text whose first non-blank character is '<' is URDF XML,
// anything else a file path (a regular file of at most kMaxUrdfBytes).
UrdfDocument read_urdf(const std::string& path_or_xml);

// Polled while a model loads (between its stages, and every few thousand
// links and joints): returning true ends the load with bb::RunInterrupted.
// A Python binding polls Python's signal handlers, so Ctrl-C ends a large
// load.
using LoadInterrupted = bool (*)();

MultibodyModel load_urdf(const UrdfDocument& document, LoadInterrupted interrupted = nullptr);
MultibodyModel load_urdf(const std::string& path_or_xml);

}  // namespace bb
