/* Processor in the loop: a generated controller module (blockbridge.codegen's
 * contract) as the external controller of a Simulation, over the framed UDP
 * lockstep transport. The datagram layout is cpp/transport/include/bb/transport/codec.hpp's
 * (version BB_WIRE_VERSION); blockbridge.pil passes its magic, offsets, kinds and
 * flags as BB_WIRE_* macros taken from that one definition, and names the module
 * with BB_PIL_MODULE (its prefix), BB_PIL_MODULE_UPPER and BB_PIL_HEADER.
 *
 * Per step request: the inputs go to <name>_output, the reply goes back at once,
 * then <name>_update (the engine's order). A first hit, or a request after the
 * run ended (a bye), resets the state. Like blockbridge.transport.serve: a request
 * sent again gets the same reply without a second step, an older one is dropped,
 * and a run belongs to the address that started it until BB_WIRE_SESSION_SILENCE
 * seconds pass without a request.
 *
 * Usage: pil_main --fd N (an already bound UDP socket) | --port P (bind 127.0.0.1:P). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include BB_PIL_HEADER

#define PASTE_(a, b) a##b
#define PASTE(a, b) PASTE_(a, b)
#define MOD(suffix) PASTE(BB_PIL_MODULE, suffix)
#define MOD_UPPER(suffix) PASTE(BB_PIL_MODULE_UPPER, suffix)

typedef MOD(_real_t) real_t;
typedef MOD(_state_t) state_t;
enum { N_IN = MOD_UPPER(_NUM_INPUTS), N_OUT = MOD_UPPER(_NUM_OUTPUTS) };
#define SAMPLE_TIME ((double)MOD_UPPER(_SAMPLE_TIME))

enum {
  REQUEST_SIZE = BB_WIRE_SENSORS_AT + 8 * N_IN,
  REPLY_SIZE = BB_WIRE_ACTUATORS_AT + 8 * N_OUT,
  BUFFER_SIZE = BB_WIRE_MAX_DATAGRAM + 8
};

/* Explicit little-endian bytes, as the codec writes them, whatever the target's order. */
static uint64_t get_le(const uint8_t *p, int bytes) {
  uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
static void put_le(uint8_t *p, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i, v >>= 8) p[i] = (uint8_t)(v & 0xffu);
}
static double get_f64(const uint8_t *p) {
  uint64_t bits = get_le(p, 8);
  double v;
  memcpy(&v, &bits, sizeof v);
  return v;
}
static void put_f64(uint8_t *p, double v) {
  uint64_t bits;
  memcpy(&bits, &v, sizeof bits);
  put_le(p, bits, 8);
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int same_peer(const struct sockaddr_in *a, const struct sockaddr_in *b) {
  return a->sin_addr.s_addr == b->sin_addr.s_addr && a->sin_port == b->sin_port;
}

/* A reply of this side's counts: the plant's decoder names both sides' counts on a mismatch. */
static size_t encode_reply(uint8_t *out, uint8_t flags, uint64_t seq, const double *values) {
  memset(out, 0, REPLY_SIZE);
  put_le(out + BB_WIRE_MAGIC_AT, BB_WIRE_MAGIC, 4);
  put_le(out + BB_WIRE_VERSION_AT, BB_WIRE_VERSION, 2);
  out[BB_WIRE_KIND_AT] = BB_WIRE_KIND_REPLY;
  out[BB_WIRE_FLAGS_AT] = flags;
  put_le(out + BB_WIRE_SEQ_AT, seq, 8);
  put_le(out + BB_WIRE_SENSOR_COUNT_AT, N_IN, 2);
  put_le(out + BB_WIRE_ACTUATOR_COUNT_AT, N_OUT, 2);
  put_f64(out + BB_WIRE_REPLY_PERIOD_AT, SAMPLE_TIME);
  for (int i = 0; i < N_OUT; ++i) put_f64(out + BB_WIRE_ACTUATORS_AT + 8 * i, values[i]);
  return REPLY_SIZE;
}

static int open_socket(int argc, char **argv) {
  if (argc == 3 && strcmp(argv[1], "--fd") == 0) return atoi(argv[2]);
  if (argc == 3 && strcmp(argv[1], "--port") == 0) {
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in at;
    memset(&at, 0, sizeof at);
    at.sin_family = AF_INET;
    at.sin_port = htons((uint16_t)atoi(argv[2]));
    at.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd < 0 || bind(fd, (struct sockaddr *)&at, sizeof at) != 0) {
      perror("pil_main: bind");
      return -1;
    }
    return fd;
  }
  fprintf(stderr, "usage: %s --fd N | --port P\n", argv[0]);
  return -1;
}

int main(int argc, char **argv) {
  int fd = open_socket(argc, argv);
  if (fd < 0) return 2;
  static uint8_t buf[BUFFER_SIZE], reply[BUFFER_SIZE];
  state_t state;
  real_t inputs[N_IN], outputs[N_OUT];
  double values[N_OUT];
  struct sockaddr_in plant;
  memset(&plant, 0, sizeof plant);
  int running = 0;
  uint64_t last_seq = 0;
  size_t reply_size = 0;
  double last_request = 0.0;
  MOD(_init)(&state, &MOD(_params));
  for (;;) {
    struct sockaddr_in from;
    socklen_t from_size = sizeof from;
    ssize_t n = recvfrom(fd, buf, sizeof buf, 0, (struct sockaddr *)&from, &from_size);
    if (n < 0) {
      if (errno == EINTR || errno == ECONNREFUSED) continue; /* ICMP for an earlier reply */
      perror("pil_main: recvfrom");
      return 3;
    }
    if (n < BB_WIRE_HEADER_SIZE || get_le(buf + BB_WIRE_MAGIC_AT, 4) != BB_WIRE_MAGIC ||
        get_le(buf + BB_WIRE_VERSION_AT, 2) != BB_WIRE_VERSION)
      continue;
    uint8_t kind = buf[BB_WIRE_KIND_AT], flags = buf[BB_WIRE_FLAGS_AT];
    uint64_t seq = get_le(buf + BB_WIRE_SEQ_AT, 8);
    int first = (flags & BB_WIRE_FLAG_FIRST_HIT) != 0;
    int theirs = running && same_peer(&from, &plant);
    int foreign = running && !theirs && now_s() - last_request < BB_WIRE_SESSION_SILENCE;
    if (kind == BB_WIRE_KIND_BYE) {
      if (n == BB_WIRE_SENSORS_AT && theirs) running = 0;
      continue;
    }
    if (kind != BB_WIRE_KIND_STEP) continue; /* a probe is not answered */
    if (get_le(buf + BB_WIRE_SENSOR_COUNT_AT, 2) != N_IN || get_le(buf + BB_WIRE_ACTUATOR_COUNT_AT, 2) != N_OUT) {
      if (!foreign) {
        memset(values, 0, sizeof values);
        size_t size = encode_reply(reply, 0, seq, values);
        sendto(fd, reply, size, 0, (struct sockaddr *)&from, from_size);
      }
      continue;
    }
    if (n != REQUEST_SIZE || foreign) continue;
    int finite = isfinite(get_f64(buf + BB_WIRE_T_AT)) && isfinite(get_f64(buf + BB_WIRE_PERIOD_AT)) &&
                 isfinite(get_f64(buf + BB_WIRE_DT_AT));
    for (int i = 0; i < N_IN; ++i) {
      double v = get_f64(buf + BB_WIRE_SENSORS_AT + 8 * i);
      finite = finite && isfinite(v);
      inputs[i] = (real_t)v;
    }
    if (!finite) continue;
    last_request = now_s();
    if (running && !first) {
      if (seq == last_seq) { /* sent again: the same answer, no second step */
        sendto(fd, reply, reply_size, 0, (struct sockaddr *)&from, from_size);
        continue;
      }
      if (seq < last_seq) continue; /* stale */
    }
    if (first || !running) {
      MOD(_reset)(&state);
      running = 1;
      plant = from;
    }
    MOD(_output)(&state, inputs, outputs);
    uint8_t reply_flags = 0;
    for (int i = 0; i < N_OUT; ++i) {
      values[i] = (double)outputs[i];
      if (!isfinite(values[i])) reply_flags = BB_WIRE_FLAG_CONTROLLER_FAILED;
    }
    if (reply_flags) memset(values, 0, sizeof values);
    reply_size = encode_reply(reply, reply_flags, seq, values);
    sendto(fd, reply, reply_size, 0, (struct sockaddr *)&from, from_size);
    last_seq = seq;
    MOD(_update)(&state, inputs);
  }
}
