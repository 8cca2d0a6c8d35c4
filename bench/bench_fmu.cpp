// The cost of the FMU's fmi2DoStep against the bare ODE step of the same
// plant, in one run, medians of interleaved repeats: a tiny FMI 2.0 master
// that dlopens the FMU binary (as Simulink, OpenModelica or fmpy's C layer
// do), and the cart-pole on ODE stepped in-process, both closed by the same
// LQR over 1 ms steps:
//   (a) bare:  bb::CartPole::step(u), state read back (the floor);
//   (b) FMU:   fmi2GetReal(x, x_dot, phi, phi_dot), fmi2SetReal(force),
//              fmi2DoStep(t, 1 ms): what a master pays per step.
// Final states are printed to show both did the same work (they agree
// exactly: the same plant code and the same ODE).
#include <dlfcn.h>
#include <fmi2FunctionTypes.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "bb/block_api/denormals.hpp"
#include "bb/fmi/fmu_model.hpp"
#include "bb/presets/cartpole/cartpole.hpp"

namespace {
using Clock = std::chrono::steady_clock;
constexpr double kDt = 1e-3;
// The Control Tutorials' LQR (docs/guides/workflow.md: design.lqr(params, Q=[5000, 0, 100, 0], R=1)).
constexpr std::array<double, 4> kK = {-70.71, -37.83, 105.53, 20.92};

double lqr(const double* x) { return -(kK[0] * x[0] + kK[1] * x[1] + kK[2] * x[2] + kK[3] * x[3]); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void logger(fmi2ComponentEnvironment, fmi2String name, fmi2Status status, fmi2String category, fmi2String message,
            ...) {
  std::fprintf(stderr, "[%s] %s (status %d): %s\n", name, category, static_cast<int>(status), message);
}

template <class F>
F symbol(void* lib, const char* name) {
  void* s = dlsym(lib, name);
  if (s == nullptr) {
    std::fprintf(stderr, "bench_fmu: %s is not exported by the FMU binary\n", name);
    std::exit(1);
  }
  return reinterpret_cast<F>(s);
}

struct Fmi2 {
  fmi2InstantiateTYPE* instantiate;
  fmi2FreeInstanceTYPE* free_instance;
  fmi2SetupExperimentTYPE* setup;
  fmi2EnterInitializationModeTYPE* enter;
  fmi2ExitInitializationModeTYPE* exit;
  fmi2SetRealTYPE* set_real;
  fmi2GetRealTYPE* get_real;
  fmi2DoStepTYPE* do_step;
};

void check(fmi2Status s, const char* what) {
  if (s != fmi2OK) {
    std::fprintf(stderr, "bench_fmu: %s returned %d\n", what, static_cast<int>(s));
    std::exit(1);
  }
}
}  // namespace

// bench_fmu [STEPS [bare|fmu]]: STEPS per run (20000), from phi0 = 0.1 rad;
// with a loop named, that loop alone, once (for a profiler: valgrind
// --tool=callgrind; the difference of two lengths is the per-step cost).
int main(int argc, char** argv) {
  const std::int64_t steps = argc > 1 ? std::atoll(argv[1]) : 20000;
  const std::string only = argc > 2 ? argv[2] : "";
  if (!only.empty() && only != "bare" && only != "fmu") {
    std::fprintf(stderr, "bench_fmu: the loop is 'bare' or 'fmu', not '%s'\n", only.c_str());
    return 2;
  }
  const int repeats = only.empty() ? 7 : 1;
  const bb::ScopedFlushDenormals flush;

  // The FMU's resources: a cart-pole at its defaults, as export_fmu writes them.
  char dir[] = "/tmp/bench_fmu_XXXXXX";
  if (mkdtemp(dir) == nullptr) return 1;
  const std::string resources = dir;
  const std::string guid = "{bench-fmu}";
  std::ofstream(resources + "/plant.txt") << "kind = cartpole\nguid = " << guid << "\n";
  const bb::fmi::FmuModel model(bb::fmi::read_plant_description(resources));
  auto vr_of = [&](const std::string& name) {
    for (std::size_t i = 0; i < model.variables().size(); ++i) {
      if (model.variables()[i].name == name) return static_cast<fmi2ValueReference>(i);
    }
    std::fprintf(stderr, "bench_fmu: no variable %s\n", name.c_str());
    std::exit(1);
  };
  const std::array<fmi2ValueReference, 4> outputs = {vr_of("x"), vr_of("x_dot"), vr_of("phi"), vr_of("phi_dot")};
  const fmi2ValueReference force = vr_of("force"), phi0 = vr_of("phi0");

  void* lib = dlopen(BB_FMU_BINARY, RTLD_NOW | RTLD_LOCAL);
  if (lib == nullptr) {
    std::fprintf(stderr, "bench_fmu: %s\n", dlerror());
    return 1;
  }
  const Fmi2 f{symbol<fmi2InstantiateTYPE*>(lib, "fmi2Instantiate"),
               symbol<fmi2FreeInstanceTYPE*>(lib, "fmi2FreeInstance"),
               symbol<fmi2SetupExperimentTYPE*>(lib, "fmi2SetupExperiment"),
               symbol<fmi2EnterInitializationModeTYPE*>(lib, "fmi2EnterInitializationMode"),
               symbol<fmi2ExitInitializationModeTYPE*>(lib, "fmi2ExitInitializationMode"),
               symbol<fmi2SetRealTYPE*>(lib, "fmi2SetReal"),
               symbol<fmi2GetRealTYPE*>(lib, "fmi2GetReal"),
               symbol<fmi2DoStepTYPE*>(lib, "fmi2DoStep")};
  const fmi2CallbackFunctions callbacks{logger, nullptr, nullptr, nullptr, nullptr};
  const std::string uri = "file://" + resources;

  std::vector<double> bare_ns, fmu_ns;
  std::array<double, 4> bare_x{}, fmu_x{};
  for (int r = 0; r < repeats; ++r) {
    if (only != "fmu") {  // (a) the bare plant step
      bb::CartPoleOptions o;
      o.initial.phi = 0.1;
      bb::CartPole plant(o);
      const auto t0 = Clock::now();
      for (std::int64_t k = 0; k < steps; ++k) {
        plant.get_state({bare_x.data(), 4});
        plant.step(lqr(bare_x.data()));
      }
      plant.get_state({bare_x.data(), 4});
      bare_ns.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count() /
                        static_cast<double>(steps));
    }
    if (only != "bare") {  // (b) the same through the FMU binary
      fmi2Component c = f.instantiate("bench", fmi2CoSimulation, guid.c_str(), uri.c_str(), &callbacks, fmi2False,
                                      fmi2False);
      if (c == nullptr) return 1;
      check(f.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
      check(f.enter(c), "fmi2EnterInitializationMode");
      const double start = 0.1;
      check(f.set_real(c, &phi0, 1, &start), "fmi2SetReal(phi0)");
      check(f.exit(c), "fmi2ExitInitializationMode");
      double t = 0.0;
      const auto t0 = Clock::now();
      for (std::int64_t k = 0; k < steps; ++k) {
        f.get_real(c, outputs.data(), 4, fmu_x.data());
        const double u = lqr(fmu_x.data());
        f.set_real(c, &force, 1, &u);
        if (f.do_step(c, t, kDt, fmi2True) != fmi2OK) return 1;
        t = static_cast<double>(k + 1) * kDt;
      }
      f.get_real(c, outputs.data(), 4, fmu_x.data());
      fmu_ns.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count() /
                       static_cast<double>(steps));
      f.free_instance(c);
    }
  }
  dlclose(lib);
  std::remove((resources + "/plant.txt").c_str());
  rmdir(dir);

  if (!only.empty()) {
    const std::vector<double>& ns = only == "bare" ? bare_ns : fmu_ns;
    const std::array<double, 4>& x = only == "bare" ? bare_x : fmu_x;
    std::printf("%s: %.0f ns/step, final phi %.12g\n", only.c_str(), ns[0], x[2]);
    return 0;
  }
  const double bare = median(bare_ns), fmu = median(fmu_ns);
  std::printf("cart-pole on ODE, LQR, 1 ms steps (4 ODE sub-steps each), %lld steps, median of %d:\n",
              static_cast<long long>(steps), repeats);
  std::printf("  bare bb::CartPole::step      %8.0f ns/step\n", bare);
  std::printf("  FMU get/set/fmi2DoStep       %8.0f ns/step   %.3fx the bare step (target <= 1.10x)\n", fmu,
              fmu / bare);
  std::printf("  final state bare (%.12g, %.12g, %.12g, %.12g)\n", bare_x[0], bare_x[1], bare_x[2], bare_x[3]);
  std::printf("  final state FMU  (%.12g, %.12g, %.12g, %.12g)\n", fmu_x[0], fmu_x[1], fmu_x[2], fmu_x[3]);
  return 0;
}
