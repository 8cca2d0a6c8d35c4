/* The bare-metal Cortex-M4 image of a generated controller module: what a
 * firmware adds around it (one state, a sample loop), so the linked sizes are
 * the module's flash and RAM plus a minimal runtime. The inputs are volatile so
 * the compiler keeps the whole step; a real firmware calls <name>_step from its
 * sample-time interrupt. BB_PIL_MODULE / BB_PIL_MODULE_UPPER / BB_PIL_HEADER as
 * in pil_main.c. */
#include BB_PIL_HEADER

#define PASTE_(a, b) a##b
#define PASTE(a, b) PASTE_(a, b)
#define MOD(suffix) PASTE(BB_PIL_MODULE, suffix)
#define MOD_UPPER(suffix) PASTE(BB_PIL_MODULE_UPPER, suffix)

typedef MOD(_real_t) real_t;
enum { N_IN = MOD_UPPER(_NUM_INPUTS), N_OUT = MOD_UPPER(_NUM_OUTPUTS) };

volatile real_t bb_inputs[N_IN];
volatile real_t bb_outputs[N_OUT];
static MOD(_state_t) bb_state;

int main(void) {
  real_t in[N_IN], out[N_OUT];
  MOD(_init)(&bb_state, &MOD(_params));
  for (;;) {
    for (int i = 0; i < N_IN; ++i) in[i] = bb_inputs[i];
    MOD(_step)(&bb_state, in, out);
    for (int i = 0; i < N_OUT; ++i) bb_outputs[i] = out[i];
  }
}
