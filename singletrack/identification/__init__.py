"""System identification from recorded runs (thesis 3): ARX least squares, the pendulum
period, and the NXT motor's curves. Works on any CSV the master or the HIL adapter writes."""
