# The robot through nxt-python (NXTRobot: the real brick, or singletrack twin) with the Kalman
# balance controller, its gain designed on the model with the motors (voltage_law motor_in_design). The
# scenarios including this file give the gain for their link and connect the adapter's measured
# timing to the estimator. Hold the robot still and upright for the 5 s calibration.
components:
  robot:
    fmu: NXTRobot
    parameters: {backend: socket, server_host: localhost, server_port: 2727, timeout: 0.5}
    start: {U_drive: 0.0}
  controller:
    fmu: BalanceController
    parameters: {estimator: kalman, calibration_time: 5.0, voltage_law: motor_in_design, tau_max: 0.684, fall_limit: 0.6}
connections:
  - robot.gyro_counts -> controller.gyro_counts
  - robot.encoder_count -> controller.encoder_count
  - controller.U -> robot.U
experiment: {stop: 15.0, overrun: warn}
record:
  variables: [robot.gyro_counts, robot.encoder_count, robot.battery, robot.round_trip, robot.command_delay,
              robot.sample_interval, controller.U, controller.phi_B_hat, controller.omega_B_hat,
              controller.omega_W_hat, controller.bias_hat, controller.fallen]
plots:
  - title: Balancing through nxt-python
    file: hil.png
    signals: [controller.phi_B_hat, controller.U, robot.gyro_counts, robot.command_delay, robot.battery]
