/* uvms_cyclone_reader: an Eclipse Cyclone DDS (C API) participant that reads PlantState and
 * ActuatorCommand from the running Fast DDS services, with types generated from the same
 * idl/uvms.idl by Cyclone's idlc. It checks what it can on its own (every number finite,
 * t = step * dt, steps strictly increasing, a valid mode, a non-empty source) and writes
 * every sample as a CSV line, %.17g, so the test compares them with the launcher's run.csv.
 *
 *   uvms_cyclone_reader --domain N --dt S --final-step N --timeout S --out FILE
 *
 * Ends once the state of step N (the last of a run of N steps) arrived and the readers were
 * quiet for 0.5 s (commands still in flight are taken): exit 0 if every check passed, 1 if
 * not; at the timeout exit 3. Exit 2 on bad arguments. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <dds/dds.h>

#include "uvms.h"

#define BATCH 64

static int failures = 0;

static void fail(const char* what, unsigned long long step) {
  if (failures < 20) fprintf(stderr, "uvms_cyclone_reader: check failed: %s (step %llu)\n", what, step);
  ++failures;
}

static int all_finite(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!isfinite(v[i])) return 0;
  return 1;
}

static void check_time(unsigned long long step, double t, double dt) {
  const double expected = (double)step * dt;
  if (!(fabs(t - expected) <= 1e-9 * (1.0 + fabs(expected)))) fail("t != step * dt", step);
}

static dds_entity_t make_reader(dds_entity_t participant, const dds_topic_descriptor_t* desc,
                                const char* name) {
  dds_entity_t topic = dds_create_topic(participant, desc, name, NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "uvms_cyclone_reader: dds_create_topic %s: %s\n", name, dds_strretcode(-topic));
    exit(3);
  }
  /* Lossless like the product's lockstep readers: reliable, keep all. */
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  dds_entity_t reader = dds_create_reader(participant, topic, qos, NULL);
  dds_delete_qos(qos);
  if (reader < 0) {
    fprintf(stderr, "uvms_cyclone_reader: dds_create_reader %s: %s\n", name, dds_strretcode(-reader));
    exit(3);
  }
  return reader;
}

static int usage(const char* msg) {
  fprintf(stderr, "uvms_cyclone_reader: %s\nusage: uvms_cyclone_reader --domain N --dt S "
                  "--final-step N --timeout S --out FILE\n", msg);
  return 2;
}

int main(int argc, char** argv) {
  long domain = -1, final_step = -1;
  double dt = 0.0, timeout = 0.0;
  const char* out_path = NULL;
  for (int i = 1; i + 1 < argc; i += 2) {
    const char* k = argv[i];
    const char* v = argv[i + 1];
    if (strcmp(k, "--domain") == 0) domain = strtol(v, NULL, 10);
    else if (strcmp(k, "--dt") == 0) dt = strtod(v, NULL);
    else if (strcmp(k, "--final-step") == 0) final_step = strtol(v, NULL, 10);
    else if (strcmp(k, "--timeout") == 0) timeout = strtod(v, NULL);
    else if (strcmp(k, "--out") == 0) out_path = v;
    else return usage("unknown option");
  }
  if (argc % 2 != 1) return usage("every option takes one value");
  if (domain < 0 || domain > 232) return usage("--domain: must be 0..232");
  if (!(dt > 0.0 && isfinite(dt))) return usage("--dt: must be a number > 0 [s]");
  if (final_step < 1) return usage("--final-step: must be >= 1");
  if (!(timeout > 0.0 && timeout <= 3600.0)) return usage("--timeout: must be in (0, 3600] s");
  if (out_path == NULL) return usage("--out: required");

  FILE* out = fopen(out_path, "w");
  if (out == NULL) return usage("--out: cannot create the file");

  dds_entity_t participant = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "uvms_cyclone_reader: dds_create_participant: %s\n", dds_strretcode(-participant));
    return 3;
  }
  dds_entity_t states = make_reader(participant, &uvms_PlantState_desc, "uvms/plant/state");
  dds_entity_t commands = make_reader(participant, &uvms_ActuatorCommand_desc, "uvms/control/command");
  dds_entity_t ws = dds_create_waitset(participant);
  dds_waitset_attach(ws, dds_create_readcondition(states, DDS_ANY_STATE), states);
  dds_waitset_attach(ws, dds_create_readcondition(commands, DDS_ANY_STATE), commands);

  static uvms_PlantState s_buf[BATCH];
  static uvms_ActuatorCommand c_buf[BATCH];
  void* s_ptr[BATCH];
  void* c_ptr[BATCH];
  dds_sample_info_t info[BATCH];
  for (int i = 0; i < BATCH; ++i) {
    s_ptr[i] = &s_buf[i];
    c_ptr[i] = &c_buf[i];
  }
  long n_states = 0, n_commands = 0;
  long long last_state = -1, last_command = -1;
  const dds_time_t end = dds_time() + (dds_duration_t)(timeout * 1e9);
  int code = 3;
  dds_time_t quiet_since = 0;
  while (dds_time() < end) {
    dds_waitset_wait(ws, NULL, 0, DDS_MSECS(100));
    const long before = n_states + n_commands;
    int n = dds_take(states, s_ptr, info, BATCH, BATCH);
    for (int i = 0; i < n; ++i) {
      if (!info[i].valid_data) continue;
      const uvms_PlantState* s = &s_buf[i];
      if (!all_finite(s->q, 4) || !all_finite(s->qd, 4) || !isfinite(s->t)) fail("state not finite", s->step);
      check_time(s->step, s->t, dt);
      if ((long long)s->step <= last_state) fail("state steps not increasing", s->step);
      last_state = (long long)s->step;
      fprintf(out, "state,%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
              (unsigned long long)s->step, s->t, s->q[0], s->q[1], s->q[2], s->q[3], s->qd[0],
              s->qd[1], s->qd[2], s->qd[3]);
      ++n_states;
    }
    n = dds_take(commands, c_ptr, info, BATCH, BATCH);
    for (int i = 0; i < n; ++i) {
      if (!info[i].valid_data) continue;
      const uvms_ActuatorCommand* c = &c_buf[i];
      if (!all_finite(c->tau, 4) || !all_finite(c->tau_mpc, 4) || !isfinite(c->t)) fail("command not finite", c->step);
      check_time(c->step, c->t, dt);
      if ((long long)c->step <= last_command) fail("command steps not increasing", c->step);
      if (c->mode != uvms_MODE_MPC && c->mode != uvms_MODE_RMPF && c->mode != uvms_MODE_HOLD)
        fail("command mode not a Mode", c->step);
      if (!(c->weight >= 0.0 && c->weight <= 1.0)) fail("command weight outside [0, 1]", c->step);
      if (c->source[0] == '\0') fail("command source empty", c->step);
      last_command = (long long)c->step;
      fprintf(out, "command,%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%.17g,%s\n",
              (unsigned long long)c->step, c->t, c->tau[0], c->tau[1], c->tau[2], c->tau[3],
              c->tau_mpc[0], c->tau_mpc[1], c->tau_mpc[2], c->tau_mpc[3], (int)c->mode, c->weight,
              c->source);
      ++n_commands;
    }
    if (n_states + n_commands != before) quiet_since = dds_time();
    if (last_state >= final_step && dds_time() - quiet_since > DDS_MSECS(500)) {
      code = failures == 0 ? 0 : 1;
      break;
    }
  }
  fclose(out);
  fprintf(stderr, "uvms_cyclone_reader: %ld states, %ld commands, %d failed checks%s\n", n_states,
          n_commands, failures, code == 3 ? " (timeout)" : "");
  dds_delete(participant);
  return code == 3 && failures > 0 ? 1 : code;
}
