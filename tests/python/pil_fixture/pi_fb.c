#include "pi_fb.h"

const pi_fb_params_t pi_fb_params = {{-70.7107, -37.8345, 105.5298, 20.9238}, 15.0, PI_FB_SAMPLE_TIME};

void pi_fb_init(pi_fb_state_t *state, const pi_fb_params_t *params) {
  state->params = params;
  pi_fb_reset(state);
}

void pi_fb_reset(pi_fb_state_t *state) { state->z = 0.0; }

void pi_fb_output(const pi_fb_state_t *state, const pi_fb_real_t *inputs, pi_fb_real_t *outputs) {
  const pi_fb_params_t *p = state->params;
  pi_fb_real_t acc = 0.0;
  for (int i = 0; i < PI_FB_NUM_INPUTS; ++i) acc += p->k[i] * inputs[i];
  outputs[0] = -acc - p->ki * state->z;
}

void pi_fb_update(pi_fb_state_t *state, const pi_fb_real_t *inputs) {
  state->z += state->params->period * inputs[2];
}

void pi_fb_step(pi_fb_state_t *state, const pi_fb_real_t *inputs, pi_fb_real_t *outputs) {
  pi_fb_output(state, inputs, outputs);
  pi_fb_update(state, inputs);
}
