/* Times the generated C API in a plain C loop (no Python): ns per call of each kernel.
 * Built and run by `make bench` (bench/model_calls.py). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>

#include "pantograph_api.h"

static const double DEFAULT_P[18] = {0.063, 0.075, 0.075, 0.063, 0.025, 0.03047, 0.01401,
                                     0.01509, 0.03047, 0.02165, 0.03804, 0.03657, 0.02165,
                                     1.8187905425e-05, 7.387537184e-06, 6.600093659e-06,
                                     1.8187905425e-05, 9.11e-07};

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

int main(void) {
  const long calls = 2000000;
  double theta[2] = {0.656, 2.4856};
  double thetadot[2] = {1.0, -2.0};
  double out[4] = {0.0, 0.0, 0.0, 0.0};
  double checksum = 0.0;
  double start, inertia_ns, coriolis_ns, tick_ns;
  double state[16] = {0}, next[16], reference[2] = {0.05, 0.0}, currents[2], estimate[2];
  double inertia_force[2], motor[2], scale;
  static const double gains[6] = {1e-3, 23.0, 400.0, 40.0, 16.1e-3, 1.5};
  long k;
  start = now_ns();
  for (k = 0; k < calls; ++k) {
    theta[0] = 0.656 + 1e-9 * (double)(k & 1023);
    if (hc_pantograph_task_inertia(theta, DEFAULT_P, out)) return 1;
    checksum += out[0];
  }
  inertia_ns = (now_ns() - start) / (double)calls;
  start = now_ns();
  for (k = 0; k < calls; ++k) {
    theta[0] = 0.656 + 1e-9 * (double)(k & 1023);
    if (hc_pantograph_task_coriolis(theta, thetadot, DEFAULT_P, out)) return 1;
    checksum += out[0];
  }
  coriolis_ns = (now_ns() - start) / (double)calls;
  state[0] = 0.656;
  state[1] = 2.4856;
  start = now_ns();
  for (k = 0; k < calls / 4; ++k) {
    theta[0] = 0.656 + 1e-5 * (double)(k & 1023);
    if (hc_pantograph_control_tick(theta, state, reference, gains, DEFAULT_P, currents, next,
                                   estimate, inertia_force, motor, &scale)) return 1;
    state[0] = next[0];
    checksum += currents[0];
  }
  tick_ns = (now_ns() - start) / (double)(calls / 4);
  printf("task_inertia %.1f\ntask_coriolis %.1f\ncontrol_tick %.1f\nchecksum %.6e\n",
         inertia_ns, coriolis_ns, tick_ns, checksum);
  return 0;
}
