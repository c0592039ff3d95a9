/*
 * hg_peer: the other side of haic's DDS link, on the real CycloneDDS C library, for the interop
 * test (crates/haic/tests/cyclonedds_interop.rs). Built by scripts/build-cyclonedds-peer.sh from
 * unitree_hg.idl. Topic names and QoS as the Unitree SDKs use them: writers RELIABLE / KEEP_LAST 1,
 * readers BEST_EFFORT / KEEP_LAST 1.
 *
 *   hg_peer selftest              CRCs of an all-zero LowCmd_ / LowState_ against the SDK's values
 *   hg_peer robot DOMAIN          plays the robot for `haic deploy`: rt/lowstate at 500 Hz, every
 *                                 rt/lowcmd checked; driven by lines on stdin (see below)
 *   hg_peer controller DOMAIN S   plays a controller for `haic sim-bridge` for S seconds: checks
 *                                 every rt/lowstate, commands kp 0 / kd 1, valid CRC for the first
 *                                 half and a wrong CRC for the second; prints one CONTROLLER line
 *
 * robot's stdin lines: `report` prints REPORT with the counts since the last report and resets
 * them; `silence` stops the states until the first Damping command arrives (prints STALE with the
 * time since the last state); `badcrc` sends states with a wrong CRC until then (prints BADCRC);
 * `exit` ends. Output is line-buffered.
 *
 * The CRC is the SDK's: CRC-32 with polynomial 0x04C11DB7, initial value 0xFFFFFFFF, no
 * reflection and no final XOR, over the 32-bit words of the C struct (natural alignment, the
 * struct idlc generates) except the last, each word fed most significant bit first.
 */
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dds/dds.h"
#include "unitree_hg.h"

typedef unitree_hg_msg_dds__LowCmd_ LowCmd;
typedef unitree_hg_msg_dds__LowState_ LowState;

_Static_assert(sizeof(LowCmd) == 1004, "LowCmd_ C layout is 1004 bytes");
_Static_assert(sizeof(LowState) == 2092, "LowState_ C layout is 2092 bytes");

#define NJ 29
#define DAMPING_KD 8.0f

static uint32_t crc_words(const void *msg, size_t size) {
  const uint32_t *w = (const uint32_t *)msg;
  size_t n = size / 4 - 1;
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; i++) {
    for (int b = 31; b >= 0; b--) {
      uint32_t in = (w[i] >> b) & 1u;
      uint32_t top = crc >> 31;
      crc <<= 1;
      if (top ^ in) crc ^= 0x04C11DB7u;
    }
  }
  return crc;
}

static double now_ms(void) { return (double)dds_time() / 1e6; }

static dds_qos_t *writer_qos(void) {
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

static dds_qos_t *reader_qos(void) {
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

static void die(const char *what, dds_return_t rc) {
  fprintf(stderr, "hg_peer: %s: %s\n", what, dds_strretcode(rc));
  exit(2);
}

static dds_entity_t make_endpoint(dds_entity_t pp, const dds_topic_descriptor_t *desc, const char *name, int writer) {
  dds_entity_t t = dds_create_topic(pp, desc, name, NULL, NULL);
  if (t < 0) die("create topic", t);
  dds_qos_t *q = writer ? writer_qos() : reader_qos();
  dds_entity_t e = writer ? dds_create_writer(pp, t, q, NULL) : dds_create_reader(pp, t, q, NULL);
  dds_delete_qos(q);
  if (e < 0) die(writer ? "create writer" : "create reader", e);
  return e;
}

enum kind { K_NONE, K_ZERO, K_HOLD, K_DAMPING, K_OTHER };
static const char *kind_name[] = {"none", "zero", "hold", "damping", "other"};

static enum kind classify(const LowCmd *c) {
  int zero = 1, hold = 1, damp = 1;
  for (int j = 0; j < NJ; j++) {
    const unitree_hg_msg_dds__MotorCmd_ *m = &c->motor_cmd[j];
    if (!(m->kp == 0.0f && m->kd == 0.0f)) zero = 0;
    if (!(m->kp > 0.0f)) hold = 0;
    if (!(m->mode == 1 && m->kp == 0.0f && m->kd == DAMPING_KD)) damp = 0;
  }
  return damp ? K_DAMPING : hold ? K_HOLD : zero ? K_ZERO : K_OTHER;
}

static void upright_state(LowState *s, uint32_t tick) {
  memset(s, 0, sizeof *s);
  s->mode_machine = 5;
  s->tick = tick;
  s->imu_state.quaternion[0] = 1.0f;
  s->imu_state.accelerometer[2] = 9.81f;
  for (int j = 0; j < 35; j++) s->motor_state[j].mode = 1;
}

static int robot(uint32_t domain) {
  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) die("create participant", pp);
  dds_entity_t w = make_endpoint(pp, &unitree_hg_msg_dds__LowState__desc, "rt/lowstate", 1);
  dds_entity_t r = make_endpoint(pp, &unitree_hg_msg_dds__LowCmd__desc, "rt/lowcmd", 0);
  setvbuf(stdout, NULL, _IOLBF, 0);
  printf("READY\n");

  long cmds = 0, bad_crc = 0, bad_mm = 0, count[5] = {0};
  enum kind last = K_NONE;
  enum { RUN, SILENCE, BADCRC } phase = RUN;
  double t_last_state = now_ms();
  uint32_t tick = 0;
  char line[256];
  size_t used = 0;
  LowState s;
  for (;;) {
    if (phase != SILENCE) {
      tick += 2;
      upright_state(&s, tick);
      s.crc = crc_words(&s, sizeof s);
      if (phase == BADCRC) s.crc ^= 0x5a5a5a5au;
      dds_return_t rc = dds_write(w, &s);
      if (rc < 0) die("write", rc);
      if (phase == RUN) t_last_state = now_ms();
    }
    void *samples[16] = {NULL};
    dds_sample_info_t infos[16];
    int n = dds_take(r, samples, infos, 16, 16);
    if (n < 0) die("take", n);
    for (int i = 0; i < n; i++) {
      if (!infos[i].valid_data) continue;
      const LowCmd *c = samples[i];
      cmds++;
      if (c->crc != crc_words(c, sizeof *c)) bad_crc++;
      if (c->mode_machine != 5) bad_mm++;
      last = classify(c);
      count[last]++;
      if (last == K_DAMPING && phase != RUN) {
        printf("%s ms=%.1f\n", phase == SILENCE ? "STALE" : "BADCRC", now_ms() - t_last_state);
        phase = RUN;
      }
    }
    if (n > 0) dds_return_loan(r, samples, n);

    struct pollfd pfd = {.fd = 0, .events = POLLIN};
    if (poll(&pfd, 1, 0) > 0) {
      ssize_t got = read(0, line + used, sizeof line - 1 - used);
      if (got <= 0) break;
      used += (size_t)got;
      line[used] = 0;
      char *nl;
      while ((nl = strchr(line, '\n')) != NULL) {
        *nl = 0;
        if (strcmp(line, "report") == 0) {
          printf("REPORT cmds=%ld bad_crc=%ld bad_mm=%ld zero=%ld hold=%ld damping=%ld other=%ld last=%s\n", cmds, bad_crc,
                 bad_mm, count[K_ZERO], count[K_HOLD], count[K_DAMPING], count[K_OTHER], kind_name[last]);
          cmds = bad_crc = bad_mm = 0;
          memset(count, 0, sizeof count);
          last = K_NONE;
        } else if (strcmp(line, "silence") == 0) {
          phase = SILENCE;
        } else if (strcmp(line, "badcrc") == 0) {
          phase = BADCRC;
        } else if (strcmp(line, "exit") == 0) {
          dds_delete(pp);
          return 0;
        }
        size_t rest = used - (size_t)(nl + 1 - line);
        memmove(line, nl + 1, rest + 1);
        used = rest;
      }
      if (used == sizeof line - 1) used = 0; /* an overlong line is dropped */
    }
    dds_sleepfor(DDS_MSECS(2));
  }
  dds_delete(pp);
  return 0;
}

static int controller(uint32_t domain, double seconds) {
  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) die("create participant", pp);
  dds_entity_t w = make_endpoint(pp, &unitree_hg_msg_dds__LowCmd__desc, "rt/lowcmd", 1);
  dds_entity_t r = make_endpoint(pp, &unitree_hg_msg_dds__LowState__desc, "rt/lowstate", 0);
  setvbuf(stdout, NULL, _IOLBF, 0);
  long states = 0, crc_ok = 0, mm5 = 0, sent_valid = 0, sent_bad = 0, tick_back = 0;
  double t0 = now_ms(), t_first = -1, t_last = -1;
  uint32_t tick_first = 0, tick_last = 0;
  uint8_t mode_machine = 0;
  while (now_ms() - t0 < seconds * 1e3) {
    void *samples[16] = {NULL};
    dds_sample_info_t infos[16];
    int n = dds_take(r, samples, infos, 16, 16);
    if (n < 0) die("take", n);
    for (int i = 0; i < n; i++) {
      if (!infos[i].valid_data) continue;
      const LowState *s = samples[i];
      states++;
      if (s->crc == crc_words(s, sizeof *s)) crc_ok++;
      if (s->mode_machine == 5) mm5++;
      /* The bridge's tick is its simulated time in ms: each new state must carry a later one. */
      if (states > 1 && s->tick <= tick_last) tick_back++;
      if (states == 1) tick_first = s->tick;
      tick_last = s->tick;
      mode_machine = s->mode_machine;
      t_last = now_ms();
      if (t_first < 0) t_first = t_last;
    }
    if (n > 0) dds_return_loan(r, samples, n);
    if (states > 0) {
      LowCmd c;
      memset(&c, 0, sizeof c);
      c.mode_machine = mode_machine;
      for (int j = 0; j < 35; j++) c.motor_cmd[j].mode = 1;
      for (int j = 0; j < NJ; j++) c.motor_cmd[j].kd = 1.0f;
      c.crc = crc_words(&c, sizeof c);
      int bad = now_ms() - t0 > seconds * 1e3 / 2;
      if (bad) c.crc ^= 0xdeadbeefu;
      dds_return_t rc = dds_write(w, &c);
      if (rc < 0) die("write", rc);
      if (bad) sent_bad++; else sent_valid++;
    }
    dds_sleepfor(DDS_MSECS(2));
  }
  double span = t_last - t_first;
  printf("CONTROLLER states=%ld crc_ok=%ld mm5=%ld sent_valid=%ld sent_bad=%ld tick_back=%ld tick_span_ms=%lu rate_hz=%.1f\n",
         states, crc_ok, mm5, sent_valid, sent_bad, tick_back, (unsigned long)(tick_last - tick_first),
         span > 0 ? (states - 1) / span * 1e3 : 0.0);
  dds_delete(pp);
  return 0;
}

int main(int argc, char **argv) {
  if (argc >= 2 && strcmp(argv[1], "selftest") == 0) {
    LowCmd c;
    LowState s;
    memset(&c, 0, sizeof c);
    memset(&s, 0, sizeof s);
    uint32_t a = crc_words(&c, sizeof c), b = crc_words(&s, sizeof s);
    printf("SELFTEST lowcmd=%08x lowstate=%08x\n", a, b);
    return a == 0xfe172f9fu && b == 0xd64bb04au ? 0 : 1;
  }
  if (argc == 3 && strcmp(argv[1], "robot") == 0) return robot((uint32_t)atoi(argv[2]));
  if (argc == 4 && strcmp(argv[1], "controller") == 0) return controller((uint32_t)atoi(argv[2]), atof(argv[3]));
  fprintf(stderr, "usage: hg_peer selftest | robot DOMAIN | controller DOMAIN SECONDS\n");
  return 2;
}
