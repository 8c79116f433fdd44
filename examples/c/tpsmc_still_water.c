/* TP-SMC on the crane for 60 s of the still-water move, from C, against the static library
 * of rust/ffi: the firmware's loop (read sensors, update the controller, hold the forces)
 * with the library's plant model standing in for the crane. Prints the final state, which
 * tests/test_firmware.py compares with the Python API's result for the same scenario
 * (offshore_crane.Scenario(duration=60.0): Table 1's crane and move, ZVD at the mean rope
 * length with zeta = 0.02, Table 2's gains, RK4 and the controller at 1 kHz).
 *
 *   (cd rust/ffi && cargo build --release)
 *   gcc -std=c11 -O2 -Wall -Wextra -Werror -Irust/ffi/include examples/c/tpsmc_still_water.c \
 *       rust/ffi/target/release/liboffshore_crane_ffi.a -lm -o tpsmc_still_water
 *   ./tpsmc_still_water
 */
#include <math.h>
#include <stdio.h>

#include "offshore_crane.h"

static int check(OcStatus status, const char *what) {
    if (status != OC_STATUS_OK) {
        fprintf(stderr, "%s: %s\n", what, oc_status_name(status));
        return 1;
    }
    return 0;
}

/* The ZVD shaper of eqs. (17)-(18) with damping (what the planner computes): impulses
 * [1, 2K, K^2] / (1 + K)^2 at 0, Td/2, Td, with K = exp(-zeta pi / sqrt(1 - zeta^2)) and
 * Td = 2 pi / (omega sqrt(1 - zeta^2)), omega = sqrt(g / l) at the mean rope length. */
static void zvd(struct OcMove *move, double gravity, double zeta) {
    const double pi = 3.14159265358979323846;
    double omega = sqrt(gravity / (0.5 * (move->start[2] + move->target[2])));
    double root = sqrt(1.0 - zeta * zeta);
    double period = 2.0 * pi / (omega * root);
    double k = exp(-zeta * pi / root);
    double norm = (1.0 + k) * (1.0 + k);
    move->impulses = 3;
    move->amplitudes[0] = 1.0 / norm;
    move->amplitudes[1] = 2.0 * k / norm;
    move->amplitudes[2] = k * k / norm;
    move->times[0] = 0.0;
    move->times[1] = period / 2.0;
    move->times[2] = period;
}

int main(void) {
    const double dt = 1e-3;
    const long steps = 60000;
    struct OcCraneParams crane;
    struct OcSmcGains gains;
    struct OcController controller = {0}; /* caller-owned, zeroed: nothing is allocated */
    struct OcMove move = {
        .start = {0.0, 0.0, 10.0}, .target = {5.0, 10.0, 8.0}, .duration = 15.0, .start_time = 0.0,
        .shaped = {1, 1, 1},
    };
    struct OcState state = {.q = {0.0, 0.0, 10.0, 0.0, 0.0}, .qd = {0.0}};
    struct OcSensors sensors = {0};
    struct OcCommand command;

    printf("offshore-crane C interface %s\n", oc_version());
    if (check(oc_crane_params_default(&crane), "crane") || check(oc_smc_gains_paper(&gains), "gains")) return 1;
    zvd(&move, crane.gravity, 0.02);
    if (check(oc_controller_init_smc(&controller, &gains, &crane, &move, dt), "init")) return 1;
    /* A NULL pointer is an error code, never a crash. */
    if (oc_controller_update(&controller, NULL, &command) != OC_STATUS_NULL_POINTER) return 1;

    for (long k = 0; k <= steps; k++) {
        /* The sensors: here the plant's exact state (encoders, sway sensor; no MRU). */
        sensors.time = k == 0 ? 0.0 : (double)(k - 1) * dt + dt;
        for (int i = 0; i < 3; i++) {
            sensors.position[i] = state.q[i];
            sensors.velocity[i] = state.qd[i];
        }
        for (int i = 0; i < 2; i++) {
            sensors.sway[i] = state.q[3 + i];
            sensors.sway_rate[i] = state.qd[3 + i];
        }
        if (check(oc_controller_update(&controller, &sensors, &command), "update")) return 1;
        if (k == steps) break;
        /* The crane: one RK4 step under the held forces, still water, no payload force. */
        if (check(oc_plant_step(&crane, &state, command.force, NULL, NULL, dt), "plant")) return 1;
    }
    oc_controller_deinit(&controller);
    printf("arrived %d\n", command.arrived);
    printf("final q  %.17g %.17g %.17g %.17g %.17g\n", state.q[0], state.q[1], state.q[2], state.q[3], state.q[4]);
    printf("final qd %.17g %.17g %.17g %.17g %.17g\n", state.qd[0], state.qd[1], state.qd[2], state.qd[3], state.qd[4]);
    return 0;
}
