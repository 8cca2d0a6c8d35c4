/* A hand-written module following blockbridge.codegen's contract: state feedback
 * with an integral of the pole angle, u = -(k . s) - ki * z, z += T * phi. */
#ifndef PI_FB_H
#define PI_FB_H

typedef double pi_fb_real_t;
#define PI_FB_NUM_INPUTS 4
#define PI_FB_NUM_OUTPUTS 1
#define PI_FB_SAMPLE_TIME 0.002

typedef struct {
  pi_fb_real_t k[4];
  pi_fb_real_t ki;
  pi_fb_real_t period;
} pi_fb_params_t;

typedef struct {
  const pi_fb_params_t *params;
  pi_fb_real_t z;
} pi_fb_state_t;

extern const pi_fb_params_t pi_fb_params;

void pi_fb_init(pi_fb_state_t *state, const pi_fb_params_t *params);
void pi_fb_reset(pi_fb_state_t *state);
void pi_fb_step(pi_fb_state_t *state, const pi_fb_real_t *inputs, pi_fb_real_t *outputs);
void pi_fb_output(const pi_fb_state_t *state, const pi_fb_real_t *inputs, pi_fb_real_t *outputs);
void pi_fb_update(pi_fb_state_t *state, const pi_fb_real_t *inputs);

#endif
