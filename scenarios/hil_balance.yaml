description: Balance on the robot (or the simulated brick, singletrack twin) through nxt-python, Kalman estimator
# The controller of balance_from_5deg.yaml at the 50 ms a USB link allows (two replies of about
# 13 ms each per cycle). Hold the robot still and upright for the 5 s calibration.
components:
  robot:
    fmu: NXTRobot
    parameters: {backend: socket, server_host: localhost, server_port: 2727, timeout: 0.5}
    start: {U_drive: 0.0}
  controller:
    fmu: BalanceController
    # singletrack design --Q 0.1,10,0.001 --R 4 --sample-period 0.05: gentler than the simulation's
    # gain, for margin against the link's delay and jitter
    parameters: {sample_period: 0.05, estimator: 1, calibration_time: 5.0, K_omega_B: -0.4188,
                 K_phi_B: -5.8182, K_omega_W: -0.0122, voltage_law: 0, tau_max: 0.684, fall_limit: 0.6}
connections:
  - robot.gyro_counts -> controller.gyro_counts
  - robot.encoder_count -> controller.encoder_count
  - controller.U -> robot.U
experiment: {stop: 15.0, step: 0.05, overrun: warn}
record:
  variables: [robot.gyro_counts, robot.encoder_count, robot.battery, robot.round_trip, controller.U,
              controller.phi_B_hat, controller.omega_B_hat, controller.bias_hat, controller.fallen]
plots:
  - title: Balancing through nxt-python
    file: hil.png
    signals: [controller.phi_B_hat, controller.U, robot.gyro_counts, robot.round_trip, robot.battery]
