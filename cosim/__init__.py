"""The singletrack co-simulation side: the command line and FMU runs through fmpy."""
