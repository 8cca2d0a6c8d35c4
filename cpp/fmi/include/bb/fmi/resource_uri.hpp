// The FMU's resource location (fmuResourceLocation, FMI 2.0; a URI per
// RFC 3986) as a local path: "file:///tmp/my%20fmu/resources/" ->
// "/tmp/my fmu/resources". Accepts file:///path, file://localhost/path and
// file:/path; percent-escapes are decoded.
#pragma once

#include <string>

namespace bb::fmi {

// Throws std::invalid_argument naming the URI and what is wrong with it
// (not a file URI, another host, a bad percent-escape).
std::string resource_path(const std::string& uri);

}  // namespace bb::fmi
