description: Balance on the robot (or singletrack twin --link bluetooth) through nxt-python over Bluetooth, 100 ms loop
# Two replies of about 32 ms each per cycle: a 50 ms loop misses its deadlines. The gain is designed
# with the delay measured in a run against the twin (singletrack twin --link bluetooth):
#   singletrack design reaction-wheel-motor --sample-period 0.1 --input-delay-from RUN \
#     -o results/design_bluetooth
#   cp results/design_bluetooth/gains.yaml scenarios/params/hil_bluetooth_gains.yaml
include: [params/hil_robot.yaml, params/hil_bluetooth_gains.yaml]
connections:
  - robot.sample_interval -> controller.sample_interval
  - robot.command_delay -> controller.command_delay
experiment: {step: 0.1}
