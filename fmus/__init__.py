"""The singletrack FMUs: physics sources, the shared FMI plumbing and their builder.

Each FMU's physics is one module here (the NXT robot's, which touches the brick, lives in
:mod:`hil`); :mod:`fmus.build` packages it with pythonfmu.
"""

#: FMU name -> the module holding its class (the class has the FMU's name).
FMU_MODULES = {
    "DCMotor": "fmus.dc_motor",
    "ReactionWheelBody": "fmus.reaction_wheel_body",
    "GyroGimbal": "fmus.gyro_gimbal",
    "PlanarKinematics": "fmus.planar_kinematics",
    "GyroSensor": "fmus.gyro_sensor",
    "Encoder": "fmus.encoder",
    "BalanceController": "fmus.balance_controller",
    "StateFeedback": "fmus.state_feedback",
    "GimbalFeedback": "fmus.gimbal_feedback",
    "SteeringController": "fmus.steering_controller",
    "NXTRobot": "hil.nxt_robot",
}

#: Modules an FMU's class imports besides the plumbing (bundled beside it, see fmus.build).
FMU_EXTRA_MODULES = {"NXTRobot": ("hil.protocol", "hil.link")}
#: Installed packages an FMU's class imports, bundled whole under their own names (nxt-python
#: and pyusb, which the brick's USB link needs), so that the FMU needs nothing but Python's own:
#: FMU name -> {package: the distribution that installs it}.
FMU_PACKAGES = {"NXTRobot": {"nxt": "nxt-python", "usb": "pyusb"}}

FMU_NAMES = tuple(FMU_MODULES)
