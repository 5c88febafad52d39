description: Balance on the robot (or the simulated brick, singletrack twin) through nxt-python over USB, 50 ms loop
# Two replies of about 13 ms each per cycle. The gain is designed with the delay measured in a run
# against the twin (singletrack twin --link usb):
#   singletrack design reaction-wheel-motor --sample-period 0.05 --input-delay-from RUN \
#     -o results/design_usb
#   cp results/design_usb/gains.yaml scenarios/params/hil_usb_gains.yaml
include: [params/hil_robot.yaml, params/hil_usb_gains.yaml]
connections:
  - robot.sample_interval -> controller.sample_interval
  - robot.command_delay -> controller.command_delay
experiment: {step: 0.05}
