# The robot through nxt-python (NXTRobot: the real brick, or singletrack twin) for identification:
# no controller, the excitation on robot.U from the scenario's inputs. The connection is the
# adapter's default (socket: nxt-server or the twin, localhost:2727), as in hil_robot.yaml; on
# the robot, --set robot.backend=usb. Each row's robot outputs describe the step that ended at
# the row's time: U_applied sent at command_time, the tacho and gyro asked at tacho_time and
# gyro_time; singletrack identify --hil robot fits on those.
components:
  robot:
    fmu: NXTRobot
    parameters: {battery_every: 1}   # the battery each step: U_applied follows its sag under load
    start: {U_drive: 0.0}
# a cycle is 3 replies (battery, tacho, gyro; 40 ms against the twin), so 60 ms; a late step spoils
# nothing here, each sample carrying its moment
experiment: {step: 0.06, overrun: warn, max_missed_deadlines: 1.0}
record:
  variables: [robot.U, robot.U_applied, robot.command_time, robot.gyro_counts, robot.gyro_time,
              robot.encoder_count, robot.tacho_time, robot.battery, robot.round_trip]
