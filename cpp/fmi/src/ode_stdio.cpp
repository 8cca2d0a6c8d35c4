// ODE's stdout/stderr inside the FMU binary.
//
// Debian's libode.a is compiled -fPIE, not -fPIC: its code reaches libc's
// `stdout`/`stderr` variables PC-relative, which a shared object cannot
// resolve against another one (R_X86_64_PC32; every other reference in the
// archive links into a .so). The FMU's build renames those two references in
// a copy of the archive (objcopy --redefine-sym, cpp/fmi/CMakeLists.txt) to
// the variables here, local to the FMU, which take libc's streams when the
// binary is loaded. ODE only prints through them from its message handlers,
// which blockbridge replaces (ode_runtime), i.e. after load.
#include <cstdio>

extern "C" {
// C linkage: the names objcopy gives ODE's references.
__attribute__((visibility("hidden"))) std::FILE* bb_ode_stdout = nullptr;
__attribute__((visibility("hidden"))) std::FILE* bb_ode_stderr = nullptr;
}

namespace {
__attribute__((constructor)) void bind_odes_stdio() {
  bb_ode_stdout = stdout;
  bb_ode_stderr = stderr;
}
}  // namespace
