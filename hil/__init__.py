"""Hardware in the loop: the NXT robot in place of the plant FMUs (see the HIL issue)."""
