"""The singletrack FMUs: physics sources, the shared FMI plumbing and their builder.

Each FMU's physics is one module here; :mod:`fmus.build` packages it with pythonfmu.
"""

#: FMU name -> physics module in this package (the class in it has the FMU's name).
FMU_MODULES = {
    "DCMotor": "dc_motor",
    "ReactionWheelBody": "reaction_wheel_body",
    "GyroGimbal": "gyro_gimbal",
    "PlanarKinematics": "planar_kinematics",
    "GyroSensor": "gyro_sensor",
    "Encoder": "encoder",
    "BalanceController": "balance_controller",
    "StateFeedback": "state_feedback",
    "GimbalFeedback": "gimbal_feedback",
    "SteeringController": "steering_controller",
    "NXTRobot": "nxt_robot",
}

FMU_NAMES = tuple(FMU_MODULES)
