/* pantograph_tick_demo.c: the fused DOBC control tick on a synthetic trajectory, no Python.
 *
 * Shows that the generated C embeds on a real-time target: one call per control period of
 * hc_pantograph_control_tick (generated/c/pantograph_api.h), fixed-size arrays, no heap,
 * no CasADi runtime. The motor angles follow a 2 Hz, 20 mm circle-like motion about home,
 * quantised like 100 000 CPR encoders; F_ref = (50, 0) mN. Prints a few ticks and the
 * mean time per tick. Built and run by `make embedded` (build/c/pantograph_tick_demo), linked
 * against the static library of the generated C (`make lib`: build/c/libhaptic_codegen.a).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <time.h>

#include "pantograph_api.h"

#define TICKS 20000
#define STATE 16

static const double PARAMETERS[18] = {
    0.063, 0.075, 0.075, 0.063, 0.025,            /* l1..l5 [m] */
    0.03047, 0.01401, 0.01509, 0.03047,           /* m1..m4 [kg] */
    0.02165, 0.03804, 0.03657, 0.02165,           /* c1..c4 [m] */
    1.8187905425e-05, 7.387537184e-06, 6.600093659e-06, 1.8187905425e-05, /* Ic [kg m^2] */
    9.11e-07};                                    /* I_motor [kg m^2] */
/* T [s], g [rad/s], velocity and acceleration cut-offs [Hz], K_t [N m/A], I_max [A] */
static const double GAINS[6] = {1e-3, 23.0, 400.0, 40.0, 16.1e-3, 1.5};

static double quantise(double angle) {
  const double counts_per_turn = 100000.0;
  const double two_pi = 6.283185307179586;
  return (floor(angle / two_pi * counts_per_turn) + 0.5) * two_pi / counts_per_turn;
}

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(void) {
  double state[STATE] = {0}, next[STATE];
  double position[2] = {-0.0125, 0.080}, theta[2], home[2];
  double reference[2] = {0.05, 0.0};
  double currents[2], estimate[2], inertia[2], motor[2], scale;
  double start, elapsed;
  long k;
  int i, status;
  position[1] = 0.080 + 0.005 * sin(1.0); /* the trajectory's start */
  if (hc_pantograph_inverse_kinematics(position, PARAMETERS, home)) return 1;
  state[0] = quantise(home[0]);
  state[1] = quantise(home[1]);
  start = now_s();
  for (k = 0; k < TICKS; ++k) {
    const double t = 1e-3 * (double)k;
    position[0] = -0.0125 + 0.02 * sin(2.0 * 3.141592653589793 * 2.0 * t);
    position[1] = 0.080 + 0.005 * sin(2.0 * 3.141592653589793 * 2.0 * t + 1.0);
    if (hc_pantograph_inverse_kinematics(position, PARAMETERS, theta)) return 1;
    theta[0] = quantise(theta[0]);
    theta[1] = quantise(theta[1]);
    status = hc_pantograph_control_tick(theta, state, reference, GAINS, PARAMETERS, currents,
                                        next, estimate, inertia, motor, &scale);
    if (status != HC_STATUS_OK) {
      printf("tick %ld: status %d, rendering zero current\n", k, status);
      return 2;
    }
    for (i = 0; i < STATE; ++i) state[i] = next[i];
    if (k % 4321 == 0) {
      printf("t = %5.2f s  I = (%+.4f, %+.4f) A  F_hat_h = (%+.4f, %+.4f) N  "
             "F_inertia = (%+.4f, %+.4f) N\n", t, currents[0], currents[1], estimate[0],
             estimate[1], inertia[0], inertia[1]);
    }
  }
  elapsed = now_s() - start;
  printf("%d ticks (with the trajectory's inverse kinematics): %.0f ns per tick\n", TICKS,
         1e9 * elapsed / TICKS);
  return 0;
}
