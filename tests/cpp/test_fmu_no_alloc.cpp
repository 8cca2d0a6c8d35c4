// fmi2DoStep (and the get/set a master calls around it) allocates nothing
// per step: the FMU binary dlopened as a master loads it, mallocs counted.
#include <dlfcn.h>
#include <fmi2FunctionTypes.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>

#include "alloc_counter.hpp"

namespace {
void quiet(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...) {}
}  // namespace

TEST(FmuNoAlloc, DoStepGetAndSetAllocateNothing) {
  char dir[] = "/tmp/test_fmu_no_alloc_XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const std::string resources = dir;
  std::ofstream(resources + "/plant.txt") << "kind = furuta\nguid = {t}\n";
  void* lib = dlopen(BB_FMU_BINARY, RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(lib, nullptr) << dlerror();
  auto instantiate = reinterpret_cast<fmi2InstantiateTYPE*>(dlsym(lib, "fmi2Instantiate"));
  auto enter = reinterpret_cast<fmi2EnterInitializationModeTYPE*>(dlsym(lib, "fmi2EnterInitializationMode"));
  auto exit = reinterpret_cast<fmi2ExitInitializationModeTYPE*>(dlsym(lib, "fmi2ExitInitializationMode"));
  auto set_real = reinterpret_cast<fmi2SetRealTYPE*>(dlsym(lib, "fmi2SetReal"));
  auto get_real = reinterpret_cast<fmi2GetRealTYPE*>(dlsym(lib, "fmi2GetReal"));
  auto do_step = reinterpret_cast<fmi2DoStepTYPE*>(dlsym(lib, "fmi2DoStep"));
  auto free_instance = reinterpret_cast<fmi2FreeInstanceTYPE*>(dlsym(lib, "fmi2FreeInstance"));
  const fmi2CallbackFunctions callbacks{quiet, nullptr, nullptr, nullptr, nullptr};
  const std::string uri = "file://" + resources;
  fmi2Component c = instantiate("t", fmi2CoSimulation, "{t}", uri.c_str(), &callbacks, fmi2False, fmi2False);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(enter(c), fmi2OK);
  ASSERT_EQ(exit(c), fmi2OK);
  const std::array<fmi2ValueReference, 4> outputs = {0, 1, 2, 3};
  const fmi2ValueReference voltage = 4;
  std::array<double, 4> x{};
  double t = 0.0;
  auto step = [&](int k) {
    get_real(c, outputs.data(), 4, x.data());
    const double u = 0.5 - 0.1 * x[0];
    set_real(c, &voltage, 1, &u);
    const fmi2Status s = do_step(c, t, 2e-3, fmi2True);  // two base steps per call
    t = (k + 1) * 2e-3;
    return s;
  };
  ASSERT_EQ(step(0), fmi2OK);  // warm-up: ODE's per-thread arena
  t = 2e-3;
  const std::size_t before = bbbench::allocation_count();
  for (int k = 1; k < 500; ++k) ASSERT_EQ(step(k), fmi2OK);
  EXPECT_EQ(bbbench::allocation_count() - before, 0u);
  EXPECT_NE(x[0], 0.0);  // it moved
  free_instance(c);
  dlclose(lib);
  std::remove((resources + "/plant.txt").c_str());
  rmdir(dir);
}
