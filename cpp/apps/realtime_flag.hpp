// --realtime FACTOR for the executables: the bounds and the message of
// `blockbridge run --realtime` (bb/block_api/pacer.hpp holds the bounds).
#pragma once

#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "bb/block_api/pacer.hpp"

namespace bb::app {

// Adds --realtime to `app`: `factor` stays 0 (unpaced) unless given; given,
// it must be a number within [kRealtimeMin, kRealtimeMax] (a usage error
// naming the flag otherwise).
inline CLI::Option* add_realtime_flag(CLI::App& app, double& factor) {
  const CLI::Validator in_range(
      [](std::string& text) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return "'" + text + "' is not a number";
        if (realtime_factor_in_range(v)) return std::string();
        char msg[128];
        std::snprintf(msg, sizeof msg, "%g is not a factor between %g and %g (simulated s per wall s)", v,
                      kRealtimeMin, kRealtimeMax);
        return std::string(msg);
      },
      "FACTOR");
  return app
      .add_option("--realtime", factor,
                  "pace to the wall clock: simulated s per wall s (1 = real time); Ctrl-C ends the run, keeping its "
                  "output")
      ->check(in_range);
}

}  // namespace bb::app
