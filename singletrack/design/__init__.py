"""Control design for the robot, with python-control: linear models of the thesis's
equations, their numerical check through the FMUs, and LQR gains. A user of the master
and of python-control, not a part of the master."""
